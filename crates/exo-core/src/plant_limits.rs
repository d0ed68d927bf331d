//! Joint limits in the simulated plant: range violations recorded by [`crate::simulate`]
//! ([`RangeViolations`]) and optional hard stops at the limits ([`HardStop`],
//! [`crate::SimConfig::hard_stops`]).
//!
//! # Hard stops
//!
//! A mechanical end stop modelled as a stiff one-sided spring-damper acting on the joint while
//! it is outside [lower, upper]: with penetration δ_i = q_i − upper_i > 0 (or q_i − lower_i < 0),
//!
//! τ_stop,i = −M_ii(q) (ω_s² δ_i + 2ζ ω_s q̇_i),  ω_s = ρ / h,  h = dt / substeps,
//!
//! clipped so that it only pushes the joint back into its range (never pulls it into the stop).
//! The stiffness is a rate on the joint's own inertia M_ii(q) (eq. (2)), so one setting suits any
//! arm: the stop alone would ring at ω_s, with damping ratio ζ. It is chosen for the integrator:
//! RK4 is stable for |λh| < 2.78 on the real axis and < 2.83 on the imaginary axis; with the
//! default ρ = [`HARD_STOP_STEP_FRACTION`] = 0.5 the stop's poles are at |λh| = 0.5 with
//! M_ii, and up to 0.5·√(M_ii / M_eff) where joints couple (≈ 1.1 for the strongest coupling of
//! the default arm, M_ii / M_eff ≈ 4.8), well inside. Two strongly coupled joints in their
//! stops at once can be faster still (up to ≈ 0.5·√(2 M_ii / M_eff)): for an arm whose
//! coupling ([`crate::EffectiveInertia::coupling`]) exceeds ≈ 15 there, lower ρ or raise
//! [`crate::SimConfig::substeps`]. Static penetration under a torque τ is
//! τ / (M_ii ω_s²): on the default wrist at 1 kHz (ω_s = 500 rad/s) its 10 N·m effort limit
//! pushes 0.011 rad into the stop. M(q) is evaluated only while some joint is outside its
//! range; inside the range the plant is exactly the one without stops.

use nalgebra::{RealField, SVector};

use crate::error::{Error, Setting};
use crate::model::Chain;

/// Default ρ = ω_s·h of [`HardStop`] (dimensionless): the stop's natural frequency times the
/// RK4 step. 0.5 keeps the stop well inside RK4's stability region (module docs). Usual range
/// 0.1 – 1.
pub const HARD_STOP_STEP_FRACTION: f64 = 0.5;

/// Default damping ratio ζ of [`HardStop`] (dimensionless): critical damping, the joint comes
/// off the stop without bouncing. Usual range 0.3 – 2.
pub const HARD_STOP_DAMPING_RATIO: f64 = 1.0;

/// A stiff spring-damper at each joint's position limits (module docs). `Default` gives
/// ρ = [`HARD_STOP_STEP_FRACTION`], ζ = [`HARD_STOP_DAMPING_RATIO`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HardStop<T> {
    /// ρ = ω_s·h: the stop's natural frequency ω_s (rad/s) times the RK4 step h = dt/substeps
    /// (s); dimensionless, in (0, 1]. Default 0.5.
    pub step_fraction: T,
    /// ζ, the stop's damping ratio (dimensionless, finite, ≥ 0). Default 1.
    pub damping_ratio: T,
}

impl<T: RealField + Copy> Default for HardStop<T> {
    fn default() -> Self {
        Self {
            step_fraction: nalgebra::convert(HARD_STOP_STEP_FRACTION),
            damping_ratio: nalgebra::convert(HARD_STOP_DAMPING_RATIO),
        }
    }
}

impl<T: RealField + Copy> HardStop<T> {
    /// Checks ρ finite in (0, 1] and ζ finite and ≥ 0 (`InvalidSetting { setting: HardStop }`).
    pub fn validate(&self) -> Result<(), Error> {
        let rho = self.step_fraction;
        let zeta = self.damping_ratio;
        if rho.is_finite() && rho > T::zero() && rho <= T::one() && zeta.is_finite() && zeta >= T::zero() {
            Ok(())
        } else {
            Err(Error::InvalidSetting { setting: Setting::HardStop })
        }
    }

    /// The stop torque τ_stop of every joint at (q, q̇) for RK4 step `h` (s), N·m (module docs).
    /// Zero, without evaluating M(q), while every joint is inside its range.
    pub fn torque<const N: usize>(
        &self,
        chain: &Chain<T, N>,
        q: &SVector<T, N>,
        qd: &SVector<T, N>,
        h: T,
    ) -> SVector<T, N> {
        let penetration = SVector::<T, N>::from_fn(|i, _| match (chain.joints().get(i), q.get(i)) {
            (Some(j), Some(&x)) if x > j.limits.upper => x - j.limits.upper,
            (Some(j), Some(&x)) if x < j.limits.lower => x - j.limits.lower,
            _ => T::zero(),
        });
        if penetration.iter().all(|d| *d == T::zero()) {
            return SVector::zeros();
        }
        let m = chain.mass_matrix_diagonal(q);
        let w = self.step_fraction / h;
        let two = T::one() + T::one();
        SVector::from_fn(|i, _| {
            let (Some(&d), Some(&mi), Some(&v)) = (penetration.get(i), m.get(i), qd.get(i)) else {
                return T::zero();
            };
            let push = -mi * (w * w * d + two * self.damping_ratio * w * v);
            if d > T::zero() {
                push.min(T::zero())
            } else if d < T::zero() {
                push.max(T::zero())
            } else {
                T::zero()
            }
        })
    }
}

/// Range violations of one joint over a run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RangeViolation<T> {
    /// Number of emitted steps whose measured position was outside [lower, upper].
    pub steps: usize,
    /// Largest distance outside the range, rad (0 if never outside).
    pub max_excursion: T,
    /// Time of the first step outside the range, s (`None` if never outside).
    pub first_time: Option<T>,
}

/// Per joint, the steps a run spent outside the joint's position limits ([`crate::Limits`]),
/// recorded by [`crate::simulate`] from every emitted sample in [`crate::SimOutcome`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeViolations<T, const N: usize> {
    /// One entry per joint, in chain order.
    pub joints: [RangeViolation<T>; N],
}

impl<T: RealField + Copy, const N: usize> Default for RangeViolations<T, N> {
    fn default() -> Self {
        Self { joints: [RangeViolation { steps: 0, max_excursion: T::zero(), first_time: None }; N] }
    }
}

impl<T: RealField + Copy, const N: usize> RangeViolations<T, N> {
    /// Records the measured positions `q` at time `t` (s) against `chain`'s limits.
    pub fn record(&mut self, chain: &Chain<T, N>, t: T, q: &SVector<T, N>) {
        for ((v, j), &x) in self.joints.iter_mut().zip(chain.joints().iter()).zip(q.iter()) {
            let outside = if x > j.limits.upper {
                x - j.limits.upper
            } else if x < j.limits.lower {
                j.limits.lower - x
            } else {
                continue;
            };
            v.steps = v.steps.saturating_add(1);
            v.max_excursion = v.max_excursion.max(outside);
            if v.first_time.is_none() {
                v.first_time = Some(t);
            }
        }
    }

    /// True when some joint left its range in some step.
    pub fn any(&self) -> bool {
        self.joints.iter().any(|v| v.steps > 0)
    }
}
