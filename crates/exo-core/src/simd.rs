//! Run-time dispatch of the RBF network's loops (eqs. (22), (23), (59)) to the processor's
//! vector units, with [`pulp`].
//!
//! Each kernel is written once as plain slice code and run through [`pulp::Arch::dispatch`]:
//! pulp compiles it inside functions built for AVX-512 (x86-64-v4), AVX2 + FMA (x86-64-v3) and
//! the target's baseline, and picks the best one the processor has (with `std`, by
//! `is_x86_feature_detected!`; without, by `cpuid`; on other architectures the baseline). The
//! kernels are `#[inline(always)]` so that the compiler vectorises them with the wider lanes;
//! no `target-cpu` flag is needed, so the portable wheel and the no_std build are one source.
//!
//! The kernels use only element-wise operations and the fixed four-lane sums already in the
//! scalar code: no reassociation. On a vector unit (AVX2 + FMA, AVX-512) they fuse each
//! product with its sum ([`mul_add`]: one rounding instead of two, `std` builds only), so those
//! paths agree with the portable scalar path to an ulp or two per value, not bitwise (tested
//! below); the scalar path, and so the no_std firmware build, computes `a * b + c`, which Rust
//! never contracts. All unsafe code (the `#[target_feature]` calls) is inside pulp; exo keeps
//! `forbid(unsafe_code)`.

use nalgebra::RealField;
use pulp::{Arch, Simd, WithSimd};

/// The instruction set the kernels run on: the best one this processor has.
#[inline]
pub(crate) fn best() -> Arch {
    Arch::new()
}

/// Whether the kernels fuse on `S`: every vector unit pulp dispatches to has FMA; the scalar
/// baseline does not (or is not known to).
#[inline(always)]
fn fuses<S: Simd>() -> bool {
    !S::IS_SCALAR
}

/// a·b + c in a kernel: with `fused`, one rounding (`f64::mul_add`/`f32::mul_add`, which the
/// target features of the dispatched function turn into the FMA instruction); else a product and
/// a sum. Other scalar types are never fused.
#[inline(always)]
pub(crate) fn mul_add<T: RealField + Copy>(fused: bool, a: T, b: T, c: T) -> T {
    #[cfg(feature = "std")]
    if fused {
        use nalgebra::{convert, try_convert};
        if let (Some(a), Some(b), Some(c)) = (try_convert::<T, f64>(a), try_convert(b), try_convert(c)) {
            // f32 → f64 → f32 is exact, and the compiler removes the pair.
            match core::mem::size_of::<T>() {
                8 => return convert::<f64, T>(a.mul_add(b, c)),
                4 => return convert::<f64, T>(f64::from((a as f32).mul_add(b as f32, c as f32))),
                _ => {}
            }
        }
    }
    let _ = fused;
    a * b + c
}

/// Φ_i = exp(−‖x − c_i‖² / σ_i²) for every unit (eq. (22)); `by_dim` holds the centres
/// dimension by dimension (H values of coordinate 0, then of coordinate 1, …), `widths` the σ_i.
///
/// Dimension-major and into local arrays: every loop runs over H contiguous values with nothing
/// that may alias, which the compiler vectorises reliably (a loop over the units with their
/// `IN` coordinates each was vectorised in one build and not in another). The squares are
/// added in the same order as in a per-unit sum from zero, so Φ is bitwise that sum's (fused
/// where `fused`, as a per-unit sum with `mul_add` would be).
#[inline(always)]
fn phi_kernel<T: RealField + Copy, const IN: usize, const H: usize>(
    fused: bool,
    by_dim: &[T],
    widths: &[T; H],
    x: &[T; IN],
    phi: &mut [T; H],
) {
    // ‖x − c_i‖² summed into Φ itself in dimension order (no local arrays to clear and copy:
    // `phi` is a unique reference, so nothing aliases). The first square is written, not added
    // to a zero (the same value: d² ≥ 0, and 0 + d² = d²).
    let mut columns = x.iter().zip(by_dim.chunks_exact(H.max(1)));
    match columns.next() {
        Some((&xd, col)) => {
            for (a, &c) in phi.iter_mut().zip(col) {
                let d = xd - c;
                *a = d * d;
            }
        }
        None => *phi = [T::zero(); H],
    }
    for (&xd, col) in columns {
        for (a, &c) in phi.iter_mut().zip(col) {
            let d = xd - c;
            *a = mul_add(fused, d, d, *a);
        }
    }
    for (p, &s) in phi.iter_mut().zip(widths) {
        *p = crate::fast_exp::exp_with(fused, -*p / (s * s));
    }
}

/// Σ a_i b_i over two slices, in four independent partial sums (so that the additions need not
/// wait for each other and can use SIMD lanes): the order of ω̂ᵀΦ's sums per column, and the
/// reference the output kernels are tested against.
#[cfg(test)]
#[inline(always)]
pub(crate) fn dot<T: RealField + Copy>(fused: bool, a: &[T], b: &[T]) -> T {
    let (acc, tail) = dot_lanes(fused, a, b);
    reduce(acc, tail)
}

