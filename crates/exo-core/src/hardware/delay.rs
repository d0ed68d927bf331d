//! A fixed-capacity delay line of k samples, shared by the sensor and the actuator models.

use nalgebra::{RealField, SVector};

use crate::error::{Error, HardwareParam};

/// The largest delay of a [`DelayLine`], in samples: 16 ms at 1 kHz. Real buses and drives
/// add 0–3 samples; 16 leaves room for stability studies while keeping the buffer small
/// (17 vectors).
pub const MAX_DELAY_SAMPLES: usize = 16;

/// Delays a vector signal by exactly `delay` calls of [`DelayLine::push`] (a ring buffer of
/// fixed capacity [`MAX_DELAY_SAMPLES`], no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DelayLine<T: RealField + Copy, const N: usize> {
    buffer: [SVector<T, N>; MAX_DELAY_SAMPLES],
    delay: usize,
    head: usize,
}

impl<T: RealField + Copy, const N: usize> DelayLine<T, N> {
    /// A delay of `delay` samples (0 = pass through), initially filled with zeros.
    ///
    /// Errors with `InvalidHardware { param: Delay }` if `delay` > [`MAX_DELAY_SAMPLES`].
    pub fn new(delay: usize) -> Result<Self, Error> {
        if delay > MAX_DELAY_SAMPLES {
            return Err(Error::InvalidHardware { param: HardwareParam::Delay });
        }
        Ok(Self { buffer: [SVector::zeros(); MAX_DELAY_SAMPLES], delay, head: 0 })
    }

    /// No delay: [`DelayLine::push`] returns its input.
    pub fn none() -> Self {
        Self { buffer: [SVector::zeros(); MAX_DELAY_SAMPLES], delay: 0, head: 0 }
    }

    /// The delay, samples.
    pub fn delay(&self) -> usize {
        self.delay
    }

    /// Fills the line with `value`: the next `delay` pushes return it.
    pub fn reset(&mut self, value: SVector<T, N>) {
        self.buffer = [value; MAX_DELAY_SAMPLES];
        self.head = 0;
    }

    /// The `delay` values pushed and not yet returned, oldest first (the fill value where fewer
    /// have been pushed): the next pushes return them in this order. Empty for no delay.
    pub fn pending(&self) -> impl Iterator<Item = &SVector<T, N>> {
        let line = self.buffer.get(..self.delay).unwrap_or(&[]);
        let (newer, older) = line.split_at(self.head.min(line.len()));
        older.iter().chain(newer)
    }

    /// Pushes `x` and returns the value pushed `delay` calls earlier (or the fill value).
    pub fn push(&mut self, x: SVector<T, N>) -> SVector<T, N> {
        if self.delay == 0 {
            return x;
        }
        let out = match self.buffer.get_mut(self.head) {
            Some(slot) => core::mem::replace(slot, x),
            None => x, // unreachable: head < delay ≤ capacity
        };
        self.head = (self.head + 1) % self.delay;
        out
    }
}
