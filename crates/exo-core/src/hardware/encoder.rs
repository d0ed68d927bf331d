//! The joint position sensor: an absolute encoder with finite resolution, Gaussian noise, a
//! mounting offset, dropped samples and a transport delay.
//!
//! One reading of the true positions q (rad), in this order:
//!
//! 1. offset and noise: x = q + q_off + σ·n, n ~ N(0, 1) per joint (electrical and mechanical
//!    noise ahead of the converter, so it dithers the quantiser);
//! 2. quantisation to the resolution Δ = 2π / counts: x = Δ · round(x / Δ) (a mid-tread
//!    quantiser, error in [−Δ/2, Δ/2]; a truncating encoder is the same with q_off = −Δ/2);
//! 3. a delay of k samples (bus transport, [`DelayLine`]);
//! 4. dropout at the receiver: with probability p the frame is lost (all joints, one bus
//!    frame) and the controller holds the last reading it got.
//!
//! Every stage whose parameter is zero is skipped and draws no random number, so
//! [`Encoder::ideal`] returns q bit for bit.

use nalgebra::{RealField, SVector};

use super::delay::DelayLine;
use super::rng::NoiseSource;
use crate::error::{check_nonnegative_param, Error, HardwareParam};

/// A joint encoder model (see the module docs). Built by [`Encoder::ideal`] or
/// [`Encoder::with_bits`] and the `with_*` setters, each of which validates its parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Encoder<T: RealField + Copy, const N: usize> {
    /// Resolution Δ, rad per count (0 = continuous).
    resolution: T,
    /// Noise standard deviation σ, rad.
    noise: T,
    /// Offset q_off, rad.
    offset: SVector<T, N>,
    has_offset: bool,
    /// Dropout probability per sample.
    dropout: T,
    delay: DelayLine<T, N>,
    last: SVector<T, N>,
    /// Frames delivered since the reset (a lost frame does not count): the bus's counter.
    frames: u64,
}

impl<T: RealField + Copy, const N: usize> Encoder<T, N> {
    /// A perfect sensor: the reading is the true q, at once.
    pub fn ideal() -> Self {
        Self {
            resolution: T::zero(),
            noise: T::zero(),
            offset: SVector::zeros(),
            has_offset: false,
            dropout: T::zero(),
            delay: DelayLine::none(),
            last: SVector::zeros(),
            frames: 0,
        }
    }

    /// An ideal encoder with 2^`bits` counts per revolution, Δ = 2π / 2^bits rad.
    ///
    /// `bits` in 1..=32. Usual values: 12–14 bit for magnetic absolute encoders on the joint
    /// (e.g. the 14-bit AS5048A/AS5047P), 17–20 bit for optical or high-end magnetic rings.
    /// Errors with `InvalidHardware { param: EncoderResolution }` otherwise.
    pub fn with_bits(bits: u32) -> Result<Self, Error> {
        if !(1..=32).contains(&bits) {
            return Err(Error::InvalidHardware { param: HardwareParam::EncoderResolution });
        }
        let counts = nalgebra::convert::<f64, T>((1u64 << bits) as f64);
        Self::ideal().with_resolution(T::two_pi() / counts)
    }

    /// Sets the resolution Δ, rad per count (finite, ≥ 0; 0 = continuous). A 14-bit encoder has
    /// Δ = 3.8e-4 rad, a 17-bit one 4.8e-5 rad.
    pub fn with_resolution(mut self, resolution: T) -> Result<Self, Error> {
        self.resolution = check_nonnegative_param(resolution, HardwareParam::EncoderResolution)?;
        Ok(self)
    }

    /// Sets the standard deviation σ of the Gaussian position noise, rad (finite, ≥ 0; usual
    /// range 0 – 1e-3: about one count of a 14-bit encoder is 3.8e-4 rad).
    pub fn with_noise(mut self, std_dev: T) -> Result<Self, Error> {
        self.noise = check_nonnegative_param(std_dev, HardwareParam::PositionNoise)?;
        Ok(self)
    }