/// The four partial sums of [`dot`] (lane k: the products of the elements ≡ k mod 4, in order)
/// and the sum of the tail past the last whole four.
#[inline(always)]
fn dot_lanes<T: RealField + Copy>(fused: bool, a: &[T], b: &[T]) -> ([T; 4], T) {
    let n = a.len().min(b.len());
    let (a, b) = (a.get(..n).unwrap_or_default(), b.get(..n).unwrap_or_default());
    let ((ca, ra), (cb, rb)) = (a.as_chunks::<4>(), b.as_chunks::<4>());
    let tail = ra.iter().zip(rb).fold(T::zero(), |s, (&x, &y)| mul_add(fused, x, y, s));
    let mut acc = [T::zero(); 4];
    for (x, y) in ca.iter().zip(cb) {
        for ((s, &xi), &yi) in acc.iter_mut().zip(x).zip(y) {
            *s = mul_add(fused, xi, yi, *s);
        }
    }
    (acc, tail)
}

/// The sum of [`dot`] from its partial sums.
#[inline(always)]
fn reduce<T: RealField + Copy>([s0, s1, s2, s3]: [T; 4], tail: T) -> T {
    (s0 + s1) + (s2 + s3) + tail
}

/// Columns of ω̂ whose partial sums [`Output`] holds at once.
const OUTPUT_GROUP: usize = 8;

/// True when every value is finite: x·0 is 0 for a finite x and NaN otherwise, and a sum of
/// those in four independent lanes vectorises (no branch per value).
#[inline(always)]
pub(crate) fn all_finite<T: RealField + Copy>(v: &[T]) -> bool {
    let mut acc = [T::zero(); 4];
    let chunks = v.chunks_exact(4);
    let tail_ok = chunks.remainder().iter().all(|x| x.is_finite());
    for c in chunks {
        for (a, &x) in acc.iter_mut().zip(c) {
            *a += x * T::zero();
        }
    }
    tail_ok && acc.iter().all(|a| *a == T::zero())
}

/// The weight law (59) on every column: ω̂_j ← ω̂_j·(1 − rate_j σ) − (rate_j α_jj z_j)·Φ (two
/// operations per weight, the second fused where `fused`), rates = Ξ_j dt.
#[inline(always)]
fn apply_update<T: RealField + Copy, const H: usize>(
    fused: bool,
    weights: &mut [T],
    phi: &[T; H],
    z_alpha: &[T],
    rates: &[T],
    sigma: T,
) {
    let columns = weights.chunks_exact_mut(H.max(1));
    for ((col, &az), &rate) in columns.zip(z_alpha).zip(rates) {
        let keep = T::one() - rate * sigma;
        let gain = rate * az;
        for (w, &p) in col.iter_mut().zip(phi) {
            *w = mul_add(fused, -gain, p, *w * keep);
        }
    }
}

/// The largest |v_i| (0 for no values), in four lanes.
#[inline(always)]
fn max_abs<T: RealField + Copy>(v: &[T]) -> T {
    let (chunks, rest) = v.as_chunks::<4>();
    let mut acc = [T::zero(); 4];
    for c in chunks {
        for (a, &x) in acc.iter_mut().zip(c) {
            // A compare and select (one vector max), not `max`'s NaN rules: the inputs are finite.
            let y = x.abs();
            *a = if y > *a { y } else { *a };
        }
    }
    let [a0, a1, a2, a3] = acc;
    rest.iter().fold(a0.max(a1).max(a2.max(a3)), |m, &x| m.max(x.abs()))
}

/// The bound on the new weights when none of them can leave the finite range, else `None`.
///
/// With B ≥ max |ω̂| (`weight_bound`, kept by the network so that no pass over ω̂ is needed)
/// and P = max |Φ|, every new weight is at most B·max_j |1 − rate_j σ| + max_j |rate_j α z_j|·P
/// in magnitude, up to three roundings of relative 2⁻⁵³ (2⁻²⁴ for f32), which the returned
/// bound includes (eight epsilons of room). It holds when that bound is a quarter of the
/// largest number or less. Needs finite inputs.
#[inline(always)]
fn update_bound<T: RealField + Copy>(
    weight_bound: T,
    phi: &[T],
    z_alpha: &[T],
    rates: &[T],
    sigma: T,
) -> Option<T> {
    let (keep, gain) = rates.iter().zip(z_alpha).fold((T::zero(), T::zero()), |(k, g), (&rate, &az)| {
        (k.max((T::one() - rate * sigma).abs()), g.max((rate * az).abs()))
    });
    let bound = weight_bound * keep + gain * max_abs(phi);
    let bound = bound + bound * (T::default_epsilon() * nalgebra::convert::<f64, T>(8.0));
    let quarter = T::max_value().map(|m| m / nalgebra::convert::<f64, T>(4.0))?;
    (bound <= quarter).then_some(bound)
}

/// The largest |ω̂_i| on `arch` (0 for no weights): the exact bound the network starts from
/// when its weights are set.
#[inline]
pub(crate) fn weight_bound<T: RealField + Copy>(arch: Arch, weights: &[T]) -> T {
    arch.dispatch(MaxAbs { v: weights })
}

struct MaxAbs<'a, T> {
    v: &'a [T],
}

impl<T: RealField + Copy> WithSimd for MaxAbs<'_, T> {
    type Output = T;
    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) -> T {
        max_abs(self.v)
    }
}

struct Phi<'a, T, const IN: usize, const H: usize> {
    by_dim: &'a [T],
    widths: &'a [T; H],
    x: &'a [T; IN],
    phi: &'a mut [T; H],
}

impl<T: RealField + Copy, const IN: usize, const H: usize> WithSimd for Phi<'_, T, IN, H> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) {
        phi_kernel(fuses::<S>(), self.by_dim, self.widths, self.x, self.phi)
    }
}

struct Output<'a, T, const H: usize> {
    weights: &'a [T],
    phi: &'a [T; H],
    out: &'a mut [T],
}

