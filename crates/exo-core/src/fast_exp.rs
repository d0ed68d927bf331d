//! A branch-free exp for the RBF hidden layer (eq. (22)): 128 exponentials per control step
//! are the largest single cost of the paper's controller. The same reduction gives a
//! branch-free tanh for the joints' smoothed Coulomb friction ([`crate::Friction`]), which libm
//! computed through `expm1` in ≈ 85 instructions per joint, four times per RK4 step.
//!
//! exp(u) = 2^k · p(r), with k = round(u / ln 2), r = u − k ln 2 (|r| ≤ ln 2 / 2, ln 2 split in
//! two parts so that r is exact) and p the degree-13 Taylor polynomial of exp (truncation error
//! below 4·10⁻¹⁸ relative, rounding about 1 ulp). 2^k is built from its exponent bits. Without
//! branches or calls the loop over the units vectorises. Computed in f64 for any scalar type.
//! On a vector unit with FMA ([`crate::simd`]) the reduction and every Horner step are fused
//! multiply-adds: 19 operations instead of 36, and the result within 1 ulp of the unfused one.

use nalgebra::RealField;

/// 1/ln 2.
const LOG2_E: f64 = core::f64::consts::LOG2_E;
/// ln 2 in two parts: LN2_HI has its low 32 bits zero, so k·LN2_HI is exact for |k| < 2²⁰.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000); // 6.93147180369123816490e-01
/// ln 2 − LN2_HI.
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76); // 1.90821492927058770002e-10
/// 1.5·2⁵²: adding it rounds to an integer, which then sits in the low mantissa bits.
const SHIFT: f64 = 6_755_399_441_055_744.0;
/// 1/n!, n = 13 down to 2.
const INV_FACTORIALS: [f64; 12] = [
    1.0 / 6_227_020_800.0,
    1.0 / 479_001_600.0,
    1.0 / 39_916_800.0,
    1.0 / 3_628_800.0,
    1.0 / 362_880.0,
    1.0 / 40_320.0,
    1.0 / 5_040.0,
    1.0 / 720.0,
    1.0 / 120.0,
    1.0 / 24.0,
    1.0 / 6.0,
    0.5,
];

/// a·b + c: with `fused`, one rounding (the FMA instruction, where the caller's instruction
/// set has it: [`crate::simd`] passes `fused` only there, and only with `std`, whose
/// `f64::mul_add` it is); else a product and a sum, two roundings.
#[inline(always)]
pub(crate) fn mul_add(fused: bool, a: f64, b: f64, c: f64) -> f64 {
    #[cfg(feature = "std")]
    if fused {
        return a.mul_add(b, c);
    }
    let _ = fused;
    a * b + c
}

/// k and r of u = k·ln 2 + r (|r| ≤ ln 2 / 2, r exact) and 2^k, for u in [−708, 709];
/// `fused`: see [`mul_add`] (y rounds to an integer either way; the fused k·ln 2 products are
/// exact, as the split ones are).
#[inline(always)]
fn reduce(fused: bool, u: f64) -> (f64, f64) {
    let y = mul_add(fused, u, LOG2_E, SHIFT);
    let kf = y - SHIFT;
    let r = mul_add(fused, -kf, LN2_LO, mul_add(fused, -kf, LN2_HI, u));
    // k = y's mantissa minus SHIFT's, in [−1022, 1023]: 2^k from its biased exponent.
    let k = y.to_bits().wrapping_sub(SHIFT.to_bits());
    let scale = f64::from_bits(k.wrapping_add(1023) << 52);
    (r, scale)
}

/// e^r − 1 − r − r²/2 … by Horner: the degree-13 Taylor polynomial of e^r, less its constant
/// term, divided by r (so e^r = (p·r + 1)·r + 1 with p from here).
#[inline(always)]
fn taylor(fused: bool, r: f64) -> f64 {
    let mut p = 0.0;
    for c in INV_FACTORIALS {
        p = mul_add(fused, p, r, c);
    }
    p
}

/// e^u in f64 to about 1 ulp, for u clamped to [−708, 709] (the range of normal results);
/// NaN gives NaN. With `fused`, its products and sums are fused (see [`mul_add`]): within 1 ulp
/// of the unfused value.
#[inline(always)]
pub(crate) fn exp_f64_with(fused: bool, u: f64) -> f64 {
    let (r, scale) = reduce(fused, u.clamp(-708.0, 709.0));
    let fma = |a, b, c| mul_add(fused, a, b, c);
    fma(fma(taylor(fused, r), r, 1.0), r, 1.0) * scale
}

