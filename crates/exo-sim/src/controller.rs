//! The controller of a run: one of exo-core's built-in controllers, or one written elsewhere
//! (e.g. a Python object in the binding) behind [`CustomController`].

use crate::external::External;
use exo_core::{
    all_margins, hardware_margins, Chain, ComputedTorque, Controller, Error, HardwareMargins, LoopHardware,
    Pid, RbfInternals, RbfnnDob, RbfnnDobGains, RbfnnDobLoop, Reference, SVector, SafetyLayer, State,
    StepResult,
};

/// The RBFNN-DOB controller (eq. (58)) of any network input size and width, seen through what
/// the harness and the binding need of it. Implemented for every [`RbfnnDob`]`<f64, N, IN, H>`.
pub trait AdaptiveController<const N: usize>: Controller<f64, N> + Send + Sync {
    /// z, ω̂ᵀΦ, ‖ω̂‖_F and Q̂ of the last step (see [`RbfnnDob::internals`]).
    fn internals(&self) -> RbfInternals<f64, N>;
    /// The gains Λ, K_obs, K_l, α, ξ, σ.
    fn gains(&self) -> &RbfnnDobGains<f64, N>;
    /// The gains with the loop gain of this controller's own network (exo-core's
    /// [`RbfnnDob::loop_gains`]), what its margins through hardware are taken on.
    fn loop_gains(&self) -> RbfnnDobLoop<f64, N>;
    /// Hidden units H.
    fn units(&self) -> usize;
    /// Network inputs IN.
    fn inputs(&self) -> usize;
    /// ω̂, row-major (units × joints).
    fn weights(&self) -> Vec<f64>;
    /// The centres, row-major (units × inputs).
    fn centers(&self) -> Vec<f64>;
    /// The widths σ_i (units).
    fn widths(&self) -> Vec<f64>;
    /// The delay compensation d, control periods (see [`RbfnnDob::delay_compensation`]).
    fn delay_compensation(&self) -> usize;
    /// Bounded adaptation: ‖ω̂_j‖ ≤ weight_j and |Q̂_j| ≤ disturbance_j (None: unbounded).
    /// The error names the bound ("weight_bound" or "disturbance_bound") that was refused.
    fn set_adaptation_bounds(
        &mut self,
        weight: Option<SVector<f64, N>>,
        disturbance: Option<SVector<f64, N>>,
    ) -> Result<(), (&'static str, Error)>;
    /// Steps since reset in which (the weight bound, the disturbance bound) was reached.
    fn bound_hits(&self) -> (u64, u64);
    /// A copy in a new box.
    fn boxed_clone(&self) -> Box<dyn AdaptiveController<N>>;
    /// The rehabilitation mode ([`exo_core::ModalController`], `crate::modes`); None for the
    /// plain RBFNN-DOB (always eq. (58)).
    fn mode(&self) -> Option<exo_core::Mode<f64, N>> {
        None
    }
    /// Switches the rehabilitation mode bumplessly; the plain RBFNN-DOB refuses every mode but
    /// tracking with `Error::InvalidSetting { setting: Setting::Mode }`.
    fn set_mode(&mut self, mode: exo_core::Mode<f64, N>) -> Result<(), Error> {
        match mode {
            exo_core::Mode::Tracking => Ok(()),
            _ => Err(Error::InvalidSetting { setting: exo_core::Setting::Mode }),
        }
    }
    /// The patient's estimated joint torque of the last step, N·m; None without modes.
    fn effort(&self) -> Option<SVector<f64, N>> {
        None
    }
}

impl<const N: usize, const IN: usize, const H: usize> AdaptiveController<N> for RbfnnDob<f64, N, IN, H> {
    fn internals(&self) -> RbfInternals<f64, N> {
        RbfnnDob::internals(self)
    }
    fn gains(&self) -> &RbfnnDobGains<f64, N> {
        RbfnnDob::gains(self)
    }
    fn loop_gains(&self) -> RbfnnDobLoop<f64, N> {
        RbfnnDob::loop_gains(self)
    }
    fn units(&self) -> usize {
        H
    }
    fn delay_compensation(&self) -> usize {
        RbfnnDob::delay_compensation(self)
    }
    fn inputs(&self) -> usize {
        IN
    }
    fn weights(&self) -> Vec<f64> {
        let w = self.network().weights();
        (0..H).flat_map(|h| (0..N).map(move |j| w.get((h, j)).copied().unwrap_or(0.0))).collect()
    }
    fn centers(&self) -> Vec<f64> {
        let m = self.network().centers();
        (0..H).flat_map(|h| (0..IN).map(move |i| m.get((i, h)).copied().unwrap_or(0.0))).collect()
    }
    fn widths(&self) -> Vec<f64> {
        self.network().widths().as_slice().to_vec()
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
        (self.weight_bound_hits(), self.disturbance_bound_hits())
    }
    fn boxed_clone(&self) -> Box<dyn AdaptiveController<N>> {
        Box::new(*self)
    }
}

/// One of exo-core's controllers.
pub enum BuiltinController<const N: usize> {
    /// The RBFNN-DOB controller, eq. (58) (boxed: it holds the network).
    RbfnnDob(Box<dyn AdaptiveController<N>>),
    /// PID.
    Pid(Pid<f64, N>),
    /// Computed torque on the nominal model.
    ComputedTorque(ComputedTorque<f64, N>),
    /// A built-in controller inside the safety layer.
    Safe(Box<SafetyLayer<f64, N, BuiltinController<N>>>),
}

impl<const N: usize> Clone for BuiltinController<N> {
    fn clone(&self) -> Self {
        match self {
            Self::RbfnnDob(c) => Self::RbfnnDob(c.boxed_clone()),
            Self::Pid(c) => Self::Pid(*c),
            Self::ComputedTorque(c) => Self::ComputedTorque(*c),
            Self::Safe(c) => Self::Safe(c.clone()),
        }
    }
}

impl<const N: usize> BuiltinController<N> {
    /// The RBFNN controller's internals (also inside a safety layer); None for the baselines.
    pub fn internals(&self) -> Option<RbfInternals<f64, N>> {
        match self {
            Self::RbfnnDob(c) => Some(c.internals()),
            Self::Pid(_) | Self::ComputedTorque(_) => None,
            Self::Safe(l) => l.inner().internals(),
        }
    }

