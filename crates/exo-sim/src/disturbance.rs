//! The disturbance of a run: d = τ_h − F_ext added to τ_c in the plant (eq. (1)).

use exo_core::{
    ActiveAssisted, Chain, Disturbance, FourierTorque, PaperDisturbance, PassiveJoint, Resistive, SMatrix,
    SVector, State, VoluntaryPatient, ARM_JOINTS, FOURIER_HARMONICS,
};

use crate::external::External;
use crate::gains::{BuildError, Gain};
use crate::reference::BuiltinReference;

/// A built-in disturbance model, composable (sums and scaled parts).
#[derive(Clone)]
pub enum DisturbanceModel<const N: usize> {
    /// d = 0.
    None,
    /// A closed-form d(t, q, q̇), e.g. the paper's τ_h − F_ext of eqs. (73)–(74), defined for its
    /// arm only (the binding passes a function calling `PaperDisturbance` at that joint count).
    Function(fn(f64, &State<f64, N>) -> SVector<f64, N>),
    /// A relaxed patient's passive stiffness and damping.
    Passive(PassiveJoint<f64, N>),
    /// A delayed fraction of the nominal inverse dynamics along a reference.
    ActiveAssisted(Box<ActiveAssisted<f64, N, BuiltinReference<N>>>),
    /// A torque opposing the motion.
    Resistive(Resistive<f64, N>),
    /// A periodic external torque (a Fourier series in t).
    Fourier(FourierTorque<f64, N>),
    /// The sum of the parts.
    Sum(Vec<DisturbanceModel<N>>),
    /// A part times a factor.
    Scaled(Box<DisturbanceModel<N>>, f64),
    /// A voluntary patient following an intended motion with their own limb (issue 33,
    /// `exo_core::VoluntaryPatient`).
    Voluntary(Box<VoluntaryPatient<f64, N, BuiltinReference<N>>>),
}

impl<const N: usize> Disturbance<f64, N> for DisturbanceModel<N> {
    fn torque(&mut self, t: f64, s: &State<f64, N>) -> SVector<f64, N> {
        match self {
            Self::None => SVector::zeros(),
            Self::Function(f) => f(t, s),
            Self::Passive(p) => p.torque(t, s),
            Self::ActiveAssisted(a) => a.torque(t, s),
            Self::Resistive(r) => r.torque(t, s),
            Self::Fourier(f) => f.torque(t, s),
            Self::Sum(parts) => parts.iter_mut().fold(SVector::zeros(), |acc, p| acc + p.torque(t, s)),
            Self::Scaled(inner, k) => inner.torque(t, s) * *k,
            Self::Voluntary(v) => v.torque(t, s),
        }
    }

    fn reset(&mut self) {
        match self {
            Self::Passive(p) => p.reset(),
            Self::ActiveAssisted(a) => a.reset(),
            Self::Resistive(r) => r.reset(),
            Self::Sum(parts) => parts.iter_mut().for_each(Disturbance::reset),
            Self::Scaled(inner, _) => inner.reset(),
            Self::Voluntary(v) => v.reset(),
            Self::None | Self::Function(_) | Self::Fourier(_) => {}
        }
    }
}

impl DisturbanceModel<4> {
    /// The paper's τ_h − F_ext, eqs. (73)–(74), for its 4-joint arm.
    pub fn paper() -> Self {
        Self::Function(|t, s| PaperDisturbance.torque(t, s))
    }

    /// The paper's interaction torque τ_h alone, eq. (73).
    pub fn paper_interaction() -> Self {
        Self::Function(|_, s| PaperDisturbance::human_torque(s))
    }

    /// The paper's external disturbance alone, −F_ext of eq. (74).
    pub fn paper_external() -> Self {
        Self::Function(|t, _| -PaperDisturbance::external_force(t))
    }
}

