//! Velocity estimators a device runs in front of the controller: from the measured positions
//! q_k (rad) sampled every dt (s), an estimate of q̇_k (rad/s).
//!
//! All share one step API, [`VelocityEstimator`], so firmware can put any of them in front of
//! any [`crate::Controller`]; [`Estimator`] holds one of the built-in ones by value.
//!
//! | estimator | parameter | phase vs the exact q̇ at 100 Hz (1 kHz sampling) | noise on a quantised q |
//! |---|---|---|---|
//! | [`BackwardDifference`] | — | −18° (half a sample) | Δ/dt per count (largest) |
//! | [`LowPassDifference`] | cutoff f_c, Hz | −64° at 50 Hz, −30° at 200 Hz, −21° at 400 Hz | ≈ Δ/dt · √(π f_c dt) |
//! | [`AlphaBeta`] | bandwidth f_b, Hz | −76° at 100 Hz, −24° at 400 Hz | set by f_b |
//! | [`Levant`] | Lipschitz constant L, rad/s² | nonlinear: exact while \|q̈\| ≤ L | ≈ √(L Δ), chattering ≈ λ₀ L dt |
//!
//! The phase matters because the paper's controller closes its velocity loops near 100 – 160
//! Hz on the light wrist at 1 kHz (`docs/paper-notes.md`, reading 7): measured in
//! `docs/hardware.md`, a q̇ path lagging by more than about 40 – 50° there makes it diverge
//! (a 50 Hz low-pass does).

use nalgebra::{RealField, SVector};

use crate::error::{check_finite, check_positive_param, check_time_step, Error, HardwareParam, Input};

/// One step of a velocity estimator.
pub trait VelocityEstimator<T: RealField + Copy, const N: usize> {
    /// Starts at measured positions `q0` (rad) with a zero velocity estimate.
    fn reset(&mut self, q0: &SVector<T, N>);

    /// Takes the measured positions `q` (rad) of this sample, `dt` (s) after the previous one,
    /// and returns the velocity estimate, rad/s.
    ///
    /// Errors with `InvalidTimeStep` (dt not finite and > 0), `NonFinite { input: Position }`
    /// or `NonFiniteOutput`; the state is then left unchanged.
    fn update(&mut self, q: &SVector<T, N>, dt: T) -> Result<SVector<T, N>, Error>;
}

fn check_update<T: RealField + Copy, const N: usize>(q: &SVector<T, N>, dt: T) -> Result<(), Error> {
    check_time_step(dt)?;
    check_finite(q, Input::Position)
}

fn check_output<T: RealField + Copy, const N: usize>(v: &SVector<T, N>) -> Result<(), Error> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFiniteOutput)
    }
}

/// Backward difference v_k = (q_k − q_{k−1}) / dt: no parameter, half a sample of lag, and
/// every count of the encoder becomes a velocity step of Δ/dt (0.38 rad/s for 14 bit at 1 kHz).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BackwardDifference<T: RealField + Copy, const N: usize> {
    previous: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> BackwardDifference<T, N> {
    /// A difference starting from q = 0 (call [`VelocityEstimator::reset`] before a run).
    pub fn new() -> Self {
        Self { previous: SVector::zeros() }
    }
}

impl<T: RealField + Copy, const N: usize> Default for BackwardDifference<T, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: RealField + Copy, const N: usize> VelocityEstimator<T, N> for BackwardDifference<T, N> {
    fn reset(&mut self, q0: &SVector<T, N>) {
        self.previous = *q0;
    }

    fn update(&mut self, q: &SVector<T, N>, dt: T) -> Result<SVector<T, N>, Error> {
        check_update(q, dt)?;
        let v = (q - self.previous) / dt;
        check_output(&v)?;
        self.previous = *q;
        Ok(v)
    }
}

/// The backward difference through a first-order low-pass of cutoff f_c:
/// v_k = v_{k−1} + a (d_k − v_{k−1}), d_k = (q_k − q_{k−1}) / dt, a = 1 − exp(−2π f_c dt)
/// (the zero-order-hold discretisation of 1/(1 + s/(2π f_c))).
///
/// Parameter: cutoff f_c, Hz (finite, > 0; usual range 20 – 500 Hz, at most the Nyquist rate
/// 1/(2 dt)). It trades the difference's quantisation noise for a lag of 1/(2π f_c): 3.2 ms at
/// 50 Hz, 0.8 ms at 200 Hz.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPassDifference<T: RealField + Copy, const N: usize> {
    cutoff: T,
    previous: SVector<T, N>,
    velocity: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> LowPassDifference<T, N> {
    /// A filter of cutoff `cutoff_hz` (Hz). Errors with
    /// `InvalidHardware { param: EstimatorBandwidth }` unless finite and > 0.
    pub fn new(cutoff_hz: T) -> Result<Self, Error> {
        let cutoff = check_positive_param(cutoff_hz, HardwareParam::EstimatorBandwidth)?;
        Ok(Self { cutoff, previous: SVector::zeros(), velocity: SVector::zeros() })
    }

    /// The cutoff f_c, Hz.
    pub fn cutoff(&self) -> T {
        self.cutoff
    }
}