/// tanh x in f64 to a few ulp, branch-free: with t = e^(−2|x|) − 1 (from the reduction of
/// [`exp_f64_with`] without its constant term, so that small |x| loses nothing to cancellation),
/// tanh |x| = −t / (t + 2), and the sign of x. |x| > 30 gives ±1 (as in f64 arithmetic);
/// NaN gives NaN.
#[inline(always)]
pub(crate) fn tanh_f64(x: f64) -> f64 {
    const SIGN: u64 = 1 << 63;
    let u = -2.0 * f64::from_bits(x.to_bits() & !SIGN);
    // A select that keeps NaN (f64::max would replace it).
    let (r, scale) = reduce(false, if u < -60.0 { -60.0 } else { u });
    // e^u − 1 = 2^k (e^r − 1) + (2^k − 1): for k = 0 the first term alone, otherwise |e^u − 1|
    // ≥ 0.29 and the two terms do not cancel.
    let t = (taylor(false, r) * r + 1.0) * r * scale + (scale - 1.0);
    let magnitude = -t / (t + 2.0);
    f64::from_bits(magnitude.to_bits() & !SIGN | x.to_bits() & SIGN)
}

/// tanh x for any scalar: [`tanh_f64`] when x converts to f64, else `x.tanh()`.
#[inline(always)]
pub(crate) fn tanh<T: RealField + Copy>(x: T) -> T {
    match nalgebra::try_convert::<T, f64>(x) {
        Some(u) => nalgebra::convert::<f64, T>(tanh_f64(u)),
        None => x.tanh(),
    }
}

/// e^x for any scalar: [`exp_f64_with`] when x converts to f64 (f64, f32), else `x.exp()`.
#[inline(always)]
pub(crate) fn exp_with<T: RealField + Copy>(fused: bool, x: T) -> T {
    match nalgebra::try_convert::<T, f64>(x) {
        Some(u) => nalgebra::convert::<f64, T>(exp_f64_with(fused, u)),
        None => x.exp(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_exp_to_two_ulp() {
        let mut worst = 0.0f64;
        let mut u = -708.0;
        while u <= 709.0 {
            let (a, b) = (exp_f64_with(false, u), <f64 as nalgebra::ComplexField>::exp(u));
            worst = worst.max(((a - b) / b).abs());
            u += 0.001_3;
        }
        assert!(worst <= 4.5e-16, "worst relative error {worst:e}");
        // Fused: as close to libm, and within 1 ulp of the unfused value.
        let (mut worst, mut apart) = (0.0f64, 0.0f64);
        let mut u = -708.0;
        while u <= 709.0 {
            let (a, b, c) =
                (exp_f64_with(true, u), <f64 as nalgebra::ComplexField>::exp(u), exp_f64_with(false, u));
            worst = worst.max(((a - b) / b).abs());
            apart = apart.max(((a - c) / c).abs());
            u += 0.001_3;
        }
        assert!(worst <= 4.5e-16 && apart <= 2.3e-16, "fused: worst {worst:e}, from unfused {apart:e}");
        assert!(exp_f64_with(true, f64::NAN).is_nan());
        assert_eq!(exp_f64_with(true, 0.0), 1.0);
        assert!(exp_f64_with(false, f64::NAN).is_nan());
        assert_eq!(exp_f64_with(false, 0.0), 1.0);
        assert!(exp_f64_with(false, -1e300) > 0.0 && exp_f64_with(false, -1e300) < 1e-307);
        assert!((exp_with::<f32>(false, -1.5) - <f32 as nalgebra::ComplexField>::exp(-1.5)).abs() < 1e-7);
    }

    #[test]
    fn tanh_matches_libm_to_a_few_ulp() {
        let libm = <f64 as nalgebra::ComplexField>::tanh;
        let mut worst = 0.0f64;
        // Every scale from subnormal to saturated, both signs, and a fine grid over [−20, 20].
        let mut x = 1e-310;
        while x < 40.0 {
            for v in [x, -x] {
                worst = worst.max(((tanh_f64(v) - libm(v)) / libm(v)).abs());
            }
            x *= 1.013;
        }
        let mut x = -20.0;
        while x <= 20.0 {
            if x != 0.0 {
                worst = worst.max(((tanh_f64(x) - libm(x)) / libm(x)).abs());
            }
            x += 0.000_77;
        }
        assert!(worst <= 6e-16, "worst relative error {worst:e}");
        assert_eq!(tanh_f64(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(tanh_f64(-0.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(tanh_f64(f64::INFINITY), 1.0);
        assert_eq!(tanh_f64(-1e300), -1.0);
        assert_eq!(tanh_f64(31.0), 1.0);
        assert!(tanh_f64(f64::NAN).is_nan());
        assert!((tanh::<f32>(0.3) - <f32 as nalgebra::ComplexField>::tanh(0.3)).abs() < 1e-7);
    }
}