impl<const N: usize> DisturbanceModel<N> {
    /// [`DisturbanceModel::paper`] as a model for `N` joints, the name `"paper"` of a run's
    /// disturbance (the binding's default); on another joint count an error naming it and what
    /// to give instead.
    pub fn paper_for() -> Result<Self, BuildError> {
        let paper: Box<dyn core::any::Any> = Box::new(DisturbanceModel::<ARM_JOINTS>::paper());
        paper.downcast::<Self>().map(|m| *m).map_err(|_| {
            BuildError::Invalid(format!(
                "disturbance: 'paper' (the default; eqs. (73), (74)) does not fit a plant of {N} joints: it is the paper's, for its {ARM_JOINTS} joints; pass 'none', an exo disturbance for {N} joints or a callable f(t, q, qd) -> ({N},)"
            ))
        })
    }
}

/// Which default patient [`DisturbanceModel::for_arm`] scales to an arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HumanModel {
    /// A relaxed patient's passive stiffness and damping ([`PassiveJoint::for_arm`]).
    Passive,
    /// A patient resisting the motion ([`Resistive::for_arm`]).
    Resistive,
    /// The paper's external disturbance −F_ext of eq. (74) ([`FourierTorque::external_for_arm`]).
    External,
}

impl HumanModel {
    /// Every model, with its name.
    pub const ALL: [(&'static str, HumanModel); 3] =
        [("passive", Self::Passive), ("resistive", Self::Resistive), ("external", Self::External)];

    /// The model called `name`, else an error listing the names.
    pub fn from_name(name: &str) -> Result<Self, BuildError> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, m)| *m).ok_or_else(|| {
            let names = Self::ALL.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ");
            BuildError::Invalid(format!("kind: expected one of {names}, got {name:?}"))
        })
    }
}

impl<const N: usize> DisturbanceModel<N> {
    /// The default patient `kind` scaled to the joints of `chain` by their effective inertia
    /// (`exo_core::human_scale`).
    pub fn for_arm(chain: &Chain<f64, N>, kind: HumanModel) -> Result<Self, BuildError> {
        let core = |error| BuildError::Core { context: "for_arm", error };
        Ok(match kind {
            HumanModel::Passive => Self::Passive(PassiveJoint::for_arm(chain).map_err(core)?),
            HumanModel::Resistive => Self::Resistive(Resistive::for_arm(chain).map_err(core)?),
            HumanModel::External => Self::Fourier(FourierTorque::external_for_arm(chain).map_err(core)?),
        })
    }
}

/// A patient model as given (gains as numbers or per joint), validated once by [`Self::build`]:
/// every error names the argument, what was expected and what was given.
// Built once per Python call: the size of its variants does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Clone)]
pub enum DisturbanceSpec<const N: usize> {
    /// τ = −K (q − rest) − B q̇: stiffness K N·m/rad and damping B N·m·s/rad (≥ 0), rest rad.
    Passive {
        /// K, N·m/rad.
        stiffness: Gain,
        /// B, N·m·s/rad.
        damping: Gain,
        /// The rest posture, rad.
        rest: SVector<f64, N>,
    },
    /// τ(t) = fraction ∘ ID_nominal(reference at max(t − delay, 0)).
    ActiveAssisted {
        /// The model whose inverse dynamics the patient supplies.
        nominal: Chain<f64, N>,
        /// The motion the patient follows.
        reference: BuiltinReference<N>,
        /// The supplied fraction per joint (≥ 0).
        fraction: Gain,
        /// The patient's lag, s (≥ 0).
        delay: f64,
    },
    /// τ = −damping q̇ − friction tanh(q̇ / speed).
    Resistive {
        /// N·m·s/rad (≥ 0).
        damping: Gain,
        /// N·m (≥ 0).
        friction: Gain,
        /// The speed of the friction's smooth sign, rad/s (> 0).
        speed: f64,
    },
    /// d_i(t) = mean_i + Σ_k cos_ik cos(2π k f t) + sin_ik sin(2π k f t), k = 1 … 4.
    Fourier {
        /// N·m.
        mean: SVector<f64, N>,
        /// N·m, one column per harmonic.
        cos: SMatrix<f64, N, FOURIER_HARMONICS>,
        /// N·m, one column per harmonic.
        sin: SMatrix<f64, N, FOURIER_HARMONICS>,
        /// The fundamental frequency f, Hz (finite, ≥ 0).
        frequency: f64,
    },
}

