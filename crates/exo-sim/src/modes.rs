//! The rehabilitation modes in a run: [`exo_core::ModalController`] as an
//! [`AdaptiveController`], so that it goes wherever the RBFNN-DOB goes
//! (`BuiltinController::RbfnnDob(Box::new(modal))`, also inside the safety layer). Its mode is
//! set before the run, or between runs through [`AdaptiveController::set_mode`]
//! (`BuiltinController::adaptive_mut`); the record's internals (z, ω̂ᵀΦ, ‖ω̂‖, Q̂) are the
//! wrapped RBFNN-DOB's in every mode.

use exo_core::{Error, ModalController, Mode, RbfInternals, RbfnnDobGains, RbfnnDobLoop, SVector};

use crate::controller::AdaptiveController;

impl<const N: usize, const IN: usize, const H: usize> AdaptiveController<N>
    for ModalController<f64, N, IN, H>
{
    fn internals(&self) -> RbfInternals<f64, N> {
        self.inner().internals()
    }
    fn gains(&self) -> &RbfnnDobGains<f64, N> {
        self.inner().gains()
    }
    fn loop_gains(&self) -> RbfnnDobLoop<f64, N> {
        self.inner().loop_gains()
    }
    fn units(&self) -> usize {
        H
    }
    fn inputs(&self) -> usize {
        IN
    }
    fn weights(&self) -> Vec<f64> {
        AdaptiveController::weights(self.inner())
    }
    fn centers(&self) -> Vec<f64> {
        AdaptiveController::centers(self.inner())
    }
    fn widths(&self) -> Vec<f64> {
        AdaptiveController::widths(self.inner())
    }
    fn delay_compensation(&self) -> usize {
        self.inner().delay_compensation()
    }
    fn set_adaptation_bounds(
        &mut self,
        weight: Option<SVector<f64, N>>,
        disturbance: Option<SVector<f64, N>>,
    ) -> Result<(), (&'static str, Error)> {
        self.set_weight_bound(weight).map_err(|e| ("weight_bound", e))?;
        self.set_disturbance_bound(disturbance).map_err(|e| ("disturbance_bound", e))
    }
    fn bound_hits(&self) -> (u64, u64) {
        (self.inner().weight_bound_hits(), self.inner().disturbance_bound_hits())
    }
    fn boxed_clone(&self) -> Box<dyn AdaptiveController<N>> {
        Box::new(*self)
    }
    fn mode(&self) -> Option<Mode<f64, N>> {
        Some(*ModalController::mode(self))
    }
    fn set_mode(&mut self, mode: Mode<f64, N>) -> Result<(), Error> {
        ModalController::set_mode(self, mode)
    }
    fn effort(&self) -> Option<SVector<f64, N>> {
        Some(*ModalController::effort(self))
    }
}
