//! Gaussian radial-basis-function network, eqs. (19)–(23), with the σ-modified weight law of
//! eq. (59).
//!
//! One hidden layer of `H` Gaussian units shared by the `OUT` outputs (paper-notes reading 5):
//! Φ_i(x) = exp(−‖x − c_i‖² / σ_i²) (eq. (22), no factor 2), output ω̂ᵀΦ(x) with a weight matrix
//! ω̂ ∈ ℝ^{H×OUT} whose column j is adapted by output j's error. Everything is fixed-size; with
//! `H = 128` (the paper's size) only operations that do not compute dimensions are used (see the
//! nalgebra limit of 127 in `architecture.md`).

use nalgebra::{RealField, SMatrix, SVector};

use crate::error::{Error, Gain, Input};
use crate::simd::{self, Mode, UpdateResult};

/// Prime bases of the Halton sequence used by [`RbfNetwork::spread`], one per input dimension.
pub(crate) const HALTON_PRIMES: [usize; 32] = [
    2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53, 59, 61, 67, 71, 73, 79, 83, 89, 97, 101, 103,
    107, 109, 113, 127, 131,
];

/// Largest input dimension `IN` supported by [`RbfNetwork::spread`].
pub const MAX_SPREAD_INPUTS: usize = HALTON_PRIMES.len();

/// Radical inverse of `index` in `base` (the Halton coordinate), in [0, 1).
pub(crate) fn radical_inverse(mut index: usize, base: usize) -> f64 {
    let b = base as f64;
    let mut f = 1.0 / b;
    let mut r = 0.0;
    while index > 0 {
        r += f * (index % base) as f64;
        index /= base;
        f /= b;
    }
    r
}

/// A Gaussian RBF network with `IN` inputs, `H` hidden units and `OUT` outputs, eqs. (21)–(23).
///
/// * centres c_i: column i of an `IN × H` matrix (input units);
/// * widths σ_i > 0: one per unit (input units);
/// * weights ω̂: `H × OUT`, start at zero (paper-notes reading 5), output units per unit Φ.
#[derive(Debug, Clone, Copy)]
pub struct RbfNetwork<T: RealField + Copy, const IN: usize, const H: usize, const OUT: usize> {
    centers: SMatrix<T, IN, H>,
    /// The centres transposed (column d = coordinate d of every unit), the layout the Φ loop
    /// vectorises over; kept equal to `centers` by every constructor and setter.
    centers_by_dim: SMatrix<T, H, IN>,
    widths: SVector<T, H>,
    weights: SMatrix<T, H, OUT>,
    /// An upper bound of max |ω̂_ij| (exact after every setter, an upper bound after an in-place
    /// update), so that the overflow check of [`RbfNetwork::update`] needs no pass over ω̂.
    weight_bound: T,
}

/// Equal centres, widths and weights (the cached bound of the weights is not compared).
impl<T: RealField + Copy, const IN: usize, const H: usize, const OUT: usize> PartialEq
    for RbfNetwork<T, IN, H, OUT>
{
    fn eq(&self, other: &Self) -> bool {
        self.centers == other.centers && self.widths == other.widths && self.weights == other.weights
    }
}

fn check_centers_widths<T: RealField + Copy, const IN: usize, const H: usize>(
    centers: &SMatrix<T, IN, H>,
    widths: &SVector<T, H>,
) -> Result<(), Error> {
    for (unit, c) in centers.column_iter().enumerate() {
        if !c.iter().all(|x| x.is_finite()) {
            return Err(Error::InvalidGain { gain: Gain::Center, joint: unit });
        }
    }
    match widths.iter().position(|w| !(w.is_finite() && *w > T::zero())) {
        Some(unit) => Err(Error::InvalidGain { gain: Gain::Width, joint: unit }),
        None => Ok(()),
    }
}

