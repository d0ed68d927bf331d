//! Parts defined outside exo (e.g. Python callbacks) in a run whose joint count is known at run
//! time: a controller or a disturbance that takes and gives slices ([`SliceController`],
//! [`SliceDisturbance`]), made a run's part by [`custom_controller`] / [`custom_disturbance`]
//! (exo-sim's `AnyController::Custom` / `DisturbanceSource::Custom` around a typed adapter).

use exo_core::{Error, Reference, SVector, State, StepResult};

use super::{with_joints, AnyError, Controller, Disturbance};
use crate::controller::AnyController;
use crate::disturbance::DisturbanceSource;
use crate::External;

/// A controller defined outside exo, stepped through slices (one value per joint).
pub trait SliceController: External {
    /// Back to the initial state.
    fn reset(&mut self);
    /// One control step at `t` s of period `dt` s: the state (q rad, q̇ rad/s) and the reference
    /// (q_d rad, q̇_d rad/s, q̈_d rad/s²) in, the torque τ N·m written into `tau`; an error ends
    /// the run as a failed control step (status "controller_error").
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        reference: [&[f64]; 3],
        dt: f64,
        tau: &mut [f64],
    ) -> Result<(), Error>;
    /// Whether it asks for the hardware's brake after its latest step (exo-core's
    /// `Controller::brake`; false by default).
    fn brake(&self) -> bool {
        false
    }
}

/// A disturbance d = τ_h − F_ext defined outside exo, through slices (one value per joint).
pub trait SliceDisturbance: External {
    /// Back to the initial state (nothing by default).
    fn reset(&mut self) {}
    /// d at `t` s and the state (q rad, q̇ rad/s), N·m, written into `d` (a non-finite value
    /// ends the run as diverged).
    fn torque(&mut self, t: f64, q: &[f64], qd: &[f64], d: &mut [f64]);
}

/// A slice part seen as exo-core's typed controller or disturbance of `N` joints.
struct Sliced<T: ?Sized, const N: usize>(Box<T>);

impl<T: External + ?Sized, const N: usize> External for Sliced<T, N> {
    fn needs_gil(&self) -> bool {
        self.0.needs_gil()
    }
    fn as_any_mut(&mut self) -> &mut dyn core::any::Any {
        self.0.as_any_mut()
    }
    fn failure(&self) -> Option<String> {
        self.0.failure()
    }
}

impl<T: SliceController + ?Sized, const N: usize> exo_core::Controller<f64, N> for Sliced<T, N> {
    fn reset(&mut self) {
        self.0.reset();
    }
    fn step(&mut self, t: f64, s: &State<f64, N>, r: &Reference<f64, N>, dt: f64) -> StepResult<f64, N> {
        let mut tau = SVector::<f64, N>::zeros();
        let reference = [r.q.as_slice(), r.qd.as_slice(), r.qdd.as_slice()];
        self.0.step(t, s.q.as_slice(), s.qd.as_slice(), reference, dt, tau.as_mut_slice())?;
        Ok(tau)
    }
    fn brake(&self) -> bool {
        self.0.brake()
    }
}

impl<T: SliceDisturbance + ?Sized, const N: usize> exo_core::Disturbance<f64, N> for Sliced<T, N> {
    fn torque(&mut self, t: f64, s: &State<f64, N>) -> SVector<f64, N> {
        let mut d = SVector::<f64, N>::zeros();
        self.0.torque(t, s.q.as_slice(), s.qd.as_slice(), d.as_mut_slice());
        d
    }
    fn reset(&mut self) {
        self.0.reset();
    }
}

/// The custom controller `c` as a run's controller of `joints` joints.
pub fn custom_controller(
    c: Box<dyn SliceController>,
    joints: usize,
) -> Result<Box<dyn Controller>, AnyError> {
    with_joints!(joints, N => {
        let typed = AnyController::<N>::Custom(Box::new(Sliced::<dyn SliceController, N>(c)));
        Ok(Box::new(typed) as Box<dyn Controller>)
    })
}

/// The custom disturbance `d` as a run's disturbance of `joints` joints.
pub fn custom_disturbance(
    d: Box<dyn SliceDisturbance>,
    joints: usize,
) -> Result<Box<dyn Disturbance>, AnyError> {
    with_joints!(joints, N => {
        let typed = DisturbanceSource::<N>::Custom(Box::new(Sliced::<dyn SliceDisturbance, N>(d)));
        Ok(Box::new(typed) as Box<dyn Disturbance>)
    })
}
