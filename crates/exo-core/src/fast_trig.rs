//! sin and cos of every joint angle at once, branch-free, for the joint rotations of the
//! dynamics (eqs. (1)–(7)): one libm `sincos` per joint was ≈ 130 instructions (10 % of a
//! forward-dynamics call) and does not vectorise.
//!
//! x = k·π/2 + r with k = round(x·2/π) and r by Cody–Waite reduction (π/2 in three parts, the
//! first with 33 significant bits so that k·P1 is exact for |k| < 2²⁰), |r| ≤ π/4; then the
//! fdlibm kernel polynomials (degree 13 for sin, 14 for cos, error below 1 ulp on [−π/4, π/4])
//! and the quadrant k mod 4 by selects. Accurate to about 1 ulp for |x| ≤ [`REDUCED_RANGE`]
//! (tested against libm); larger or non-finite angles take libm's `sin_cos`. Computed in f64
//! for any scalar type, like [`crate::fast_exp`].

use nalgebra::RealField;

/// Largest |x| reduced here (k·P1 stays exact, the reduction error stays below an ulp of r).
pub(crate) const REDUCED_RANGE: f64 = 1.0e5;

/// 2/π.
const TWO_OVER_PI: f64 = core::f64::consts::FRAC_2_PI;
/// π/2 in three parts (fdlibm's pio2_1, pio2_2, pio2_2t): P1 has 33 significant bits.
const P1: f64 = f64::from_bits(0x3ff9_21fb_5440_0000); // 1.57079632673412561417e0
const P2: f64 = f64::from_bits(0x3dd0_b461_1a60_0000); // 6.0771005063039659766e-11
const P3: f64 = f64::from_bits(0x3ba3_198a_2e03_7073); // 2.02226624879595063154e-21
/// 1.5·2⁵²: adding it rounds to an integer held in the low mantissa bits.
const SHIFT: f64 = 6_755_399_441_055_744.0;

/// fdlibm `__kernel_sin` coefficients S1..S6.
const S: [f64; 6] = [
    f64::from_bits(0xbfc5_5555_5555_5549), // -1.66666666666666324348e-1
    f64::from_bits(0x3f81_1111_1110_f8a6), // 8.33333333332248946124e-3
    f64::from_bits(0xbf2a_01a0_19c1_61d5), // -1.98412698298579493134e-4
    f64::from_bits(0x3ec7_1de3_57b1_fe7d), // 2.75573137070700676789e-6
    f64::from_bits(0xbe5a_e5e6_8a2b_9ceb), // -2.50507602534068634195e-8
    f64::from_bits(0x3de5_d93a_5acf_d57c), // 1.58969099521155010221e-10
];
/// fdlibm `__kernel_cos` coefficients C1..C6.
const C: [f64; 6] = [
    f64::from_bits(0x3fa5_5555_5555_554c), // 4.16666666666666019037e-2
    f64::from_bits(0xbf56_c16c_16c1_5177), // -1.38888888888741095749e-3
    f64::from_bits(0x3efa_01a0_19cb_1590), // 2.48015872894767294178e-5
    f64::from_bits(0xbe92_7e4f_809c_52ad), // -2.75573143513906633035e-7
    f64::from_bits(0x3e21_ee9e_bdb4_b1c4), // 2.08757232129817482790e-9
    f64::from_bits(0xbda8_fae9_be88_38d4), // -1.13596475577881948265e-11
];

/// (sin x, cos x) for |x| ≤ [`REDUCED_RANGE`], branch-free.
#[inline(always)]
fn sin_cos_reduced(x: f64) -> (f64, f64) {
    let y = x * TWO_OVER_PI + SHIFT;
    let k = y - SHIFT;
    let r = ((x - k * P1) - k * P2) - k * P3;
    let z = r * r;
    let ps = S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5]))));
    let s = r + r * z * ps;
    let pc = C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5]))));
    let c = (1.0 - 0.5 * z) + z * z * pc;
    // Quadrant q = k mod 4 from the low bits of y's mantissa.
    let q = y.to_bits() & 3;
    let (sin, cos) = if q & 1 == 0 { (s, c) } else { (c, -s) };
    if q & 2 == 0 {
        (sin, cos)
    } else {
        (-sin, -cos)
    }
}

/// (sin q_i, cos q_i) of every element, each to about 1 ulp.
///
/// Every element goes through the branch-free reduction first, in one loop the compiler can run
/// in vector lanes; only the rare ones out of [`REDUCED_RANGE`] (or not finite) are then
/// replaced by libm's values.
#[inline(always)]
pub(crate) fn sin_cos_all<T: RealField + Copy, const N: usize>(q: &[T; N]) -> ([T; N], [T; N]) {
    let x: [f64; N] = q.map(|qi| nalgebra::try_convert::<T, f64>(qi).unwrap_or(f64::NAN));
    let mut sin = [0.0f64; N];
    let mut cos = [0.0f64; N];
    for ((si, ci), &xi) in sin.iter_mut().zip(cos.iter_mut()).zip(&x) {
        (*si, *ci) = sin_cos_reduced(xi);
    }
    let mut s = [T::zero(); N];
    let mut c = [T::zero(); N];
    let each = s.iter_mut().zip(c.iter_mut()).zip(q).zip(x.iter().zip(sin.iter().zip(&cos)));
    for (((si, ci), &qi), (xi, (&a, &b))) in each {
        if xi.abs() <= REDUCED_RANGE {
            *si = nalgebra::convert(a);
            *ci = nalgebra::convert(b);
        } else {
            (*si, *ci) = qi.sin_cos();
        }
    }
    (s, c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_libm_to_about_one_ulp() {
        let mut worst = 0.0f64;
        let mut x = -60.0;
        while x <= 60.0 {
            let (s, c) = sin_cos_reduced(x);
            let (ls, lc) = <f64 as nalgebra::ComplexField>::sin_cos(x);
            worst = worst.max((s - ls).abs()).max((c - lc).abs());
            x += 0.000_731;
        }
        assert!(worst <= 2.3e-16, "worst absolute error {worst:e}");
        for x in [
            1e4,
            -3.3e4,
            99_999.9,
            1e-300,
            -0.0,
            0.0,
            core::f64::consts::FRAC_PI_4,
            core::f64::consts::FRAC_PI_2,
        ] {
            let (s, c) = sin_cos_reduced(x);
            let (ls, lc) = <f64 as nalgebra::ComplexField>::sin_cos(x);
            assert!((s - ls).abs() <= 1e-15 && (c - lc).abs() <= 1e-15, "{x}: {s} {c} vs {ls} {lc}");
        }
        // Outside the reduced range and for non-finite input: libm's values.
        let (s, c) = sin_cos_all(&[1e10, f64::NAN, f64::INFINITY, 0.5f64]);
        assert_eq!(s[0], 1e10f64.sin());
        assert_eq!(c[0], 1e10f64.cos());
        assert!(s[1].is_nan() && c[2].is_nan());
        assert!((s[3] - 0.5f64.sin()).abs() <= 1.2e-16);
        let (s, c) = sin_cos_all(&[0.5f32]);
        assert!((s[0] - 0.5f32.sin()).abs() <= 1e-7 && (c[0] - 0.5f32.cos()).abs() <= 1e-7);
    }
}
