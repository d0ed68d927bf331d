//! The seeded noise source of the hardware models: uniform and Gaussian samples from the
//! xoshiro256++ generator of `rand_xoshiro` (Blackman & Vigna, "Scrambled linear pseudorandom
//! number generators", ACM TOMS 47(4), 2021), no_std and allocation-free.
//!
//! Gaussian samples use the Box–Muller transform (Box & Muller, "A note on the generation of
//! random normal deviates", Ann. Math. Statist. 29, 1958): with u₁ ∈ (0, 1] and u₂ ∈ [0, 1)
//! uniform, z = √(−2 ln u₁) · cos(2π u₂) is standard normal. It needs only ln, √ and cos (libm
//! through nalgebra's `ComplexField`), is exact rather than tabulated, and costs two uniforms per
//! sample — cheap next to a control step. `rand_distr`'s ziggurat would be faster but brings
//! `rand` and `num-traits` and works on f32/f64 only, not on the generic scalar of the core.
//! Samples are drawn in f64 and then converted, so an f32 and an f64 run see the same noise.

use nalgebra::ComplexField;
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// A deterministic stream of random samples: the same seed gives the same stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NoiseSource {
    rng: Xoshiro256PlusPlus,
}

impl NoiseSource {
    /// The stream of `seed` (expanded to the generator's 256-bit state by SplitMix64).
    pub fn from_seed(seed: u64) -> Self {
        Self { rng: Xoshiro256PlusPlus::seed_from_u64(seed) }
    }

    /// A second stream of the same seed that does not overlap this one: a copy advanced by
    /// 2¹²⁸ draws (xoshiro256++ `jump`). Used so that the actuator's noise does not shift when
    /// the sensor's settings change how many samples the sensor draws.
    pub fn independent(&self) -> Self {
        let mut rng = self.rng.clone();
        rng.jump();
        Self { rng }
    }

    /// A uniform sample in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        // The top 53 bits, scaled by 2⁻⁵³: every value is exact in f64.
        (self.rng.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// A standard normal sample (mean 0, standard deviation 1) by Box–Muller.
    pub fn gaussian(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]: ln is finite
        let u2 = self.uniform();
        let r = ComplexField::sqrt(-2.0 * ComplexField::ln(u1));
        r * ComplexField::cos(core::f64::consts::TAU * u2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_moments() {
        let mut a = NoiseSource::from_seed(7);
        let mut b = NoiseSource::from_seed(7);
        let mut c = a.independent();
        let n = 20_000;
        let (mut sum, mut sq, mut differ) = (0.0, 0.0, 0);
        for _ in 0..n {
            let x = a.gaussian();
            assert_eq!(x.to_bits(), b.gaussian().to_bits());
            if c.gaussian().to_bits() != x.to_bits() {
                differ += 1;
            }
            sum += x;
            sq += x * x;
        }
        let mean = sum / n as f64;
        let var = sq / n as f64 - mean * mean;
        // Standard error of the mean is 1/√n ≈ 0.007; of the variance ≈ √(2/n) ≈ 0.01.
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "variance {var}");
        assert_eq!(differ, n);
        let u = NoiseSource::from_seed(8).uniform();
        assert!((0.0..1.0).contains(&u));
    }
}