impl<T: RealField + Copy, const N: usize> VelocityEstimator<T, N> for LowPassDifference<T, N> {
    fn reset(&mut self, q0: &SVector<T, N>) {
        self.previous = *q0;
        self.velocity = SVector::zeros();
    }

    fn update(&mut self, q: &SVector<T, N>, dt: T) -> Result<SVector<T, N>, Error> {
        check_update(q, dt)?;
        let a = T::one() - (-T::two_pi() * self.cutoff * dt).exp();
        let d = (q - self.previous) / dt;
        let v = self.velocity + (d - self.velocity) * a;
        check_output(&v)?;
        self.previous = *q;
        self.velocity = v;
        Ok(v)
    }
}

/// A critically damped alpha-beta (g-h) tracker, the steady-state Kalman filter of a
/// constant-velocity model: predict x⁻ = x + v dt, residual r = q − x⁻, correct x = x⁻ + α r,
/// v = v + (β / dt) r. With θ = exp(−2π f_b dt), α = 1 − θ², β = (1 − θ)² places both poles of
/// the error dynamics at θ (critical damping; Brookner, "Tracking and Kalman Filtering Made
/// Easy", Wiley 1998, §1.2.6).
///
/// Parameter: bandwidth f_b, Hz (finite, > 0; usual range 20 – 300 Hz at 1 kHz). As a type-2
/// tracker it follows a ramp with no steady-state velocity error, so its lag is much smaller
/// than a low-pass of the same noise level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlphaBeta<T: RealField + Copy, const N: usize> {
    bandwidth: T,
    position: SVector<T, N>,
    velocity: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> AlphaBeta<T, N> {
    /// A tracker of bandwidth `bandwidth_hz` (Hz). Errors with
    /// `InvalidHardware { param: EstimatorBandwidth }` unless finite and > 0.
    pub fn new(bandwidth_hz: T) -> Result<Self, Error> {
        let bandwidth = check_positive_param(bandwidth_hz, HardwareParam::EstimatorBandwidth)?;
        Ok(Self { bandwidth, position: SVector::zeros(), velocity: SVector::zeros() })
    }

    /// The bandwidth f_b, Hz.
    pub fn bandwidth(&self) -> T {
        self.bandwidth
    }
}

impl<T: RealField + Copy, const N: usize> VelocityEstimator<T, N> for AlphaBeta<T, N> {
    fn reset(&mut self, q0: &SVector<T, N>) {
        self.position = *q0;
        self.velocity = SVector::zeros();
    }

    fn update(&mut self, q: &SVector<T, N>, dt: T) -> Result<SVector<T, N>, Error> {
        check_update(q, dt)?;
        let theta = (-T::two_pi() * self.bandwidth * dt).exp();
        let alpha = T::one() - theta * theta;
        let beta = (T::one() - theta) * (T::one() - theta);
        let predicted = self.position + self.velocity * dt;
        let r = q - predicted;
        let x = predicted + r * alpha;
        let v = self.velocity + r * (beta / dt);
        check_output(&x)?;
        check_output(&v)?;
        self.position = x;
        self.velocity = v;
        Ok(v)
    }
}

/// λ₀ of Levant's first-order differentiator (Levant 2003, recommended for n = 1).
pub const LEVANT_LAMBDA0: f64 = 1.1;
/// λ₁ of Levant's first-order differentiator (Levant 2003, recommended for n = 1).
pub const LEVANT_LAMBDA1: f64 = 1.5;