    /// The RBFNN controller, also inside a safety layer.
    pub fn adaptive(&self) -> Option<&dyn AdaptiveController<N>> {
        match self {
            Self::RbfnnDob(c) => Some(c.as_ref()),
            Self::Safe(l) => l.inner().adaptive(),
            _ => None,
        }
    }

    /// The RBFNN controller, mutably (not inside a safety layer: the layer owns its copy).
    pub fn adaptive_mut(&mut self) -> Option<&mut (dyn AdaptiveController<N> + 'static)> {
        match self {
            Self::RbfnnDob(c) => Some(c.as_mut()),
            _ => None,
        }
    }

    /// The gains' discrete-time stability margins on `chain` at control period `dt` (s):
    /// (each joint's, the coupled velocity loop's), exo-core's [`all_margins`]; inside a safety
    /// layer those of the controller it wraps.
    pub fn stability_margins(&self, chain: &Chain<f64, N>, dt: f64) -> Result<(SVector<f64, N>, f64), Error> {
        match self {
            Self::RbfnnDob(c) => all_margins(c.gains(), chain, dt),
            Self::Pid(c) => all_margins(c.gains(), chain, dt),
            Self::ComputedTorque(c) => all_margins(c.gains(), chain, dt),
            Self::Safe(l) => l.inner().stability_margins(chain, dt),
        }
    }

    /// The gains' margins through the hardware `hw` (exo-core's [`hardware_margins`]): each
    /// joint's, the coupled mode's and the torque ripple of the encoder; inside a safety layer
    /// those of the controller it wraps.
    pub fn hardware_margins(
        &self,
        chain: &Chain<f64, N>,
        dt: f64,
        hw: &LoopHardware<f64>,
    ) -> Result<HardwareMargins<f64, N>, Error> {
        match self {
            Self::RbfnnDob(c) => hardware_margins(&c.loop_gains(), chain, dt, hw),
            Self::Pid(c) => hardware_margins(c.gains(), chain, dt, hw),
            Self::ComputedTorque(c) => hardware_margins(c.gains(), chain, dt, hw),
            Self::Safe(l) => l.inner().hardware_margins(chain, dt, hw),
        }
    }

    /// A short name: "rbfnn_dob", "pid", "computed_torque" or "safety_layer".
    pub fn kind(&self) -> &'static str {
        match self {
            Self::RbfnnDob(_) => "rbfnn_dob",
            Self::Pid(_) => "pid",
            Self::ComputedTorque(_) => "computed_torque",
            Self::Safe(_) => "safety_layer",
        }
    }
}

impl<const N: usize> Controller<f64, N> for BuiltinController<N> {
    fn reset(&mut self) {
        match self {
            Self::RbfnnDob(c) => c.reset(),
            Self::Pid(c) => c.reset(),
            Self::ComputedTorque(c) => c.reset(),
            Self::Safe(c) => c.reset(),
        }
    }