impl<const N: usize> DisturbanceSpec<N> {
    /// The model, every value checked.
    pub fn build(self) -> Result<DisturbanceModel<N>, BuildError> {
        let invalid = |m: String| Err(BuildError::Invalid(m));
        let core = |context: &'static str| move |error| BuildError::Core { context, error };
        Ok(match self {
            Self::Passive { stiffness, damping, rest } => {
                let (k, b) = (stiffness.nonnegative("stiffness")?, damping.nonnegative("damping")?);
                DisturbanceModel::Passive(PassiveJoint::new(k, b, rest).map_err(core("passive"))?)
            }
            Self::ActiveAssisted { nominal, reference, fraction, delay } => {
                if !delay.is_finite() {
                    return invalid(format!("delay: expected a finite number, got {delay}"));
                }
                if delay < 0.0 {
                    return invalid(format!("delay: expected a number >= 0 s, got {delay}"));
                }
                let beta = fraction.nonnegative("fraction")?;
                let a =
                    ActiveAssisted::new(nominal, reference, beta, delay).map_err(core("active_assisted"))?;
                DisturbanceModel::ActiveAssisted(Box::new(a))
            }
            Self::Resistive { damping, friction, speed } => {
                crate::positive("speed", speed, "rad/s").map_err(BuildError::Invalid)?;
                let (b, f) = (damping.nonnegative("damping")?, friction.nonnegative("friction")?);
                DisturbanceModel::Resistive(Resistive::new(b, f, speed).map_err(core("resistive"))?)
            }
            Self::Fourier { mean, cos, sin, frequency } => {
                if !(frequency.is_finite() && frequency >= 0.0) {
                    return invalid(format!("frequency: expected a finite number >= 0 Hz, got {frequency}"));
                }
                DisturbanceModel::Fourier(
                    FourierTorque::new(mean, cos, sin, frequency).map_err(core("fourier"))?,
                )
            }
        })
    }
}

/// A disturbance defined outside exo-core (e.g. a Python callable): any [`External`]
/// disturbance.
pub trait CustomDisturbance<const N: usize>: Disturbance<f64, N> + External {}

impl<const N: usize, T: Disturbance<f64, N> + External> CustomDisturbance<N> for T {}

/// The disturbance of a run.
pub enum DisturbanceSource<const N: usize> {
    /// A built-in model.
    Model(DisturbanceModel<N>),
    /// One defined elsewhere.
    Custom(Box<dyn CustomDisturbance<N>>),
}

impl<const N: usize> DisturbanceSource<N> {
    /// True when evaluating it needs the caller's interpreter lock.
    pub fn needs_gil(&self) -> bool {
        match self {
            Self::Model(_) => false,
            Self::Custom(d) => d.needs_gil(),
        }
    }
}

impl<const N: usize> Disturbance<f64, N> for DisturbanceSource<N> {
    fn torque(&mut self, t: f64, s: &State<f64, N>) -> SVector<f64, N> {
        match self {
            Self::Model(d) => d.torque(t, s),
            Self::Custom(d) => d.torque(t, s),
        }
    }