/// The centres transposed: entry (i, d) = coordinate d of centre i.
fn by_dim<T: RealField + Copy, const IN: usize, const H: usize>(
    centers: &SMatrix<T, IN, H>,
) -> SMatrix<T, H, IN> {
    SMatrix::from_fn(|i, d| centers.get((d, i)).copied().unwrap_or_else(T::zero))
}

impl<T: RealField + Copy, const IN: usize, const H: usize, const OUT: usize> RbfNetwork<T, IN, H, OUT> {
    /// A network with the given centres (column i = c_i of eq. (22)) and widths σ_i, weights zero.
    ///
    /// Errors with `InvalidGain { gain: Center, joint: i }` if a coordinate of c_i is not finite,
    /// and `InvalidGain { gain: Width, joint: i }` if σ_i is not finite and > 0.
    pub fn new(centers: SMatrix<T, IN, H>, widths: SVector<T, H>) -> Result<Self, Error> {
        check_centers_widths(&centers, &widths)?;
        Ok(Self {
            centers,
            centers_by_dim: by_dim(&centers),
            widths,
            weights: SMatrix::zeros(),
            weight_bound: T::zero(),
        })
    }

    /// The documented deterministic default layout over the box `[lower, upper]`.
    ///
    /// Centre i (i = 0 … H−1) is the Halton point of index i + 1 (index 0, the box corner, is
    /// skipped): coordinate d is the radical inverse of i + 1 in the d-th prime base
    /// (2, 3, 5, 7, 11, 13, 17, 19, …), scaled to `lower_d + h·(upper_d − lower_d)`. A Halton
    /// set covers the box evenly for any H (unlike a grid, which needs H = kᴵᴺ) and is the same
    /// on every machine. All widths are equal,
    ///
    /// σ = 2·(Π_d (upper_d − lower_d) / H)^(1/IN),
    ///
    /// i.e. twice the mean spacing of the centres, so that neighbouring units overlap
    /// (Φ of a neighbour at the mean spacing is e^(−1/4) ≈ 0.78) and Φ(x) never vanishes inside
    /// the box. The width is isotropic as in eq. (22): a dimension whose span is much smaller
    /// than σ contributes little to the basis (scale such inputs, or build the centres and
    /// widths yourself with [`RbfNetwork::new`]).
    ///
    /// Errors (`InvalidGain { gain: Center, joint: d }`) if `IN` or `H` is 0, `IN` exceeds
    /// [`MAX_SPREAD_INPUTS`] (`joint` = IN), or a bound d is not finite or `lower_d ≥ upper_d`.
    pub fn spread(lower: &SVector<T, IN>, upper: &SVector<T, IN>) -> Result<Self, Error> {
        if IN == 0 || H == 0 || IN > MAX_SPREAD_INPUTS {
            return Err(Error::InvalidGain { gain: Gain::Center, joint: IN });
        }
        let mut log_volume = T::zero();
        for (d, (lo, hi)) in lower.iter().zip(upper.iter()).enumerate() {
            if !(lo.is_finite() && hi.is_finite() && *lo < *hi) {
                return Err(Error::InvalidGain { gain: Gain::Center, joint: d });
            }
            log_volume += (*hi - *lo).ln();
        }
        let h: T = nalgebra::convert(H as f64);
        let n_in: T = nalgebra::convert(IN as f64);
        let two: T = nalgebra::convert(2.0);
        let width = two * ((log_volume - h.ln()) / n_in).exp();
        let centers = SMatrix::<T, IN, H>::from_fn(|d, unit| {
            let base = HALTON_PRIMES.get(d).copied().unwrap_or(2);
            let u: T = nalgebra::convert(radical_inverse(unit + 1, base));
            let lo = lower.get(d).copied().unwrap_or_else(T::zero);
            let hi = upper.get(d).copied().unwrap_or_else(T::zero);
            lo + u * (hi - lo)
        });
        Self::new(centers, SVector::repeat(width))
    }