    fn step(&mut self, t: f64, s: &State<f64, N>, r: &Reference<f64, N>, dt: f64) -> StepResult<f64, N> {
        match self {
            Self::RbfnnDob(c) => c.step(t, s, r, dt),
            Self::Pid(c) => c.step(t, s, r, dt),
            Self::ComputedTorque(c) => c.step(t, s, r, dt),
            Self::Safe(c) => c.step(t, s, r, dt),
        }
    }

    /// The safety layer checks the counter; the controllers ignore it.
    fn step_with_sequence(
        &mut self,
        t: f64,
        s: &State<f64, N>,
        r: &Reference<f64, N>,
        dt: f64,
        sequence: u64,
    ) -> StepResult<f64, N> {
        match self {
            Self::Safe(c) => c.step_with_sequence(t, s, r, dt, sequence),
            _ => self.step(t, s, r, dt),
        }
    }

    fn brake(&self) -> bool {
        matches!(self, Self::Safe(c) if c.brake())
    }
}

/// A controller defined outside exo-core (e.g. a Python object): any [`External`] controller.
/// `needs_gil` tells the harness' user that stepping it calls back into an interpreter, so the
/// run must not release it.
pub trait CustomController<const N: usize>: Controller<f64, N> + External {}

impl<const N: usize, T: Controller<f64, N> + External> CustomController<N> for T {}

/// The controller of a run.
pub enum AnyController<const N: usize> {
    /// A built-in controller (no interpreter needed).
    Builtin(BuiltinController<N>),
    /// A controller defined elsewhere.
    Custom(Box<dyn CustomController<N>>),
}

impl<const N: usize> AnyController<N> {
    /// The controller's internals after its last step, where it has them.
    pub fn internals(&self) -> Option<RbfInternals<f64, N>> {
        match self {
            Self::Builtin(c) => c.internals(),
            Self::Custom(_) => None,
        }
    }

    /// (mode number, patient-effort estimate τ̂_h N·m) after the last step of a controller with
    /// modes (`exo_core::ModalController`, also inside a safety layer), else None: the record's
    /// `mode` and `effort` columns.
    pub fn modal(&self) -> Option<(f64, SVector<f64, N>)> {
        let Self::Builtin(c) = self else { return None };
        let a = c.adaptive()?;
        Some((f64::from(a.mode()?.kind() as u8), a.effort()?))
    }

    /// True when stepping it needs the caller's interpreter lock.
    pub fn needs_gil(&self) -> bool {
        match self {
            Self::Builtin(_) => false,
            Self::Custom(c) => c.needs_gil(),
        }
    }
}

impl<const N: usize> Controller<f64, N> for AnyController<N> {
    fn reset(&mut self) {
        match self {
            Self::Builtin(c) => c.reset(),
            Self::Custom(c) => c.reset(),
        }
    }

    fn step(&mut self, t: f64, s: &State<f64, N>, r: &Reference<f64, N>, dt: f64) -> StepResult<f64, N> {
        match self {
            Self::Builtin(c) => c.step(t, s, r, dt),
            Self::Custom(c) => c.step(t, s, r, dt),
        }
    }

    fn step_with_sequence(
        &mut self,
        t: f64,
        s: &State<f64, N>,
        r: &Reference<f64, N>,
        dt: f64,
        sequence: u64,
    ) -> StepResult<f64, N> {
        match self {
            Self::Builtin(c) => c.step_with_sequence(t, s, r, dt, sequence),
            Self::Custom(c) => c.step_with_sequence(t, s, r, dt, sequence),
        }
    }

    fn brake(&self) -> bool {
        match self {
            Self::Builtin(c) => c.brake(),
            Self::Custom(c) => c.brake(),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use exo_core::{exoskeleton_arm, PidGains};

    /// A controller's margins are exo-core's `all_margins` of its gains, and a safety layer's
    /// are those of the controller it wraps (bitwise).
    #[test]
    fn stability_margins_are_the_gains_and_a_layer_passes_them_through() {
        let arm = exoskeleton_arm::<f64>(1.75, 75.0).unwrap();
        let gains = PidGains::<f64, 4>::paper();
        let expected = all_margins(&gains, &arm, 1e-3).unwrap();
        let pid = Pid::new(gains).unwrap();
        let layer = SafetyLayer::with_defaults(BuiltinController::Pid(pid), arm).unwrap();
        let bits = |(m, c): (SVector<f64, 4>, f64)| (m.map(f64::to_bits), c.to_bits());
        for c in [BuiltinController::Pid(pid), BuiltinController::Safe(Box::new(layer))] {
            let got = c.stability_margins(&arm, 1e-3).unwrap();
            assert_eq!(bits(got), bits(expected), "{}", c.kind());
        }
        assert_eq!(
            BuiltinController::Pid(pid).stability_margins(&arm, 0.0).err(),
            Some(Error::InvalidTimeStep)
        );
    }
}
