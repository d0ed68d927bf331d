//! Real polynomials of bounded degree in the z-domain, without allocation: the products the
//! sampled loop model of [`super::hardware_margins`] builds, the Schur–Cohn test of whether
//! every root lies inside the unit circle, and the impulse response of a ratio of two.

use nalgebra::RealField;

/// Coefficients a polynomial may hold (degree ≤ `POLY_CAPACITY` − 1): the loop model's
/// characteristic polynomial has degree ≤ 2 · [`crate::MAX_DELAY_SAMPLES`] (sensor and actuator
/// delays) + 7 (plant 2, current loop 1, integrator 1, the network's leaky integrator 1,
/// estimator ≤ 2) = 39, and the torque ripple's numerator multiplies a 36-degree base by the
/// controller's numerator (≤ 5): 48 holds both.
pub const POLY_CAPACITY: usize = 48;

/// p(z) = Σ c_k z^k, k = 0 … degree; coefficients above the degree are zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Poly<T> {
    c: [T; POLY_CAPACITY],
}

impl<T: RealField + Copy> Poly<T> {
    /// The zero polynomial.
    pub fn zero() -> Self {
        Self { c: [T::zero(); POLY_CAPACITY] }
    }

    /// c₀ + c₁ z + … from the coefficients in ascending powers (those beyond the capacity
    /// are dropped: callers stay within it by construction).
    pub fn from_ascending(coefficients: &[T]) -> Self {
        let mut p = Self::zero();
        for (slot, c) in p.c.iter_mut().zip(coefficients) {
            *slot = *c;
        }
        p
    }

    /// The constant `c`.
    pub fn constant(c: T) -> Self {
        Self::from_ascending(&[c])
    }

    /// z^k (the zero polynomial beyond the capacity).
    pub fn monomial(k: usize) -> Self {
        let mut p = Self::zero();
        if let Some(slot) = p.c.get_mut(k) {
            *slot = T::one();
        }
        p
    }

    /// Coefficient of z^k (zero beyond the capacity).
    pub fn coefficient(&self, k: usize) -> T {
        self.c.get(k).copied().unwrap_or_else(T::zero)
    }

    /// The highest k with a non-zero coefficient (0 for a constant or the zero polynomial).
    pub fn degree(&self) -> usize {
        self.c.iter().rposition(|c| *c != T::zero()).unwrap_or(0)
    }

    /// self + other.
    pub fn add(&self, other: &Self) -> Self {
        let mut p = *self;
        for (a, b) in p.c.iter_mut().zip(other.c.iter()) {
            *a += *b;
        }
        p
    }

    /// s · self.
    pub fn scale(&self, s: T) -> Self {
        let mut p = *self;
        for a in p.c.iter_mut() {
            *a *= s;
        }
        p
    }

    /// self · other, or `None` when the product's degree exceeds the capacity.
    pub fn mul(&self, other: &Self) -> Option<Self> {
        let (da, db) = (self.degree(), other.degree());
        if da + db >= POLY_CAPACITY {
            return None;
        }
        let mut p = Self::zero();
        for (i, a) in self.c.iter().take(da + 1).enumerate() {
            for (j, b) in other.c.iter().take(db + 1).enumerate() {
                if let Some(slot) = p.c.get_mut(i + j) {
                    *slot += *a * *b;
                }
            }
        }
        Some(p)
    }

    /// self / (z − 1) by synthetic division, the remainder dropped (callers divide polynomials
    /// that have the root z = 1 by construction).
    pub fn deflate_at_one(&self) -> Self {
        let n = self.degree();
        let mut q = Self::zero();
        let mut carry = T::zero();
        for k in (1..=n).rev() {
            carry += self.coefficient(k);
            if let Some(slot) = q.c.get_mut(k - 1) {
                *slot = carry;
            }
        }
        q
    }

    /// Whether every root lies strictly inside the unit circle (Schur–Cohn–Jury reduction):
    /// p of degree n is Schur stable if and only if |c₀| < |c_n| and the polynomial
    /// (c_n p(z) − c₀ z^n p(1/z)) / z of degree n − 1 is. A root on the circle, a non-finite
    /// coefficient or the zero polynomial count as not stable.
    pub fn is_schur_stable(&self) -> bool {
        let mut a = self.c;
        let mut n = self.degree();
        if a.iter().any(|c| !c.is_finite()) || a.get(n).is_none_or(|c| *c == T::zero()) {
            return false;
        }
        while n > 0 {
            // Normalise: the reduction squares the scale at each step.
            let big = a.iter().take(n + 1).fold(T::zero(), |m, c| m.max(c.abs()));
            if !(big > T::zero() && big.is_finite()) {
                return false;
            }
            for c in a.iter_mut().take(n + 1) {
                *c /= big;
            }
            let (a0, an) =
                (a.first().copied().unwrap_or_else(T::zero), a.get(n).copied().unwrap_or_else(T::zero));
            // |c₀| < |c_n| (also false for NaN, which the finiteness check already excluded).
            if a0.abs() >= an.abs() {
                return false;
            }
            let mut next = [T::zero(); POLY_CAPACITY];
            for (k, slot) in next.iter_mut().enumerate().take(n) {
                let up = a.get(k + 1).copied().unwrap_or_else(T::zero);
                let down = a.get(n - 1 - k).copied().unwrap_or_else(T::zero);
                *slot = an * up - a0 * down;
            }
            a = next;
            n -= 1;
        }
        true
    }
}