    /// ΦᵀΦ = Σ_i Φ_i(x)² at `x`, dimensionless (0 – H): the loop gain of the weight law,
    /// eq. (59), per unit of Ξ α ([`crate::RbfnnDobLoop`]).
    pub fn energy(&self, x: &SVector<T, IN>) -> T {
        let phi = self.phi(x);
        phi.dot(&phi)
    }

    /// Hidden-layer output Φ(x) of eq. (22): Φ_i = exp(−‖x − c_i‖² / σ_i²), each in (0, 1].
    ///
    /// A non-finite `x` gives a non-finite Φ; callers validate their inputs.
    pub fn phi(&self, x: &SVector<T, IN>) -> SVector<T, H> {
        let mut phi = SVector::<T, H>::zeros();
        self.phi_into(x, &mut phi);
        phi
    }

    /// [`Self::phi`] written into `phi` (every entry): no copy of the result on return.
    pub fn phi_into(&self, x: &SVector<T, IN>, phi: &mut SVector<T, H>) {
        // The transposed centres, on the widest vector unit the processor has (crate::simd;
        // within rounding of the scalar path).
        let ([x], [w], [p]) = (&x.data.0, &self.widths.data.0, &mut phi.data.0);
        simd::phi(simd::best(), self.centers_by_dim.as_slice(), w, x, p);
    }

    /// Network output ω̂ᵀΦ, eq. (23) up to the sign convention H ≈ −ω*ᵀΦ.
    pub fn output(&self, phi: &SVector<T, H>) -> SVector<T, OUT> {
        let mut out = SVector::<T, OUT>::zeros();
        let ([p], [o]) = (&phi.data.0, &mut out.data.0);
        simd::output(simd::best(), &self.weights.data.0, p, o);
        out
    }