impl<T: RealField + Copy, const H: usize> WithSimd for Output<'_, T, H> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) {
        // All partial sums of a group of columns first, their reductions after: summed in one
        // go, the compiler shuffled the four lanes into pairs of two-wide vectors (3.5
        // instructions per weight); apart, each column's lanes are one four-wide vector. The
        // same operations in the same order, so the result is unchanged.
        let fused = fuses::<S>();
        let groups = self.out.chunks_mut(OUTPUT_GROUP).zip(self.weights.chunks(OUTPUT_GROUP * H.max(1)));
        for (outs, cols) in groups {
            let mut lanes = [([T::zero(); 4], T::zero()); OUTPUT_GROUP];
            for (l, col) in lanes.iter_mut().zip(cols.chunks_exact(H.max(1))) {
                *l = dot_lanes(fused, col, self.phi);
            }
            for (o, &(acc, tail)) in outs.iter_mut().zip(&lanes) {
                *o = reduce(acc, tail);
            }
        }
    }
}

/// [`Output`] for f64 on AVX2 + FMA, in explicit four-wide vectors (auto-vectorised, the
/// loads of Φ repeat for every column, and a loop over the columns inside the loop over H
/// vectorised worse: docs/performance.md, round 9). Each four of Φ is loaded once and
/// multiplied into the four-lane sums of every column: per column exactly the fused operations
/// of [`dot`] in its order (lane k: the products of the elements ≡ k mod 4, in order; the tail
/// after), so bitwise what the auto-vectorised kernel gives on a vector unit (tested).
#[cfg(all(target_arch = "x86_64", feature = "std"))]
struct OutputF64<'a, const H: usize, const OUT: usize> {
    v3: pulp::x86::V3,
    weights: &'a [[f64; H]; OUT],
    phi: &'a [f64; H],
    out: &'a mut [f64; OUT],
}

#[cfg(all(target_arch = "x86_64", feature = "std"))]
impl<const H: usize, const OUT: usize> WithSimd for OutputF64<'_, H, OUT> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) {
        use pulp::{bytemuck::cast, f64x4};
        let Self { v3, weights, phi, out } = self;
        let (quads, rest) = pulp::as_arrays::<4, f64>(phi);
        // One column's four lanes and tail as `dot` sums them.
        let finish = |lanes: f64x4, col: &[f64; H]| {
            let tail = pulp::as_arrays::<4, f64>(col)
                .1
                .iter()
                .zip(rest)
                .fold(0.0, |s, (&x, &y)| mul_add(true, x, y, s));
            reduce(cast::<f64x4, [f64; 4]>(lanes), tail)
        };
        // Four columns at a time, their sums in four named registers (an array of them, indexed
        // in a loop, stayed in memory).
        let (groups, single) = pulp::as_arrays::<4, [f64; H]>(weights);
        let (out4, out1) = pulp::as_arrays_mut::<4, f64>(out);
        for (o, [c0, c1, c2, c3]) in out4.iter_mut().zip(groups) {
            let zero = v3.splat_f64x4(0.0);
            let (mut a0, mut a1, mut a2, mut a3) = (zero, zero, zero, zero);
            let columns = quads_of(c0).iter().zip(quads_of(c1)).zip(quads_of(c2)).zip(quads_of(c3));
            for ((((&w0, &w1), &w2), &w3), &p) in columns.zip(quads) {
                let p: f64x4 = cast(p);
                a0 = v3.mul_add_f64x4(cast(w0), p, a0);
                a1 = v3.mul_add_f64x4(cast(w1), p, a1);
                a2 = v3.mul_add_f64x4(cast(w2), p, a2);
                a3 = v3.mul_add_f64x4(cast(w3), p, a3);
            }
            *o = [finish(a0, c0), finish(a1, c1), finish(a2, c2), finish(a3, c3)];
        }
        for (o, col) in out1.iter_mut().zip(single) {
            let mut a = v3.splat_f64x4(0.0);
            for (&w, &p) in quads_of(col).iter().zip(quads) {
                a = v3.mul_add_f64x4(cast(w), cast(p), a);
            }
            *o = finish(a, col);
        }
    }
}

/// The whole fours of a column (its tail is summed apart).
#[cfg(all(target_arch = "x86_64", feature = "std"))]
#[inline(always)]
fn quads_of<const H: usize>(col: &[f64; H]) -> &[[f64; 4]] {
    pulp::as_arrays::<4, f64>(col).0
}

/// ω̂ᵀΦ by [`OutputF64`] when `T` is f64 and the processor has AVX2 + FMA; false (nothing
/// written) otherwise. `std` builds only: without it the kernels do not fuse ([`mul_add`]), and
/// the no_std build stays as it was.
#[cfg(all(target_arch = "x86_64", feature = "std"))]
#[inline]
fn output_f64_on_avx2<T: RealField + Copy, const H: usize, const OUT: usize>(
    weights: &[[T; H]; OUT],
    phi: &[T; H],
    out: &mut [T; OUT],
) -> bool {
    use core::any::Any;
    let Some(v3) = pulp::x86::V3::try_new() else { return false };
    let (Some(weights), Some(phi)) = (
        (weights as &dyn Any).downcast_ref::<[[f64; H]; OUT]>(),
        (phi as &dyn Any).downcast_ref::<[f64; H]>(),
    ) else {
        return false;
    };
    let Some(out) = (out as &mut dyn Any).downcast_mut::<[f64; OUT]>() else { return false };
    Simd::vectorize(v3, OutputF64 { v3, weights, phi, out });
    true
}

