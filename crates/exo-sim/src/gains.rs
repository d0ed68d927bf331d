//! The built-in controllers built from their gains as a caller gives them (one number for every
//! joint or one per joint), for any joint count `N`: each gain is checked once, here, and every
//! error names the gain, what was expected and what was given.

use exo_core::{
    Chain, ComputedTorque, ComputedTorqueGains, Error, ObserverSign, Pid, PidGains, RbfInput, RbfnnDob,
    RbfnnDobGains, SMatrix, SVector,
};

use crate::controller::BuiltinController;

/// A gain as given: one value for every joint, or one per joint.
#[derive(Debug, Clone, PartialEq)]
pub enum Gain {
    /// The same value on every joint.
    Scalar(f64),
    /// One value per joint, in chain order.
    PerJoint(Vec<f64>),
}

/// Why a controller could not be built.
#[derive(Debug, Clone, PartialEq)]
pub enum BuildError {
    /// A gain or setting out of range or of the wrong length: `"{arg}: expected …, got …"`.
    Invalid(String),
    /// The core refused the controller (`context` names the controller).
    Core {
        /// The controller being built.
        context: &'static str,
        /// The core's error.
        error: Error,
    },
}

impl core::fmt::Display for BuildError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Invalid(m) => f.write_str(m),
            Self::Core { context, error } => write!(f, "{context}: {error}"),
        }
    }
}

impl std::error::Error for BuildError {}

/// The lower bound a gain must respect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Floor {
    /// ≥ 0.
    Zero,
    /// > 0.
    Positive,
}

impl Gain {
    /// The values on `N` joints, each finite and ≥ 0 (an error names `name`).
    pub fn nonnegative<const N: usize>(&self, name: &str) -> Result<SVector<f64, N>, BuildError> {
        self.resolve(name, Floor::Zero)
    }

    /// The values on `N` joints, each finite and > 0 (an error names `name`).
    pub fn positive<const N: usize>(&self, name: &str) -> Result<SVector<f64, N>, BuildError> {
        self.resolve(name, Floor::Positive)
    }

    /// The gain on `N` joints, each value finite and at or above `floor`.
    fn resolve<const N: usize>(&self, name: &str, floor: Floor) -> Result<SVector<f64, N>, BuildError> {
        let v: SVector<f64, N> = match self {
            Self::Scalar(x) => SVector::repeat(*x),
            Self::PerJoint(v) if v.len() == N => SVector::from_column_slice(v),
            Self::PerJoint(v) => {
                return Err(BuildError::Invalid(format!(
                    "{name}: expected a number or an array of shape ({N},), got an array of shape ({},)",
                    v.len()
                )))
            }
        };
        let bad = |x: f64| !x.is_finite() || x < 0.0 || (floor == Floor::Positive && x == 0.0);
        match v.iter().enumerate().find(|(_, x)| bad(**x)) {
            Some((i, x)) => {
                let want = if floor == Floor::Zero { ">= 0" } else { "> 0" };
                Err(BuildError::Invalid(format!(
                    "{name}: expected every value finite and {want}, got {x} at joint {i}"
                )))
            }
            None => Ok(v),
        }
    }
}

fn core(context: &'static str) -> impl Fn(Error) -> BuildError {
    move |error| BuildError::Core { context, error }
}

/// PID τ = K_p e + K_i ∫e + K_d ė, e = q_d − q (the paper's baseline, §4): K_p N·m/rad,
/// K_i N·m/(rad·s), K_d N·m·s/rad, each ≥ 0.
#[derive(Debug, Clone, PartialEq)]
pub struct PidConfig {
    /// K_p, N·m/rad (the paper: 3).
    pub kp: Gain,
    /// K_i, N·m/(rad·s) (the paper: 2.5).
    pub ki: Gain,
    /// K_d, N·m·s/rad (the paper: 0.1).
    pub kd: Gain,
}

impl PidConfig {
    /// The PID controller of `N` joints.
    pub fn build<const N: usize>(&self) -> Result<BuiltinController<N>, BuildError> {
        let gains = PidGains {
            kp: self.kp.resolve("kp", Floor::Zero)?,
            ki: self.ki.resolve("ki", Floor::Zero)?,
            kd: self.kd.resolve("kd", Floor::Zero)?,
        };
        Ok(BuiltinController::Pid(Pid::new(gains).map_err(core("PidController"))?))
    }
}

/// Computed torque on the nominal model, τ = ID(q, q̇, q̈_d + K_d ė + K_p e + K_i ∫e) + D ė:
/// K_p 1/s², K_i 1/s³, K_d 1/s (usually a triple pole, 3ω², ω³, 3ω with ω ≈ 30 rad/s) and the
/// joint damping D N·m·s/rad, each ≥ 0.
#[derive(Debug, Clone, PartialEq)]
pub struct ComputedTorqueConfig {
    /// K_p, 1/s².
    pub kp: Gain,
    /// K_i, 1/s³.
    pub ki: Gain,
    /// K_d, 1/s.
    pub kd: Gain,
    /// D, N·m·s/rad.
    pub damping: Gain,
}