/// Σ h_k², k < `steps`, of the impulse response of num(z) / den(z) (deg num ≤ deg den, den's
/// leading coefficient non-zero): the noise gain of a sampled filter, white noise of unit
/// variance in, the output's variance out. `None` when the ratio is not proper or the sum is
/// not finite.
pub fn impulse_energy<T: RealField + Copy>(num: &Poly<T>, den: &Poly<T>, steps: usize) -> Option<T> {
    let n = den.degree();
    if num.degree() > n || den.coefficient(n) == T::zero() {
        return None;
    }
    // In powers of z⁻¹: a_i = den_{n−i}, b_i = num_{n−i}.
    let a = |i: usize| den.coefficient(n - i);
    let b = |i: usize| if i <= n { num.coefficient(n - i) } else { T::zero() };
    let a0 = a(0);
    let mut past = [T::zero(); POLY_CAPACITY]; // h_{k−1}, h_{k−2}, … (ring, newest at `head`)
    let mut head = 0usize;
    let mut energy = T::zero();
    for k in 0..steps {
        let mut h = b(k);
        for i in 1..=n.min(k) {
            let idx = (head + POLY_CAPACITY - i) % POLY_CAPACITY;
            h -= a(i) * past.get(idx).copied().unwrap_or_else(T::zero);
        }
        h /= a0;
        if let Some(slot) = past.get_mut(head) {
            *slot = h;
        }
        head = (head + 1) % POLY_CAPACITY;
        energy += h * h;
        if !energy.is_finite() {
            return None;
        }
    }
    Some(energy)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(c: &[f64]) -> Poly<f64> {
        Poly::from_ascending(c)
    }

    /// The Schur–Cohn test agrees with the roots of polynomials built from known roots: real
    /// and complex pairs inside, on and outside the unit circle.
    #[test]
    fn schur_test_matches_known_roots() {
        let real = |r: f64| p(&[-r, 1.0]);
        let pair = |m: f64, th: f64| p(&[m * m, -2.0 * m * th.cos(), 1.0]);
        let build =
            |parts: &[Poly<f64>]| parts.iter().fold(Poly::constant(1.0), |acc, q| acc.mul(q).unwrap());
        assert!(build(&[real(0.5), real(-0.9), pair(0.95, 1.0)]).is_schur_stable());
        assert!(!build(&[real(0.5), real(-1.01), pair(0.95, 1.0)]).is_schur_stable());
        assert!(!build(&[real(0.5), pair(1.02, 2.0)]).is_schur_stable());
        assert!(!build(&[real(1.0), real(0.3)]).is_schur_stable(), "a root on the circle");
        assert!(build(&[pair(0.999, 0.01), pair(0.2, 3.0), real(0.0)]).is_schur_stable());
        // A high-degree product: z^30 (z − 0.9) stays stable, (z − 1.05) z^30 does not.
        let z30 = Poly::monomial(30);
        assert!(z30.mul(&real(0.9)).unwrap().is_schur_stable());
        assert!(!z30.mul(&real(1.05)).unwrap().is_schur_stable());
        assert!(!Poly::<f64>::zero().is_schur_stable());
    }

    /// (z − 1)(z − 0.5)(z + 2) / (z − 1) = z² + 1.5 z − 1.
    #[test]
    fn deflation_divides_out_the_root_at_one() {
        let full = p(&[-1.0, 1.0]).mul(&p(&[-0.5, 1.0])).unwrap().mul(&p(&[2.0, 1.0])).unwrap();
        assert_eq!(full.deflate_at_one(), p(&[-1.0, 1.5, 1.0]));
    }

    /// 1 / (1 − a z⁻¹) = z / (z − a) has h_k = a^k and Σ h² = 1 / (1 − a²).
    #[test]
    fn impulse_energy_of_a_first_order_filter() {
        let e = impulse_energy(&p(&[0.0, 1.0]), &p(&[-0.6, 1.0]), 400).unwrap();
        assert!((e - 1.0 / (1.0 - 0.36)).abs() < 1e-12, "{e}");
        assert!(impulse_energy(&p(&[0.0, 0.0, 1.0]), &p(&[-0.6, 1.0]), 10).is_none(), "improper");
    }
}