/// How [`update`] writes the new weights.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mode {
    /// Into ω̂ itself (finite), only when no new weight can leave the finite range (see
    /// [`update_bound`]); else nothing is written and the result is `MightOverflow`.
    InPlace,
    /// Into a copy of ω̂, whatever comes out: the caller keeps it only when `Done`.
    Checked,
}

struct Update<'a, T, const H: usize> {
    mode: Mode,
    weights: &'a mut [T],
    /// In: an upper bound of max |ω̂| (read by `InPlace` only). Out, when `Done`: an upper bound
    /// of the new max |ω̂| (`InPlace`), or exactly the new max |ω̂| (`Checked`).
    bound: &'a mut T,
    phi: &'a [T; H],
    z_alpha: &'a [T],
    rates: &'a [T],
    sigma: T,
}

/// What [`update`] found: success, Φ not finite (nothing written), a new weight not finite
/// (`Checked`: the copy holds the partial result) or one that might not be (`InPlace`: nothing
/// written).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum UpdateResult {
    /// Every new weight is written, and finite.
    Done,
    /// Φ has a non-finite entry; the weights are unchanged.
    NonFinitePhi,
    /// A new weight is not finite.
    NonFiniteWeight,
    /// The bound of [`update_bound`] does not hold; the weights are unchanged.
    MightOverflow,
}

impl<T: RealField + Copy, const H: usize> WithSimd for Update<'_, T, H> {
    type Output = UpdateResult;
    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) -> UpdateResult {
        let Self { mode, weights, bound, phi, z_alpha, rates, sigma } = self;
        let fused = fuses::<S>();
        if !all_finite(phi) {
            return UpdateResult::NonFinitePhi;
        }
        match mode {
            Mode::InPlace => match update_bound(*bound, phi, z_alpha, rates, sigma) {
                Some(next) => {
                    apply_update(fused, weights, phi, z_alpha, rates, sigma);
                    *bound = next;
                    UpdateResult::Done
                }
                None => UpdateResult::MightOverflow,
            },
            Mode::Checked => {
                apply_update(fused, weights, phi, z_alpha, rates, sigma);
                if all_finite(weights) {
                    *bound = max_abs(weights);
                    UpdateResult::Done
                } else {
                    UpdateResult::NonFiniteWeight
                }
            }
        }
    }
}

struct SumOfSquares<'a, T> {
    v: &'a [T],
}

impl<T: RealField + Copy> WithSimd for SumOfSquares<'_, T> {
    type Output = T;
    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) -> T {
        squares_in_sixteen(fuses::<S>(), self.v)
    }
}

/// Σ v_i² in sixteen partial sums (lane k: the squares of the elements ≡ k mod 16, in order),
/// added pairwise, then the tail past the last whole sixteen. Four vectors of four lanes: in
/// [`dot`]'s four partial sums every fused multiply-add waits for the one before (its latency,
/// four cycles, per four values); here four chains run side by side.
#[inline(always)]
fn squares_in_sixteen<T: RealField + Copy>(fused: bool, v: &[T]) -> T {
    let (chunks, rest) = v.as_chunks::<16>();
    let mut acc = [T::zero(); 16];
    for c in chunks {
        for (s, &x) in acc.iter_mut().zip(c) {
            *s = mul_add(fused, x, x, *s);
        }
    }
    let [a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13, a14, a15] = acc;
    let lanes =
        [(a0 + a4) + (a8 + a12), (a1 + a5) + (a9 + a13), (a2 + a6) + (a10 + a14), (a3 + a7) + (a11 + a15)];
    let tail = rest.iter().fold(T::zero(), |s, &x| mul_add(fused, x, x, s));
    reduce(lanes, tail)
}

/// [`squares_in_sixteen`] for f64 on AVX2 + FMA, in four explicit four-wide sums (the
/// auto-vectorised loop paired the lanes into two-wide vectors with a shuffle for every two
/// values: 900 instructions for 512 weights). The same fused operations in the same order, so
/// bitwise [`squares_in_sixteen`] with `fused` (tested).
#[cfg(all(target_arch = "x86_64", feature = "std"))]
struct SquaresF64<'a> {
    v3: pulp::x86::V3,
    v: &'a [f64],
}

#[cfg(all(target_arch = "x86_64", feature = "std"))]
impl WithSimd for SquaresF64<'_> {
    type Output = f64;
    #[inline(always)]
    fn with_simd<S: Simd>(self, _: S) -> f64 {
        use pulp::{bytemuck::cast, f64x4};
        let Self { v3, v } = self;
        let (sixteens, rest) = pulp::as_arrays::<16, f64>(v);
        let zero = v3.splat_f64x4(0.0);
        let (mut a0, mut a1, mut a2, mut a3) = (zero, zero, zero, zero);
        for x in sixteens {
            let ([x0, x1, x2, x3], _) = pulp::as_arrays::<4, f64>(x) else { continue };
            let (x0, x1, x2, x3): (f64x4, f64x4, f64x4, f64x4) = (cast(*x0), cast(*x1), cast(*x2), cast(*x3));
            a0 = v3.mul_add_f64x4(x0, x0, a0);
            a1 = v3.mul_add_f64x4(x1, x1, a1);
            a2 = v3.mul_add_f64x4(x2, x2, a2);
            a3 = v3.mul_add_f64x4(x3, x3, a3);
        }
        let lanes = v3.add_f64x4(v3.add_f64x4(a0, a1), v3.add_f64x4(a2, a3));
        let tail = rest.iter().fold(0.0, |s, &x| mul_add(true, x, x, s));
        reduce(cast::<f64x4, [f64; 4]>(lanes), tail)
    }
}