impl ComputedTorqueConfig {
    /// The controller of `N` joints on `nominal`.
    pub fn build<const N: usize>(&self, nominal: &Chain<f64, N>) -> Result<BuiltinController<N>, BuildError> {
        let gains = ComputedTorqueGains {
            kp: self.kp.resolve("kp", Floor::Zero)?,
            ki: self.ki.resolve("ki", Floor::Zero)?,
            kd: self.kd.resolve("kd", Floor::Zero)?,
            damping: self.damping.resolve("damping", Floor::Zero)?,
        };
        let c = ComputedTorque::new(*nominal, gains).map_err(core("ComputedTorqueController"))?;
        Ok(BuiltinController::ComputedTorque(c))
    }
}

/// The paper's RBFNN controller with disturbance observer, eq. (58), and its settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RbfnnDobConfig {
    /// Λ of z = Λe + ė, eq. (15), 1/s (the paper: 10), > 0.
    pub lam: Gain,
    /// Observer gain K, eqs. (50)–(54), N·m·s/rad (the paper: 10), > 0.
    pub k_obs: Gain,
    /// K_l of eq. (58), N·m·s/rad (the paper: 10), > 0.
    pub k_l: Gain,
    /// α of eq. (58), > 0.
    pub alpha: Gain,
    /// Ξ, the weight learning rate of eq. (59), > 0.
    pub xi: Gain,
    /// σ, the weight leakage of eq. (59), ≥ 0.
    pub sigma: f64,
    /// RBF centres, row-major (units, inputs); None keeps the default grid.
    pub centers: Option<(Vec<f64>, [usize; 2])>,
    /// RBF widths (one for every unit or one per unit), > 0; None keeps the default.
    pub widths: Option<Gain>,
    /// The network's input x.
    pub input: RbfInput,
    /// Whether the network term is used.
    pub use_rbf: bool,
    /// Whether the observer term is used.
    pub use_observer: bool,
    /// The observer's sign convention.
    pub sign: ObserverSign,
    /// Whether the torque saturates at the nominal model's effort limits.
    pub saturate: bool,
    /// Delay compensation d, control periods (0: the paper's controller; usual 0–3, the
    /// device's actuation delay; `RbfnnDob::set_delay_compensation`).
    pub delay_compensation: usize,
}

impl RbfnnDobConfig {
    /// The controller of `N` joints on `nominal` with an `IN`-input network of `H` units
    /// (`IN` is N for x = q and 2N otherwise; the caller, knowing N, passes it as a constant).
    pub fn build<const N: usize, const IN: usize, const H: usize>(
        &self,
        nominal: &Chain<f64, N>,
    ) -> Result<BuiltinController<N>, BuildError> {
        Ok(BuiltinController::RbfnnDob(Box::new(self.rbfnn_dob::<N, IN, H>(nominal)?)))
    }

    /// The typed controller [`RbfnnDobConfig::build`] wraps (e.g. to put it in a
    /// [`exo_core::ModalController`]).
    pub fn rbfnn_dob<const N: usize, const IN: usize, const H: usize>(
        &self,
        nominal: &Chain<f64, N>,
    ) -> Result<RbfnnDob<f64, N, IN, H>, BuildError> {
        let want_in = if self.input == RbfInput::Q { N } else { 2 * N };
        if IN != want_in {
            return Err(BuildError::Invalid(format!(
                "inputs: the network needs {want_in} inputs for {N} joints, built with {IN}"
            )));
        }
        if !(self.sigma.is_finite() && self.sigma >= 0.0) {
            return Err(BuildError::Invalid(format!("sigma: expected a number >= 0, got {}", self.sigma)));
        }
        let gains = RbfnnDobGains {
            lambda: self.lam.resolve("lam", Floor::Positive)?,
            k_obs: self.k_obs.resolve("k_obs", Floor::Positive)?,
            k_l: self.k_l.resolve("k_l", Floor::Positive)?,
            alpha: self.alpha.resolve("alpha", Floor::Positive)?,
            xi: self.xi.resolve("xi", Floor::Positive)?,
            sigma: self.sigma,
        };
        let ctx = "RbfnnDobController";
        let mut c = RbfnnDob::<f64, N, IN, H>::with_default_network(*nominal, gains, self.input)
            .map_err(core(ctx))?;
        if self.centers.is_some() || self.widths.is_some() {
            let net = c.network();
            let centers = match &self.centers {
                Some((v, shape)) if *shape == [H, IN] => {
                    if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                        return Err(BuildError::Invalid(format!(
                            "centers: expected finite values, got {x} at flat index {i}"
                        )));
                    }
                    // Given one row per unit; the core stores one column per unit.
                    SMatrix::<f64, IN, H>::from_fn(|i, h| v.get(h * IN + i).copied().unwrap_or(0.0))
                }
                Some((_, [r, k])) => {
                    return Err(BuildError::Invalid(format!(
                        "centers: expected shape ({H}, {IN}), got shape ({r}, {k})"
                    )))
                }
                None => *net.centers(),
            };
            let widths = match &self.widths {
                Some(w) => w.resolve::<H>("widths", Floor::Positive)?,
                None => *net.widths(),
            };
            c.set_centers_widths(centers, widths).map_err(core(ctx))?;
        }
        c.set_use_rbf(self.use_rbf);
        c.set_use_observer(self.use_observer);
        c.set_observer_sign(self.sign);
        c.set_saturation(self.saturate);
        c.set_delay_compensation(self.delay_compensation).map_err(core(ctx))?;
        Ok(c)
    }
}