    /// One forward-Euler step of the σ-modified weight law, eq. (59):
    ///
    /// ω̂_j ← ω̂_j + dt·(−Ξ_j [Φ α_jj z_j + σ ω̂_j]) for every output j (column j of ω̂),
    ///
    /// with `z_alpha` = α∘z (the vector of α_jj z_j), `xi` the adaptation rates Ξ_j (Ξ_j = ξ_j I),
    /// `sigma` the σ-modification (≥ 0) and `dt` the step, s. Stable when dt·Ξ_j·σ < 2.
    ///
    /// Errors, leaving the weights unchanged, if `dt` is not finite and > 0
    /// ([`Error::InvalidTimeStep`]), `phi` or `z_alpha` is not finite (`NonFinite { input:
    /// Signal }`), `sigma` or a `xi` is negative or not finite (`InvalidGain`), or the new weights would not be finite
    /// ([`Error::NonFiniteOutput`]).
    pub fn update(
        &mut self,
        phi: &SVector<T, H>,
        z_alpha: &SVector<T, OUT>,
        xi: &SVector<T, OUT>,
        sigma: T,
        dt: T,
    ) -> Result<(), Error> {
        if !(dt.is_finite() && dt > T::zero()) {
            return Err(Error::InvalidTimeStep);
        }
        if !(sigma.is_finite() && sigma >= T::zero()) {
            return Err(Error::InvalidGain { gain: Gain::SigmaModification, joint: 0 });
        }
        if let Some(joint) = xi.iter().position(|x| !(x.is_finite() && *x >= T::zero())) {
            return Err(Error::InvalidGain { gain: Gain::AdaptationRate, joint });
        }
        if let Some(index) = z_alpha.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite { input: Input::Signal, index });
        }
        let rates = xi * dt;
        let [p] = &phi.data.0;
        let arch = simd::best();
        let (z_alpha, rates) = (z_alpha.as_slice(), rates.as_slice());
        // In place when no weight can overflow (every step of a sane run): no copy of ω̂.
        let weights = self.weights.as_mut_slice();
        let done =
            simd::update(arch, Mode::InPlace, weights, &mut self.weight_bound, p, z_alpha, rates, sigma);
        if done == UpdateResult::Done {
            return Ok(());
        }
        // Else into a copy, kept only if every new weight is finite.
        let mut next = self.weights;
        let mut bound = self.weight_bound;
        match simd::update(arch, Mode::Checked, next.as_mut_slice(), &mut bound, p, z_alpha, rates, sigma) {
            UpdateResult::Done => {
                self.weights = next;
                self.weight_bound = bound;
                Ok(())
            }
            UpdateResult::NonFinitePhi => {
                let index = phi.as_slice().iter().position(|x| !x.is_finite()).unwrap_or(0);
                Err(Error::NonFinite { input: Input::Signal, index })
            }
            UpdateResult::NonFiniteWeight | UpdateResult::MightOverflow => Err(Error::NonFiniteOutput),
        }
    }

    /// The weight matrix ω̂ (H × OUT), column j feeding output j.
    pub fn weights(&self) -> &SMatrix<T, H, OUT> {
        &self.weights
    }

    /// Replaces the weights (e.g. a warm start). Errors with [`Error::NonFiniteOutput`] if one is
    /// not finite; the weights are then unchanged.
    pub fn set_weights(&mut self, weights: SMatrix<T, H, OUT>) -> Result<(), Error> {
        if weights.iter().all(|w| w.is_finite()) {
            self.weights = weights;
            self.weight_bound = simd::weight_bound(simd::best(), self.weights.as_slice());
            Ok(())
        } else {
            Err(Error::NonFiniteOutput)
        }
    }

    /// The centres c_i, one column per unit (input units).
    pub fn centers(&self) -> &SMatrix<T, IN, H> {
        &self.centers
    }

    /// The widths σ_i (input units).
    pub fn widths(&self) -> &SVector<T, H> {
        &self.widths
    }

    /// Replaces centres and widths, validated as in [`RbfNetwork::new`]; the weights are kept
    /// (call [`RbfNetwork::reset`] to clear them). On error nothing changes.
    pub fn set_centers_widths(
        &mut self,
        centers: SMatrix<T, IN, H>,
        widths: SVector<T, H>,
    ) -> Result<(), Error> {
        check_centers_widths(&centers, &widths)?;
        self.centers_by_dim = by_dim(&centers);
        self.centers = centers;
        self.widths = widths;
        Ok(())
    }

    /// Sets every weight to zero (the initial state).
    pub fn reset(&mut self) {
        self.weights = SMatrix::zeros();
        self.weight_bound = T::zero();
    }

    /// Frobenius norm ‖ω̂‖_F, the weight term logged by a stability monitor (eq. (60)).
    pub fn weight_norm(&self) -> T {
        simd::sum_of_squares(simd::best(), &self.weights.data.0).sqrt()
    }

    /// Bounded adaptation: projects every weight column ω̂_j onto the ball ‖ω̂_j‖₂ ≤ `bound_j`
    /// (scaling it down when it is outside), besides the σ-modification of eq. (59). A
    /// non-finite or negative bound leaves that column unchanged. Returns the number of columns
    /// that were projected (0 when the bound is not reached).
    ///
    /// Since every Φ_i ∈ (0, 1], the output of joint j is then bounded by |ω̂_jᵀΦ| ≤ bound_j·‖Φ‖.
    pub fn project_columns(&mut self, bound: &SVector<T, OUT>) -> usize {
        let mut hits = 0;
        for (mut col, &b) in self.weights.column_iter_mut().zip(bound.iter()) {
            if !(b.is_finite() && b >= T::zero()) {
                continue;
            }
            let norm = col.iter().fold(T::zero(), |acc, &w| acc + w * w).sqrt();
            if norm > b {
                // scale < 1, so no |ω̂_ij| grows and `weight_bound` still holds.
                let scale = b / norm;
                col.iter_mut().for_each(|w| *w *= scale);
                hits += 1;
            }
        }
        hits
    }
}