/// Σ ω̂_ij² over the columns `weights` on `arch`, in sixteen partial sums
/// ([`squares_in_sixteen`] of the columns one after another).
#[inline]
pub(crate) fn sum_of_squares<T: RealField + Copy, const H: usize, const OUT: usize>(
    arch: Arch,
    weights: &[[T; H]; OUT],
) -> T {
    #[cfg(all(target_arch = "x86_64", feature = "std"))]
    if !matches!(arch, Arch::Scalar) {
        use core::any::Any;
        let f64_weights = (weights as &dyn Any).downcast_ref::<[[f64; H]; OUT]>();
        if let (Some(v3), Some(w)) = (pulp::x86::V3::try_new(), f64_weights) {
            let sum = Simd::vectorize(v3, SquaresF64 { v3, v: w.as_flattened() });
            if let Some(&sum) = (&sum as &dyn Any).downcast_ref::<T>() {
                return sum;
            }
        }
    }
    arch.dispatch(SumOfSquares { v: weights.as_flattened() })
}

/// `run_on_avx2!([generics] [parameters] Name { field: Type = value, … } -> Output, body)` runs
/// `body` (the fields bound by name, by value; a reference field may use the lifetime `'a`)
/// through [`on_avx2`]: it declares the `WithSimd` struct `Name` for that one call, since a
/// closure would not be inlined into the target-feature function (its `FnOnce::call_once` stays
/// baseline code) and a struct whose method is `#[inline(always)]` is. Everything `body` calls
/// must be `#[inline(always)]` to be compiled for AVX2.
macro_rules! run_on_avx2 {
    ([$($generics:tt)*] [$($params:tt)*] $name:ident { $($arg:ident: $ty:ty = $val:expr),* $(,)? }
        -> $out:ty, $body:expr) => {{
        struct $name<'a, $($generics)*> {
            lifetime: core::marker::PhantomData<&'a ()>,
            $($arg: $ty,)*
        }
        impl<'a, $($generics)*> pulp::WithSimd for $name<'a, $($params)*> {
            type Output = $out;
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _: S) -> $out {
                let Self { lifetime: _, $($arg,)* } = self;
                $body
            }
        }
        crate::simd::on_avx2($name { lifetime: core::marker::PhantomData, $($arg: $val,)* })
    }};
}
pub(crate) use run_on_avx2;

/// Runs `op` compiled for AVX2 + FMA (x86-64-v3) when the processor has it, else for the
/// target's baseline: for scalar code (the dynamics), which gains the three-operand VEX encoding
/// but no lanes. AVX-512 adds nothing there, and a third copy of that code would only cost
/// compile time. Scalar code contracts no FMA (nothing here calls [`mul_add`]), so both give the
/// same floats.
#[inline(always)]
pub(crate) fn on_avx2<Op: WithSimd>(op: Op) -> Op::Output {
    #[cfg(target_arch = "x86_64")]
    if let Some(v3) = pulp::x86::V3::try_new() {
        return Simd::vectorize(v3, op);
    }
    Simd::vectorize(pulp::Scalar, op)
}

/// Φ(x) of eq. (22) on `arch`: see [`phi_kernel`].
#[inline]
pub(crate) fn phi<T: RealField + Copy, const IN: usize, const H: usize>(
    arch: Arch,
    by_dim: &[T],
    widths: &[T; H],
    x: &[T; IN],
    phi: &mut [T; H],
) {
    arch.dispatch(Phi { by_dim, widths, x, phi })
}

/// ω̂ᵀΦ of eq. (23) on `arch`: `out_j` = column j of `weights` · Φ. On a vector unit, f64
/// runs in explicit AVX2 vectors (`OutputF64`, the same bits; `std` builds).
#[inline]
pub(crate) fn output<T: RealField + Copy, const H: usize, const OUT: usize>(
    arch: Arch,
    weights: &[[T; H]; OUT],
    phi: &[T; H],
    out: &mut [T; OUT],
) {
    #[cfg(all(target_arch = "x86_64", feature = "std"))]
    if !matches!(arch, Arch::Scalar) && output_f64_on_avx2(weights, phi, out) {
        return;
    }
    arch.dispatch(Output { weights: weights.as_flattened(), phi, out: out.as_mut_slice() })
}