    fn reset(&mut self) {
        match self {
            Self::Model(d) => d.reset(),
            Self::Custom(d) => d.reset(),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn message<T>(r: Result<T, BuildError>) -> String {
        match r {
            Err(e) => e.to_string(),
            Ok(_) => String::from("built"),
        }
    }

    #[test]
    fn specs_are_checked_naming_the_argument() {
        let passive = |k: f64| DisturbanceSpec::<2>::Passive {
            stiffness: Gain::Scalar(k),
            damping: Gain::PerJoint(vec![0.1, 0.2]),
            rest: SVector::zeros(),
        };
        let mut d = passive(2.0).build().unwrap();
        let s = State { q: SVector::<f64, 2>::from([0.5, 0.0]), qd: SVector::zeros() };
        assert_eq!(d.torque(0.0, &s), SVector::<f64, 2>::from([-1.0, 0.0]));
        assert_eq!(
            message(passive(-1.0).build()),
            "stiffness: expected every value finite and >= 0, got -1 at joint 0"
        );
        let resistive = |speed| DisturbanceSpec::<2>::Resistive {
            damping: Gain::Scalar(1.0),
            friction: Gain::Scalar(0.5),
            speed,
        };
        assert!(resistive(0.1).build().is_ok());
        assert_eq!(message(resistive(0.0).build()), "speed: expected a finite number > 0 rad/s, got 0");
    }

    #[test]
    fn the_paper_models_add_up() {
        let s = State {
            q: SVector::<f64, 4>::from([0.1, 0.2, 0.3, 0.4]),
            qd: SVector::<f64, 4>::from([0.5, -0.5, 0.2, 0.0]),
        };
        let whole = DisturbanceModel::paper().torque(1.3, &s);
        let parts = DisturbanceModel::paper_interaction().torque(1.3, &s)
            + DisturbanceModel::paper_external().torque(1.3, &s);
        assert!((whole - parts).norm() < 1e-12, "{whole} vs {parts}");
    }

    /// "paper" is the paper's model on its 4 joints and refused, naming the way out, on 5.
    #[test]
    fn the_paper_model_by_name_fits_the_paper_joint_count_only() {
        let s = State {
            q: SVector::<f64, 4>::from([0.1, 0.2, 0.3, 0.4]),
            qd: SVector::from([0.5, -0.5, 0.2, 0.0]),
        };
        let mut named = DisturbanceModel::<4>::paper_for().unwrap();
        assert_eq!(named.torque(1.3, &s), DisturbanceModel::paper().torque(1.3, &s));
        assert_eq!(
            message(DisturbanceModel::<5>::paper_for()),
            "disturbance: 'paper' (the default; eqs. (73), (74)) does not fit a plant of 5 joints: it is the paper's, for its 4 joints; pass 'none', an exo disturbance for 5 joints or a callable f(t, q, qd) -> (5,)"
        );
    }

    #[test]
    fn the_patients_for_an_arm_are_named_and_the_fourier_spec_is_checked() {
        assert_eq!(
            message(HumanModel::from_name("tremor").map(|_| ())),
            "kind: expected one of passive, resistive, external, got \"tremor\""
        );
        let arm =
            exo_core::exoskeleton_arm::<f64>(exo_core::DEFAULT_BODY.0, exo_core::DEFAULT_BODY.1).unwrap();
        let s = State { q: SVector::<f64, 4>::zeros(), qd: SVector::zeros() };
        let scale = exo_core::human_scale(&arm).unwrap();
        let mut external = DisturbanceModel::for_arm(&arm, HumanModel::External).unwrap();
        let paper = DisturbanceModel::paper_external().torque(2.1, &s);
        assert!((external.torque(2.1, &s) - paper.component_mul(&scale)).norm() < 1e-12);
        for (_, kind) in HumanModel::ALL {
            assert!(DisturbanceModel::for_arm(&arm, kind).is_ok());
        }
        let fourier = |frequency| DisturbanceSpec::<1>::Fourier {
            mean: SVector::from([1.0]),
            cos: SMatrix::from_row_slice(&[0.5, 0.0, 0.0, 0.0]),
            sin: SMatrix::zeros(),
            frequency,
        };
        let s1 = State { q: SVector::<f64, 1>::zeros(), qd: SVector::zeros() };
        assert!((fourier(0.25).build().unwrap().torque(2.0, &s1).x - 0.5).abs() < 1e-12); // cos π = −1
        assert_eq!(message(fourier(-1.0).build()), "frequency: expected a finite number >= 0 Hz, got -1");
    }
}