    /// Sets the constant offset q_off added to every reading, rad per joint (finite; a
    /// mis-calibrated zero, usually below a few counts).
    pub fn with_offset(mut self, offset: SVector<T, N>) -> Result<Self, Error> {
        if !offset.iter().all(|x| x.is_finite()) {
            return Err(Error::InvalidHardware { param: HardwareParam::Offset });
        }
        self.has_offset = offset.iter().any(|x| *x != T::zero());
        self.offset = offset;
        Ok(self)
    }

    /// Sets the probability p that a sample is lost and the last reading held (finite, in
    /// [0, 1); usual range 0 – 0.01 on a healthy EtherCAT or CAN bus).
    pub fn with_dropout(mut self, probability: T) -> Result<Self, Error> {
        if !(probability.is_finite() && probability >= T::zero() && probability < T::one()) {
            return Err(Error::InvalidHardware { param: HardwareParam::Dropout });
        }
        self.dropout = probability;
        Ok(self)
    }

    /// Sets the transport delay, samples (≤ [`super::MAX_DELAY_SAMPLES`]; usual 0 – 2).
    pub fn with_delay(mut self, samples: usize) -> Result<Self, Error> {
        self.delay = DelayLine::new(samples)?;
        Ok(self)
    }

    /// Resolution Δ, rad per count (0 = continuous).
    pub fn resolution(&self) -> T {
        self.resolution
    }

    /// Noise standard deviation σ, rad.
    pub fn noise(&self) -> T {
        self.noise
    }

    /// Offset q_off, rad.
    pub fn offset(&self) -> SVector<T, N> {
        self.offset
    }

    /// Dropout probability per sample.
    pub fn dropout(&self) -> T {
        self.dropout
    }

    /// Delay, samples.
    pub fn delay(&self) -> usize {
        self.delay.delay()
    }

    /// Rounds to the nearest count (no-op at resolution 0).
    fn quantise(&self, mut x: SVector<T, N>) -> SVector<T, N> {
        if self.resolution > T::zero() {
            let d = self.resolution;
            x.apply(|v| {
                // A resolution below the float spacing of q is no quantisation at all.
                let counts = *v / d;
                if counts.is_finite() {
                    *v = counts.round() * d;
                }
            });
        }
        x
    }

    /// The noise-free reading of the true positions `q`: offset and quantisation only, rad.
    pub fn noise_free(&self, q: &SVector<T, N>) -> SVector<T, N> {
        self.quantise(if self.has_offset { q + self.offset } else { *q })
    }

    /// Starts a run at true positions `q0`: the delay line and the held reading are filled with
    /// the noise-free reading of `q0`. Draws no random number.
    pub fn reset(&mut self, q0: &SVector<T, N>) {
        let x = self.noise_free(q0);
        self.delay.reset(x);
        self.last = x;
        self.frames = 0;
    }

    /// The bus's frame counter: frames delivered since the reset; a lost frame (dropout)
    /// repeats the previous reading and this count, as a real bus's sequence counter does.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// One reading of the true positions `q` (see the module docs), rad.
    pub fn measure(&mut self, q: &SVector<T, N>, noise: &mut NoiseSource) -> SVector<T, N> {
        let mut x = if self.has_offset { q + self.offset } else { *q };
        if self.noise > T::zero() {
            let s = self.noise;
            x.apply(|v| *v += s * nalgebra::convert::<f64, T>(noise.gaussian()));
        }
        let delivered = self.delay.push(self.quantise(x));
        if self.dropout > T::zero() && nalgebra::convert::<f64, T>(noise.uniform()) < self.dropout {
            return self.last;
        }
        self.last = delivered;
        self.frames = self.frames.wrapping_add(1);
        delivered
    }
}

impl<T: RealField + Copy, const N: usize> Default for Encoder<T, N> {
    fn default() -> Self {
        Self::ideal()
    }
}