/// The weight law (59) on `arch` on the column-major `weights`, as `mode` says: in place on ω̂
/// (no copy; when no weight can overflow) or on a copy of it. The same operations either way,
/// so bitwise the same weights. `bound`: see [`Update`]'s field.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn update<T: RealField + Copy, const H: usize>(
    arch: Arch,
    mode: Mode,
    weights: &mut [T],
    bound: &mut T,
    phi: &[T; H],
    z_alpha: &[T],
    rates: &[T],
    sigma: T,
) -> UpdateResult {
    arch.dispatch(Update { mode, weights, bound, phi, z_alpha, rates, sigma })
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;

    /// SplitMix64, uniform in [lo, hi).
    struct Rng(u64);
    impl Rng {
        fn range(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
        }
    }

    /// Whether `arch` fuses products and sums (a vector unit, in a `std` build).
    fn fused(arch: Arch) -> bool {
        cfg!(feature = "std") && !matches!(arch, Arch::Scalar)
    }

    /// `a` equals `b` bitwise when `exact`, else to `tol` (absolute, per element).
    fn agree(what: &str, a: &[f64], b: &[f64], exact: bool, tol: impl Fn(usize) -> f64) {
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            let ok = if exact { x.to_bits() == y.to_bits() } else { (x - y).abs() <= tol(i) };
            assert!(ok, "{what} differs at {i}: {x:e} against {y:e}");
        }
    }

    /// The dispatched path on `IN` inputs, `H` units and `OUT` outputs against the scalar path:
    /// bitwise where it does not fuse, else within a few rounding errors of each result.
    fn check<const IN: usize, const H: usize, const OUT: usize>(rng: &mut Rng, fast: Arch) {
        let exact = !fused(fast);
        let by_dim: std::vec::Vec<f64> = (0..IN * H).map(|_| rng.range(-2.0, 2.0)).collect();
        let widths: [f64; H] = core::array::from_fn(|_| rng.range(0.05, 3.0));
        let x: [f64; IN] = core::array::from_fn(|_| rng.range(-2.5, 2.5));
        let (mut pa, mut pb) = ([0.0; H], [0.0; H]);
        phi(Arch::Scalar, &by_dim, &widths, &x, &mut pa);
        phi(fast, &by_dim, &widths, &x, &mut pb);
        // exp(−u) moves by u times the relative error of u: 1e-12 relative covers u ≤ 708.
        agree("phi", &pa, &pb, exact, |i| 1e-12 * pa[i]);
        // The per-unit definition of eq. (22), summed from zero in dimension order: bitwise equal.
        for (i, p) in pa.iter().enumerate() {
            let d2 = (0..IN).fold(0.0, |acc, d| {
                let e = x[d] - by_dim[d * H + i];
                acc + e * e
            });
            assert_eq!(
                p.to_bits(),
                crate::fast_exp::exp_with(false, -d2 / (widths[i] * widths[i])).to_bits()
            );
        }

        let w: std::vec::Vec<f64> = (0..H * OUT).map(|_| rng.range(-50.0, 50.0)).collect();
        let (mut oa, mut ob) = ([0.0; OUT], [0.0; OUT]);
        let columns: [[f64; H]; OUT] = core::array::from_fn(|j| core::array::from_fn(|i| w[j * H + i]));
        output(Arch::Scalar, &columns, &pa, &mut oa);
        output(fast, &columns, &pa, &mut ob);
        // Each output is its column's dot product, to the bit, on whatever path `fast` takes
        // (the explicit AVX2 vectors for f64 included).
        for (j, col) in columns.iter().enumerate() {
            assert_eq!(ob[j].to_bits(), dot(fused(fast), col, &pa).to_bits(), "output {j} against dot");
        }
        // Relative to Σ|ω̂_i Φ_i| (the sum may cancel).
        let scale = |j: usize| (0..H).map(|i| (w[j * H + i] * pa[i]).abs()).sum::<f64>();
        agree("output", &oa, &ob, exact, |j| 1e-14 * scale(j));

        let za: [f64; OUT] = core::array::from_fn(|_| rng.range(-10.0, 10.0));
        let rates: [f64; OUT] = core::array::from_fn(|_| rng.range(0.0, 0.01));
        let (mut na, mut nb) = (w.clone(), w.clone());
        let (mut ba, mut bb) = (0.0, 0.0);
        assert_eq!(
            update(Arch::Scalar, Mode::Checked, &mut na, &mut ba, &pa, &za, &rates, 0.55),
            UpdateResult::Done
        );
        assert_eq!(update(fast, Mode::Checked, &mut nb, &mut bb, &pa, &za, &rates, 0.55), UpdateResult::Done);
        // `Checked` returns the exact largest new |ω̂|.
        assert_eq!(ba, na.iter().fold(0.0, |m: f64, w| m.max(w.abs())));
        assert_eq!(bb, nb.iter().fold(0.0, |m: f64, w| m.max(w.abs())));
        let term = |k: usize| {
            let (j, i) = (k / H, k % H);
            (w[k] * (1.0 - rates[j] * 0.55)).abs() + (rates[j] * za[j] * pa[i]).abs()
        };
        agree("update", &na, &nb, exact, |k| 4.5e-16 * term(k));
        // In place and on a copy: the same operations, bitwise the same weights on any path.
        let mut nc = w.clone();
        let mut bc = weight_bound(fast, &w);
        assert_eq!(update(fast, Mode::InPlace, &mut nc, &mut bc, &pa, &za, &rates, 0.55), UpdateResult::Done);
        agree("in place", &nb, &nc, true, |_| 0.0);
        // `InPlace` returns a bound of the new weights, and not a loose one.
        assert!(bb <= bc && bc <= 2.0 * bb + 1.0, "bound {bc:e} against the largest weight {bb:e}");
    }

    /// The dispatched path (AVX-512 or AVX2 here, when present) gives the results of the
    /// portable scalar path (bitwise unless it fuses), on random inputs and for sizes with and
    /// without a tail.
    #[test]
    fn dispatched_agrees_with_scalar() {
        let fast = best();
        std::println!("dispatching to {fast:?}");
        let mut rng = Rng(7);
        for _ in 0..20 {
            check::<4, 128, 4>(&mut rng, fast);
            check::<8, 37, 4>(&mut rng, fast);
            check::<2, 1024, 3>(&mut rng, fast);
            check::<1, 5, 1>(&mut rng, fast);
            // Output counts past one group of four columns, with and without a tail of units.
            check::<4, 64, 6>(&mut rng, fast);
            check::<2, 33, 8>(&mut rng, fast);
        }
    }

    /// Every vector unit computes exactly the documented fused sequence, element by element
    /// (the four-lane sums are the code's, not the unit's): bitwise the kernels run with
    /// `fused` outside any dispatch (where `f64::mul_add` is the C library's correctly rounded
    /// fma). So AVX2 and AVX-512 machines agree bitwise. Runs on the units this processor has.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn every_vector_unit_gives_the_same_bits() {
        use pulp::x86::{V3, V4};
        let mut rng = Rng(11);
        let by_dim: std::vec::Vec<f64> = (0..4 * 128).map(|_| rng.range(-2.0, 2.0)).collect();
        let widths: [f64; 128] = core::array::from_fn(|_| rng.range(0.05, 3.0));
        let x: [f64; 4] = core::array::from_fn(|_| rng.range(-2.5, 2.5));
        let w: std::vec::Vec<f64> = (0..128 * 4).map(|_| rng.range(-50.0, 50.0)).collect();
        let (za, rates) = ([1.5, -2.0, 0.3, 4.0], [0.002, 0.001, 0.004, 0.003]);
        let run = |arch: &dyn Fn(Kernels<'_>)| {
            let (mut p, mut o, mut n) = ([0.0; 128], [0.0; 4], w.clone());
            let (by_dim, widths, x, w, za, rates) = (&by_dim, &widths, &x, &w, &za, &rates);
            arch(Kernels { by_dim, widths, x, w, za, rates, p: &mut p, o: &mut o, n: &mut n });
            (p, o, n)
        };
        let mut results = std::vec::Vec::new();
        if let Some(v3) = V3::try_new() {
            results.push(("AVX2", run(&|k| Simd::vectorize(v3, k))));
        }
        if let Some(v4) = V4::try_new() {
            results.push(("AVX-512", run(&|k| Simd::vectorize(v4, k))));
        }
        std::println!("vector units here: {:?}", results.iter().map(|r| r.0).collect::<std::vec::Vec<_>>());
        let mut p = [0.0; 128];
        phi_kernel(true, &by_dim, &widths, &x, &mut p);
        let o: std::vec::Vec<f64> = w.chunks(128).map(|col| dot(true, col, &p)).collect();
        let mut n = w.clone();
        apply_update(true, &mut n, &p, &za, &rates, 0.55);
        if results.is_empty() {
            std::println!("no vector unit here: the kernels never fuse on this processor");
        }
        for (name, r) in &results {
            let same = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
            assert!(same(&r.0, &p), "{name}: phi differs");
            assert!(same(&r.1, &o), "{name}: output differs");
            assert!(same(&r.2, &n), "{name}: update differs");
        }
    }

    /// The three kernels in a row, on the unit `vectorize` runs them on.
    #[cfg(target_arch = "x86_64")]
    struct Kernels<'a> {
        by_dim: &'a [f64],
        widths: &'a [f64; 128],
        x: &'a [f64; 4],
        w: &'a [f64],
        za: &'a [f64; 4],
        rates: &'a [f64; 4],
        p: &'a mut [f64; 128],
        o: &'a mut [f64; 4],
        n: &'a mut [f64],
    }

    #[cfg(target_arch = "x86_64")]
    impl WithSimd for Kernels<'_> {
        type Output = ();
        #[inline(always)]
        fn with_simd<S: Simd>(self, s: S) {
            Phi { by_dim: self.by_dim, widths: self.widths, x: self.x, phi: self.p }.with_simd(s);
            Output { weights: self.w, phi: self.p, out: self.o }.with_simd(s);
            let update = Update {
                mode: Mode::Checked,
                weights: self.n,
                bound: &mut 0.0,
                phi: self.p,
                z_alpha: self.za,
                rates: self.rates,
                sigma: 0.55,
            };
            assert_eq!(update.with_simd(s), UpdateResult::Done);
        }
    }

    #[test]
    fn in_place_declines_what_might_overflow_and_leaves_the_weights() {
        // `update` in place, from the exact bound of `w`.
        let in_place = |arch, w: &mut [f64], phi: &[f64; 5], za: f64, rate: f64| {
            let mut bound = weight_bound(arch, w);
            update(arch, Mode::InPlace, w, &mut bound, phi, &[za], &[rate], 0.5)
        };
        for arch in [Arch::Scalar, best()] {
            let phi = [0.5, 0.1, 0.1, 0.2, 1.0];
            // Near the top of the range: the bound exceeds a quarter of f64::MAX.
            let mut w = [1.0, 2.0, 3.0, 4.0, f64::MAX / 2.0];
            assert_eq!(in_place(arch, &mut w, &phi, 1.0, 0.1), UpdateResult::MightOverflow);
            assert_eq!(w, [1.0, 2.0, 3.0, 4.0, f64::MAX / 2.0]);
            // ... and through a huge gain.
            let mut w = [1.0, 2.0, 3.0, 4.0, 5.0];
            assert_eq!(in_place(arch, &mut w, &phi, -1e300, 1e10), UpdateResult::MightOverflow);
            assert_eq!(w, [1.0, 2.0, 3.0, 4.0, 5.0]);
            // ... and through a bound that is loose (larger than the weights): declined, not
            // trusted less.
            let mut bound = f64::MAX / 2.0;
            let r = update(arch, Mode::InPlace, &mut w, &mut bound, &phi, &[1.0], &[0.1], 0.5);
            assert_eq!((r, bound), (UpdateResult::MightOverflow, f64::MAX / 2.0));
            assert_eq!(w, [1.0, 2.0, 3.0, 4.0, 5.0]);
            let nan_phi = [0.5, f64::NAN, 0.1, 0.2, 0.3];
            assert_eq!(in_place(arch, &mut w, &nan_phi, 1.0, 0.1), UpdateResult::NonFinitePhi);
            assert_eq!(w, [1.0, 2.0, 3.0, 4.0, 5.0]);
            // Large but safe weights are updated in place, as the copy-and-check path does.
            let (mut a, mut b) =
                ([1.0, -2.0, 3.0, 4.0, f64::MAX / 8.0], [1.0, -2.0, 3.0, 4.0, f64::MAX / 8.0]);
            assert_eq!(in_place(arch, &mut a, &phi, 1.0, 0.1), UpdateResult::Done);
            let mut exact = 0.0;
            let r = update(arch, Mode::Checked, &mut b, &mut exact, &phi, &[1.0], &[0.1], 0.5);
            assert_eq!(r, UpdateResult::Done);
            assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
        }
    }

    /// The bound `InPlace` carries from step to step stays above every weight, over many steps
    /// of a run whose weights grow and shrink (rounding included), for f64 and f32.
    #[test]
    fn the_carried_bound_stays_above_the_weights() {
        fn run<T: RealField + Copy>(arch: Arch, rng: &mut Rng) {
            let c = |x: f64| nalgebra::convert::<f64, T>(x);
            let mut w: [T; 12] = core::array::from_fn(|_| c(rng.range(-1.0, 1.0)));
            let mut bound = weight_bound(arch, &w);
            for step in 0..5000 {
                let phi: [T; 6] = core::array::from_fn(|_| c(rng.range(0.0, 1.0)));
                let za = [c(rng.range(-5e3, 5e3)), c(rng.range(-1.0, 1.0))];
                let rates = [c(0.01), c(0.002)];
                let sigma = c(if step % 2 == 0 { 0.0 } else { 0.3 });
                let r = update(arch, Mode::InPlace, &mut w, &mut bound, &phi, &za, &rates, sigma);
                assert_eq!(r, UpdateResult::Done);
                let largest = weight_bound(arch, &w);
                assert!(largest <= bound, "step {step}: weight {largest:?} above the bound {bound:?}");
            }
        }
        for arch in [Arch::Scalar, best()] {
            run::<f64>(arch, &mut Rng(3));
            run::<f32>(arch, &mut Rng(5));
        }
    }

    /// The sixteen-lane sum of squares is the sum of squares: against a plain sum in order
    /// (all terms ≥ 0, so relative 1e-14 covers the rounding of 1000 terms), for lengths with and
    /// without a tail, on the scalar path and the dispatched one.
    #[test]
    fn sum_of_squares_is_the_sum_of_the_squares() {
        let mut rng = Rng(13);
        for n in [0, 1, 3, 15, 16, 17, 33, 512, 1000] {
            let v: std::vec::Vec<f64> = (0..n).map(|_| rng.range(-50.0, 50.0)).collect();
            let plain: f64 = v.iter().map(|x| x * x).sum();
            for arch in [Arch::Scalar, best()] {
                let s = arch.dispatch(SumOfSquares { v: &v });
                assert!((s - plain).abs() <= 1e-14 * plain, "n = {n}: {s:e} against {plain:e}");
            }
        }
        assert_eq!(sum_of_squares(best(), &[[3.0f32, 4.0]]), 25.0);
        // The explicit AVX2 sums are bitwise the generic ones (fused), over columns with and
        // without a tail of sixteen.
        fn columns<const H: usize, const OUT: usize>(rng: &mut Rng) {
            let w: [[f64; H]; OUT] =
                core::array::from_fn(|_| core::array::from_fn(|_| rng.range(-50.0, 50.0)));
            let generic = squares_in_sixteen(fused(best()), w.as_flattened());
            assert_eq!(sum_of_squares(best(), &w).to_bits(), generic.to_bits(), "H = {H}, OUT = {OUT}");
        }
        columns::<128, 4>(&mut rng);
        columns::<37, 3>(&mut rng);
        columns::<5, 1>(&mut rng);
        columns::<1024, 8>(&mut rng);
    }

    #[test]
    fn update_reports_non_finite() {
        for arch in [Arch::Scalar, best()] {
            let checked = |next: &mut [f64], phi: &[f64; 5], za: f64, rate: f64| {
                update(arch, Mode::Checked, next, &mut 0.0, phi, &[za], &[rate], 0.5)
            };
            let mut next = [1.0, 2.0, 3.0, 4.0, 5.0];
            let r = checked(&mut next, &[0.5, f64::NAN, 0.1, 0.2, 0.3], 1.0, 0.1);
            assert_eq!(r, UpdateResult::NonFinitePhi);
            assert_eq!(next, [1.0, 2.0, 3.0, 4.0, 5.0]);
            let mut next = [1.0, 2.0, 3.0, 4.0, f64::MAX];
            let r = checked(&mut next, &[0.5, 0.1, 0.1, 0.2, 1.0], -1e300, 1e10);
            assert_eq!(r, UpdateResult::NonFiniteWeight);
            let mut next = [1.0, 2.0, 3.0, 4.0, 5.0];
            let r = checked(&mut next, &[0.5, 0.1, 0.1, 0.2, 1.0], 1.0, 0.1);
            assert_eq!(r, UpdateResult::Done);
        }
    }
}
