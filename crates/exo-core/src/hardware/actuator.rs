//! The joint actuator: a motor driver that receives the commanded torque τ_c (N·m, already
//! saturated by the loop) and delivers the torque the joint feels.
//!
//! One control period of length dt, in this order:
//!
//! 1. a delay of k samples (bus and drive cycle, [`DelayLine`]);
//! 2. quantisation of the set-point to the torque resolution ε_τ: τ_s = ε_τ · round(τ / ε_τ)
//!    (a current set-point in integer LSB, times the torque constant and gear ratio);
//! 3. the current loop as a first-order lag of bandwidth f_i: its state τ_i moves toward τ_s
//!    as τ_i(t) = τ_s + (τ_i,0 − τ_s) e^{−ω t}, ω = 2π f_i, and the plant is given its mean over
//!    the period, τ̄ = τ_s + (τ_i,0 − τ_s)(1 − e^{−ω dt}) / (ω dt) — the zero-order hold of
//!    the simulation then delivers the same impulse as the exponential would;
//! 4. cogging ripple, position dependent: τ_r = Σ_h A_h sin(h · P · q), h = 1, 2, 3, with P
//!    ripple periods per joint revolution (cogging periods per motor turn × gear ratio) and q
//!    the true joint angle at the start of the period;
//! 5. Gaussian torque noise σ_τ·n per joint;
//! 6. saturation at the effort limits again, so the applied torque never exceeds them.
//!
//! Every stage whose parameter is zero (or absent) is skipped and draws no random number, so
//! [`Actuator::ideal`] returns τ_c bit for bit.

use nalgebra::{RealField, SVector};

use super::delay::DelayLine;
use super::rng::NoiseSource;
use crate::controller::saturate_or_zero;
use crate::error::{check_nonnegative_param, check_positive_param, Error, HardwareParam};

/// Number of cogging harmonics of [`Ripple`].
pub const RIPPLE_HARMONICS: usize = 3;

/// Position-dependent torque ripple τ_r = Σ_h A_h sin(h · P · q) (cogging and its harmonics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ripple<T> {
    /// A_1 … A_3, N·m (finite, ≥ 0). Cogging of a geared exoskeleton drive is usually 0.5 – 5 %
    /// of its rated torque at the joint.
    pub amplitudes: [T; RIPPLE_HARMONICS],
    /// P, ripple periods per joint revolution (finite, ≥ 0): cogging periods per motor turn
    /// (the least common multiple of slots and poles, e.g. 12 – 120) times the gear ratio
    /// (e.g. 50 – 160).
    pub periods_per_rev: T,
}

impl<T: RealField + Copy> Ripple<T> {
    /// No ripple.
    pub fn none() -> Self {
        Self { amplitudes: [T::zero(); RIPPLE_HARMONICS], periods_per_rev: T::zero() }
    }

    fn is_active(&self) -> bool {
        self.periods_per_rev > T::zero() && self.amplitudes.iter().any(|a| *a > T::zero())
    }

    fn is_valid(&self) -> bool {
        self.periods_per_rev.is_finite()
            && self.periods_per_rev >= T::zero()
            && self.amplitudes.iter().all(|a| a.is_finite() && *a >= T::zero())
    }

    /// τ_r at joint angle `q`, N·m.
    pub fn torque(&self, q: T) -> T {
        let mut tau = T::zero();
        let mut h = T::zero();
        for a in self.amplitudes {
            h += T::one();
            tau += a * (h * self.periods_per_rev * q).sin();
        }
        tau
    }
}