/// Levant's robust exact differentiator (the first-order super-twisting differentiator):
///
/// ż₀ = v₀,  v₀ = −λ₁ L^{1/2} |z₀ − q|^{1/2} sign(z₀ − q) + z₁,
/// ż₁ = −λ₀ L sign(z₀ − q),
///
/// with λ₀ = 1.1, λ₁ = 1.5 (A. Levant, "Robust exact differentiation via sliding mode
/// technique", Automatica 34(3), 1998; "Higher-order sliding modes, differentiation and
/// output-feedback control", Int. J. Control 76(9/10), 2003), discretised by explicit Euler
/// over dt, the standard form whose accuracy is O(L dt) on exact samples and O(√(L ε)) on
/// samples with error ε (Levant 1998, 2003). The estimate is z₁.
///
/// Parameter: Lipschitz constant L of q̇, rad/s² (finite, > 0): an upper bound on |q̈|. It
/// must exceed the true accelerations (the estimate is exact only then) but not by much, since
/// both the chattering (≈ λ₀ L dt) and the noise error grow with it. Usual range 10 – 1000
/// rad/s² for a human-paced exoskeleton joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Levant<T: RealField + Copy, const N: usize> {
    lipschitz: T,
    z0: SVector<T, N>,
    z1: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> Levant<T, N> {
    /// A differentiator for |q̈| ≤ `lipschitz` (rad/s²). Errors with
    /// `InvalidHardware { param: Lipschitz }` unless finite and > 0.
    pub fn new(lipschitz: T) -> Result<Self, Error> {
        let lipschitz = check_positive_param(lipschitz, HardwareParam::Lipschitz)?;
        Ok(Self { lipschitz, z0: SVector::zeros(), z1: SVector::zeros() })
    }

    /// The Lipschitz constant L, rad/s².
    pub fn lipschitz(&self) -> T {
        self.lipschitz
    }
}

fn sign<T: RealField + Copy>(x: T) -> T {
    if x > T::zero() {
        T::one()
    } else if x < T::zero() {
        -T::one()
    } else {
        T::zero()
    }
}

impl<T: RealField + Copy, const N: usize> VelocityEstimator<T, N> for Levant<T, N> {
    fn reset(&mut self, q0: &SVector<T, N>) {
        self.z0 = *q0;
        self.z1 = SVector::zeros();
    }

    fn update(&mut self, q: &SVector<T, N>, dt: T) -> Result<SVector<T, N>, Error> {
        check_update(q, dt)?;
        let l0 = nalgebra::convert::<f64, T>(LEVANT_LAMBDA0) * self.lipschitz;
        let l1 = nalgebra::convert::<f64, T>(LEVANT_LAMBDA1) * self.lipschitz.sqrt();
        let e = self.z0 - q;
        let v0 = self.z1 - e.map(|x| l1 * x.abs().sqrt() * sign(x));
        let z0 = self.z0 + v0 * dt;
        let z1 = self.z1 - e.map(|x| l0 * sign(x) * dt);
        check_output(&z0)?;
        check_output(&z1)?;
        self.z0 = z0;
        self.z1 = z1;
        Ok(z1)
    }
}

/// One of the built-in estimators, by value (no allocation, no trait object).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Estimator<T: RealField + Copy, const N: usize> {
    /// [`BackwardDifference`].
    BackwardDifference(BackwardDifference<T, N>),
    /// [`LowPassDifference`].
    LowPass(LowPassDifference<T, N>),
    /// [`AlphaBeta`].
    AlphaBeta(AlphaBeta<T, N>),
    /// [`Levant`].
    Levant(Levant<T, N>),
}

impl<T: RealField + Copy, const N: usize> Estimator<T, N> {
    /// A [`BackwardDifference`].
    pub fn backward_difference() -> Self {
        Self::BackwardDifference(BackwardDifference::new())
    }

    /// A [`LowPassDifference`] of cutoff `cutoff_hz`, Hz.
    pub fn low_pass(cutoff_hz: T) -> Result<Self, Error> {
        LowPassDifference::new(cutoff_hz).map(Self::LowPass)
    }

    /// An [`AlphaBeta`] tracker of bandwidth `bandwidth_hz`, Hz.
    pub fn alpha_beta(bandwidth_hz: T) -> Result<Self, Error> {
        AlphaBeta::new(bandwidth_hz).map(Self::AlphaBeta)
    }

    /// A [`Levant`] differentiator with Lipschitz constant `lipschitz`, rad/s².
    pub fn levant(lipschitz: T) -> Result<Self, Error> {
        Levant::new(lipschitz).map(Self::Levant)
    }
}

impl<T: RealField + Copy, const N: usize> VelocityEstimator<T, N> for Estimator<T, N> {
    fn reset(&mut self, q0: &SVector<T, N>) {
        match self {
            Self::BackwardDifference(e) => e.reset(q0),
            Self::LowPass(e) => e.reset(q0),
            Self::AlphaBeta(e) => e.reset(q0),
            Self::Levant(e) => e.reset(q0),
        }
    }

    fn update(&mut self, q: &SVector<T, N>, dt: T) -> Result<SVector<T, N>, Error> {
        match self {
            Self::BackwardDifference(e) => e.update(q, dt),
            Self::LowPass(e) => e.update(q, dt),
            Self::AlphaBeta(e) => e.update(q, dt),
            Self::Levant(e) => e.update(q, dt),
        }
    }
}