/// The network input named `name` (`"q"`, `"q_qd"` or `"e_ed"`, as [`RbfInput`]'s variants).
pub fn rbf_input(name: &str) -> Result<RbfInput, BuildError> {
    match name {
        "q" => Ok(RbfInput::Q),
        "q_qd" => Ok(RbfInput::QQd),
        "e_ed" => Ok(RbfInput::EEd),
        other => {
            Err(BuildError::Invalid(format!("inputs: expected one of 'q', 'q_qd', 'e_ed', got {other:?}")))
        }
    }
}

/// The observer sign convention named `name`: `"corrected"` (eq. (54) as derived) or
/// `"printed"` (as printed in the paper).
pub fn observer_sign(name: &str) -> Result<ObserverSign, BuildError> {
    match name {
        "corrected" => Ok(ObserverSign::Corrected),
        "printed" => Ok(ObserverSign::Printed),
        other => Err(BuildError::Invalid(format!(
            "observer_sign: expected 'corrected' or 'printed', got {other:?}"
        ))),
    }
}

/// PID gains by pole placement on the nominal diagonal inertia at `q0` (exo-core's
/// `PidGains::tuned`): `omega` rad/s > 0, `extra_damping` N·m·s/rad ≥ 0, each checked here.
pub fn tuned_pid_gains<const N: usize>(
    nominal: &Chain<f64, N>,
    q0: &SVector<f64, N>,
    omega: f64,
    extra_damping: f64,
) -> Result<PidGains<f64, N>, BuildError> {
    crate::positive("omega", omega, "rad/s").map_err(BuildError::Invalid)?;
    if !(extra_damping.is_finite() && extra_damping >= 0.0) {
        return Err(BuildError::Invalid(format!(
            "extra_damping: expected a finite number >= 0 N·m·s/rad, got {extra_damping}"
        )));
    }
    PidGains::tuned(nominal, q0, omega, extra_damping).map_err(core("PidController.tuned"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gain_of_another_length_or_out_of_range_is_named() {
        let e =
            PidConfig { kp: Gain::PerJoint(vec![1.0, 2.0]), ki: Gain::Scalar(0.0), kd: Gain::Scalar(0.0) }
                .build::<3>()
                .err();
        assert_eq!(
            e,
            Some(BuildError::Invalid(
                "kp: expected a number or an array of shape (3,), got an array of shape (2,)".into()
            ))
        );
        let e = PidConfig { kp: Gain::Scalar(1.0), ki: Gain::Scalar(-1.0), kd: Gain::Scalar(0.0) }
            .build::<2>()
            .err();
        assert_eq!(
            e,
            Some(BuildError::Invalid("ki: expected every value finite and >= 0, got -1 at joint 0".into()))
        );
        let pid =
            PidConfig { kp: Gain::Scalar(1.0), ki: Gain::Scalar(0.0), kd: Gain::PerJoint(vec![0.1; 5]) }
                .build::<5>()
                .ok();
        let table = pid.as_ref().map(crate::gains_of);
        let names = table.as_ref().map(|g| g.per_joint.iter().map(|(k, _)| *k).collect::<Vec<_>>());
        assert_eq!(names, Some(vec!["kp", "ki", "kd"]));
        let kd = table.as_ref().and_then(|g| g.per_joint.get(2).map(|(_, v)| *v));
        assert_eq!(kd, Some(SVector::<f64, 5>::repeat(0.1)));
        assert_eq!(table.map(|g| g.sigma), Some(None));
    }
}

#[cfg(test)]
mod name_tests {
    use super::*;

    #[test]
    fn names_and_tuning_are_checked() {
        assert_eq!(rbf_input("q_qd"), Ok(RbfInput::QQd));
        assert_eq!(
            rbf_input("x"),
            Err(BuildError::Invalid("inputs: expected one of 'q', 'q_qd', 'e_ed', got \"x\"".into()))
        );
        assert_eq!(observer_sign("printed"), Ok(ObserverSign::Printed));
        assert!(observer_sign("flipped").is_err());
        let Ok(arm) = exo_core::exoskeleton_arm(1.75, 70.0) else { return };
        let q0 = SVector::<f64, 4>::zeros();
        assert!(tuned_pid_gains(&arm, &q0, 20.0, 0.0).is_ok_and(|g| g.kp.iter().all(|k| *k > 0.0)));
        assert_eq!(
            tuned_pid_gains(&arm, &q0, -1.0, 0.0).err(),
            Some(BuildError::Invalid("omega: expected a finite number > 0 rad/s, got -1".into()))
        );
    }
}