/// A joint actuator model (see the module docs). Built by [`Actuator::ideal`] and the `with_*`
/// setters, each of which validates its parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator<T: RealField + Copy, const N: usize> {
    delay: DelayLine<T, N>,
    /// Current-loop bandwidth f_i, Hz (None = infinite).
    bandwidth: Option<T>,
    /// ε_τ, N·m per LSB (0 = continuous).
    resolution: T,
    /// σ_τ, N·m.
    noise: T,
    ripple: Ripple<T>,
    /// Current-loop output τ_i at the end of the last period.
    current: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> Actuator<T, N> {
    /// A perfect actuator: the commanded torque, at once.
    pub fn ideal() -> Self {
        Self {
            delay: DelayLine::none(),
            bandwidth: None,
            resolution: T::zero(),
            noise: T::zero(),
            ripple: Ripple::none(),
            current: SVector::zeros(),
        }
    }

    /// Sets the delay, samples (≤ [`super::MAX_DELAY_SAMPLES`]; usual 1: the command computed
    /// in one bus cycle is applied in the next).
    pub fn with_delay(mut self, samples: usize) -> Result<Self, Error> {
        self.delay = DelayLine::new(samples)?;
        Ok(self)
    }

    /// Sets the current-loop bandwidth f_i, Hz (finite, > 0; commercial servo drives close
    /// their current loop at about 0.5 – 4 kHz).
    pub fn with_bandwidth(mut self, hz: T) -> Result<Self, Error> {
        self.bandwidth = Some(check_positive_param(hz, HardwareParam::CurrentLoopBandwidth)?);
        Ok(self)
    }

    /// Sets the torque resolution ε_τ, N·m per LSB (finite, ≥ 0; usual 1e-3 – 5e-2: a 1 mA
    /// current step times a joint torque constant k_t · gear of 1 – 50 N·m/A).
    pub fn with_resolution(mut self, nm_per_lsb: T) -> Result<Self, Error> {
        self.resolution = check_nonnegative_param(nm_per_lsb, HardwareParam::TorqueResolution)?;
        Ok(self)
    }

    /// Sets the standard deviation σ_τ of the Gaussian torque noise, N·m (finite, ≥ 0; usual
    /// 0 – 0.05 N·m, current-sensor noise times k_t · gear).
    pub fn with_noise(mut self, std_dev: T) -> Result<Self, Error> {
        self.noise = check_nonnegative_param(std_dev, HardwareParam::TorqueNoise)?;
        Ok(self)
    }

    /// Sets the cogging ripple (see [`Ripple`] for the ranges).
    pub fn with_ripple(mut self, ripple: Ripple<T>) -> Result<Self, Error> {
        if !ripple.is_valid() {
            return Err(Error::InvalidHardware { param: HardwareParam::Ripple });
        }
        self.ripple = ripple;
        Ok(self)
    }

    /// Delay, samples.
    pub fn delay(&self) -> usize {
        self.delay.delay()
    }

    /// Current-loop bandwidth f_i, Hz (None = infinite).
    pub fn bandwidth(&self) -> Option<T> {
        self.bandwidth
    }

    /// Torque resolution ε_τ, N·m per LSB.
    pub fn resolution(&self) -> T {
        self.resolution
    }

    /// Torque noise σ_τ, N·m.
    pub fn noise(&self) -> T {
        self.noise
    }

    /// The cogging ripple.
    pub fn ripple(&self) -> Ripple<T> {
        self.ripple
    }

    /// Starts a run with the motor off: zero torque in the delay line and the current loop.
    pub fn reset(&mut self) {
        self.delay.reset(SVector::zeros());
        self.current = SVector::zeros();
    }

    /// The torque applied over the coming period of `dt` s (see the module docs), N·m, for the
    /// commanded `torque` at true joint angles `q`; never beyond ±`limit` (finite, > 0) and
    /// never NaN: a joint whose torque would be NaN (a NaN command or angle) gets zero.
    pub fn apply(
        &mut self,
        torque: &SVector<T, N>,
        q: &SVector<T, N>,
        limit: &SVector<T, N>,
        dt: T,
        noise: &mut NoiseSource,
    ) -> SVector<T, N> {
        let mut tau = self.delay.push(*torque);
        if self.resolution > T::zero() {
            let d = self.resolution;
            tau.apply(|v| {
                // A resolution below the float spacing of τ is no quantisation at all.
                let counts = *v / d;
                if counts.is_finite() {
                    *v = counts.round() * d;
                }
            });
        }
        let w_dt = self.bandwidth.map_or(T::zero(), |hz| T::two_pi() * hz * dt);
        if w_dt > T::zero() {
            let decay = (-w_dt).exp();
            let gap = self.current - tau;
            self.current = tau + gap * decay;
            tau += gap * ((T::one() - decay) / w_dt);
        }
        if self.ripple.is_active() {
            tau += q.map(|x| self.ripple.torque(x));
        }
        if self.noise > T::zero() {
            let s = self.noise;
            tau.apply(|v| *v += s * nalgebra::convert::<f64, T>(noise.gaussian()));
        }
        saturate_or_zero(&tau, limit)
    }
}

impl<T: RealField + Copy, const N: usize> Default for Actuator<T, N> {
    fn default() -> Self {
        Self::ideal()
    }
}
