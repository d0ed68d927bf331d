//! Discrete-time stability margins of a controller's gains **through the hardware**: the
//! encoder and actuator delays, the velocity estimator's dynamics, the current loop and the
//! joint's viscous damping, with the torque ripple that encoder quantisation and noise cause.
//!
//! [`crate::stability_margins`] models the loop as the controller seeing the exact state and
//! its torque acting at once. On a device the controller sees q̃ = q delayed by the bus, a q̂̇
//! estimated from q̃, and its torque reaches the joint one bus cycle later through a current
//! loop: phase lag that moves the sampled loop's limit well below 2 / b. Gains the ideal model
//! calls stable with margin 2 then diverge (`docs/own-arm.md`, "Margins through the hardware").
//!
//! # The loop model
//!
//! Each joint j at each of the [`crate::FIT_POSTURES`] postures is one sampled loop, per unit
//! of inertia m (every gain below is a rate):
//!
//! * plant: q̈ = u − c q̇ under zero-order hold (exact discretisation), c = the joint's viscous
//!   friction / m (Coulomb friction only helps a small-signal loop and is left out);
//! * actuator: u_applied = A(z) z^(−d) u, d the actuator plus the sensor delay (samples; in a
//!   single loop the two add), A the current loop of [`crate::Actuator`] (first-order lag
//!   ε = e^(−ω dt), delivered as its mean over the period: A(z) = ((1 − φ) z + φ(1 − ε) −
//!   ε(1 − φ)) / (z − ε), φ = (1 − ε) / (ω dt); A = 1 without a current loop);
//! * estimator: q̂̇ = E(z) q̃, the z-transfer function of the one exo-core runs
//!   ([`crate::BackwardDifference`]: (z − 1) / (dt z); [`crate::LowPassDifference`]:
//!   a (z − 1) / (dt (z − 1 + a)), a = 1 − e^(−2π f_c dt); [`crate::AlphaBeta`]:
//!   (β/dt) z (z − 1) / ((z − 1 + β)(z − 1 + α) + β(1 − α)), θ = e^(−2π f_b dt), α = 1 − θ²,
//!   β = (1 − θ)²); the exact sampled q̇ when the hardware has no estimator. [`crate::Levant`]
//!   is nonlinear: it is modelled as the backward difference it reduces to while tracking, an
//!   approximation the confirmation runs of `exo.assess` check;
//! * controller: u = −(κ q̃ + κ_i I(z) q̃ + β q̂̇), I(z) = dt / (z − 1) (the integral advances
//!   after the torque is computed, [`crate::Pid`]), with β, κ, κ_i from [`LoopGains`]:
//!   β = K_v / m + the model's rate, κ = K_x / m + the model's stiffness, κ_i likewise.
//!
//! * the network (the RBFNN-DOB's weights, eq. (59), [`LoopGains::network`],
//!   [`crate::RbfnnDobLoop`]): ω̂ᵀΦ answers the errors through the leaky integrator
//!   −(g_x q̃ + g_v q̂̇) dt / (z − 1 + ℓ dt), rates κ_n = g_x / m and β_n = g_v / m. The
//!   observer's D̂ (eq. (53)) is left out: it is the classic first-order disturbance observer
//!   at rate K / M_k, far below the feedback's bandwidth in the fitted gains (modelled as an
//!   integral of the rest of the feedback, it called loops unstable at every gain — the
//!   7-joint slow arm's base — whose runs complete: not understood yet, docs/own-arm.md).
//!
//! The characteristic polynomial z^d A_d C_d P_d + A_n (feedback numerators) is tested with the
//! Schur–Cohn reduction ([`super::poly::Poly::is_schur_stable`]). Two inertias are used at each
//! posture, and the smaller margin kept: m_v = dt K_v / b_j, the inertia that gives the joint's
//! share b_j of the fastest coupled velocity mode of [`crate::stability_margins`] (so coupling
//! is charged as there), and M_jj (the inertia of the integral loop there).
//!
//! # The margin
//!
//! A joint's margin is the smallest over the postures of four factors, each the largest
//! multiple of a set of gains that keeps every root inside the unit circle (limit over actual,
//! as in [`crate::stability_margins`]): **all** its feedback gains together (the velocity loop:
//! 2 / b_j with ideal hardware), its **stiffness** κ alone (2 K_v / (dt K_x) with ideal
//! hardware), its **integral** κ_i alone (the Routh–Hurwitz K_d K_p / (m K_i) of the PID in
//! the limit dt → 0) and the adaptive **network**'s loop alone (the RBFNN-DOB's weights,
//! [`LoopGains::network`], [`crate::RbfnnDobLoop`]: the first three leave it out, it is taken
//! with the feedback in place). With [`LoopHardware::ideal`] and no
//! friction the first three reproduce the analytic margins where the analytic model has the
//! same loop (tested); the search assumes the stable gains form one interval from 0, which
//! they do for these loops. Capped at [`STABILITY_MARGIN_CAP`].
//!
//! # Torque ripple from the encoder
//!
//! Quantisation Δ (uniform, variance Δ²/12) and noise σ on q̃ pass through the loop to the
//! torque: [`HardwareMargins::torque_ripple`] is its RMS, m_v σ_n √(Σ h_k²), h the impulse
//! response from q̃ to u over [`RIPPLE_STEPS`] samples, at each joint's worst posture. A ripple
//! that is a large share of the effort limit saturates the drive and breaks the linear model.

use nalgebra::{RealField, SVector};

use super::poly::{impulse_energy, Poly};
use super::stability::{inertia_sweep, velocity_loop, velocity_matrix, LoopGains, STABILITY_MARGIN_CAP};
use crate::error::{check_time_step, Error, HardwareParam};
use crate::hardware::{Estimator, Hardware, MAX_DELAY_SAMPLES};
use crate::model::Chain;

/// Samples of the impulse response summed for the torque ripple (4 s at 1 kHz): far longer
/// than a loop with margin ≥ 1 takes to decay.
pub const RIPPLE_STEPS: usize = 4096;

/// Bisection steps of a margin, geometric in a factor-2 bracket: relative resolution
/// 2^(2^(−12)) − 1 ≈ 1.7e-4.
const BISECTION_STEPS: usize = 12;

/// The velocity estimator of a [`LoopHardware`] (the parameters of exo-core's
/// [`crate::Estimator`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoopEstimator<T> {
    /// The controller gets the exact sampled q̇.
    Exact,
    /// [`crate::BackwardDifference`].
    BackwardDifference,
    /// [`crate::LowPassDifference`] of cutoff `0`, Hz.
    LowPass(T),
    /// [`crate::AlphaBeta`] of bandwidth `0`, Hz.
    AlphaBeta(T),
    /// [`crate::Levant`] of Lipschitz constant `0`, rad/s² (modelled as the backward
    /// difference, module docs).
    Levant(T),
}

/// What the loop model needs of a device's hardware (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopHardware<T> {
    /// Encoder delay, samples (0 – [`MAX_DELAY_SAMPLES`]).
    pub sensor_delay: usize,
    /// Actuator (bus and drive) delay, samples (0 – [`MAX_DELAY_SAMPLES`]).
    pub actuator_delay: usize,
    /// The velocity estimator.
    pub estimator: LoopEstimator<T>,
    /// Current-loop bandwidth, Hz (`None`: infinite); 0.5 – 4 kHz for servo drives.
    pub current_loop_hz: Option<T>,
    /// Encoder resolution Δ, rad per count (0: continuous).
    pub resolution: T,
    /// Encoder noise σ, rad.
    pub noise: T,
}

impl<T: RealField + Copy> LoopHardware<T> {
    /// The exact state and the torque at once: the model of [`crate::stability_margins`].
    pub fn ideal() -> Self {
        Self {
            sensor_delay: 0,
            actuator_delay: 0,
            estimator: LoopEstimator::Exact,
            current_loop_hz: None,
            resolution: T::zero(),
            noise: T::zero(),
        }
    }

    /// The loop model of exo-core's hardware `h`.
    pub fn of<const N: usize>(h: &Hardware<T, N>) -> Self {
        let estimator = match &h.estimator {
            None => LoopEstimator::Exact,
            Some(Estimator::BackwardDifference(_)) => LoopEstimator::BackwardDifference,
            Some(Estimator::LowPass(e)) => LoopEstimator::LowPass(e.cutoff()),
            Some(Estimator::AlphaBeta(e)) => LoopEstimator::AlphaBeta(e.bandwidth()),
            Some(Estimator::Levant(e)) => LoopEstimator::Levant(e.lipschitz()),
        };
        Self {
            sensor_delay: h.encoder.delay(),
            actuator_delay: h.actuator.delay(),
            estimator,
            current_loop_hz: h.actuator.bandwidth(),
            resolution: h.encoder.resolution(),
            noise: h.encoder.noise(),
        }
    }

    /// Whether the loop is the ideal one (no delay, the exact q̇, no current loop): its margins
    /// are then those of [`crate::stability_margins`].
    pub fn is_ideal(&self) -> bool {
        self.sensor_delay == 0
            && self.actuator_delay == 0
            && self.estimator == LoopEstimator::Exact
            && self.current_loop_hz.is_none()
    }

    /// σ_n of q̃, rad: √(σ² + Δ²/12).
    pub fn measurement_noise(&self) -> T {
        let twelve: T = nalgebra::convert(12.0);
        (self.noise * self.noise + self.resolution * self.resolution / twelve).sqrt()
    }

    fn check(&self) -> Result<(), Error> {
        let bad = |param| Err(Error::InvalidHardware { param });
        if self.sensor_delay > MAX_DELAY_SAMPLES || self.actuator_delay > MAX_DELAY_SAMPLES {
            return bad(HardwareParam::Delay);
        }
        let positive = |x: T| x.is_finite() && x > T::zero();
        match self.estimator {
            LoopEstimator::LowPass(f) | LoopEstimator::AlphaBeta(f) if !positive(f) => {
                return bad(HardwareParam::EstimatorBandwidth)
            }
            LoopEstimator::Levant(l) if !positive(l) => return bad(HardwareParam::Lipschitz),
            _ => {}
        }
        if self.current_loop_hz.is_some_and(|f| !positive(f)) {
            return bad(HardwareParam::CurrentLoopBandwidth);
        }
        if !(self.resolution.is_finite() && self.resolution >= T::zero()) {
            return bad(HardwareParam::EncoderResolution);
        }
        if !(self.noise.is_finite() && self.noise >= T::zero()) {
            return bad(HardwareParam::PositionNoise);
        }
        Ok(())
    }
}

/// The margins of [`hardware_margins`], per joint (dimensionless, limit over actual; < 1 is
/// past the limit) and the torque ripple, N·m RMS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HardwareMargins<T: RealField + Copy, const N: usize> {
    /// The joint's margin: the smallest of the three below.
    pub margins: SVector<T, N>,
    /// All the joint's feedback gains scaled together (the velocity loop).
    pub velocity: SVector<T, N>,
    /// The stiffness alone (position feedback against damping).
    pub stiffness: SVector<T, N>,
    /// The integral gain alone (the PID's and computed torque's ∫e).
    pub integral: SVector<T, N>,
    /// The adaptive network's loop alone (the RBFNN-DOB's weights, eq. (59)).
    pub network: SVector<T, N>,
    /// The coupled velocity mode of the whole arm through the hardware (2 / λ_max with ideal
    /// hardware, [`crate::coupled_margin`]).
    pub coupled: T,
    /// RMS torque ripple from encoder quantisation and noise at the joint's worst posture,
    /// N·m (infinite where the loop is unstable).
    pub torque_ripple: SVector<T, N>,
}

/// The polynomials of one joint's loop at one posture.
struct JointLoop<T> {
    /// z^d A_d C_d P_d.
    base: Poly<T>,
    /// Feedback numerators: position, integral, velocity, the network's (each times A_n and
    /// the plant).
    position: Poly<T>,
    integral: Poly<T>,
    velocity: Poly<T>,
    network: Poly<T>,
    /// The controller's numerator on the measured position (noise path), and z^d A_d P_d.
    noise_num: Poly<T>,
    noise_base: Poly<T>,
}

/// The rates of one joint's loop (module docs): β (1/s), κ (1/s²), κ_i (1/s³), the network's
/// leaky integral on position κ_n (1/s³) and velocity β_n (1/s²) with its leak ℓ (1/s), the
/// damping c (1/s).
#[derive(Debug, Clone, Copy)]
struct Rates<T> {
    beta: T,
    kappa: T,
    kappa_i: T,
    kappa_n: T,
    beta_n: T,
    leak: T,
    damping: T,
}

impl<T: RealField + Copy> Rates<T> {
    /// A velocity feedback β alone.
    fn velocity(beta: T) -> Self {
        let z = T::zero();
        Self { beta, kappa: z, kappa_i: z, kappa_n: z, beta_n: z, leak: z, damping: z }
    }
}

fn lin<T: RealField + Copy>(c0: T, c1: T) -> Poly<T> {
    Poly::from_ascending(&[c0, c1])
}

fn product<T: RealField + Copy>(parts: &[&Poly<T>]) -> Result<Poly<T>, Error> {
    let mut p = Poly::constant(T::one());
    for q in parts {
        p = p.mul(q).ok_or(Error::InvalidHardware { param: HardwareParam::Delay })?;
    }
    Ok(p)
}

impl<T: RealField + Copy> JointLoop<T> {
    fn new(hw: &LoopHardware<T>, r: &Rates<T>, dt: T) -> Result<Self, Error> {
        let one = T::one();
        let two: T = nalgebra::convert(2.0);
        // Plant q̈ = u − c q̇, ZOH: r_v = (1 − e^{−x})/c, h = (dt − r_v)/c, x = c dt.
        let x = r.damping * dt;
        let (rv, h, ec) = if x.abs() < nalgebra::convert(1e-4) {
            let six: T = nalgebra::convert(6.0);
            let tf: T = nalgebra::convert(24.0);
            (dt * (one - x / two + x * x / six), dt * dt * (one / two - x / six + x * x / tf), (-x).exp())
        } else {
            let ec = (-x).exp();
            let rv = (one - ec) / r.damping;
            (rv, (dt - rv) / r.damping, ec)
        };
        let p_den = lin(-one, one).mul(&lin(-ec, one)).unwrap_or_else(Poly::zero);
        let pq = lin(rv * rv - h * ec, h);
        let pv = lin(-rv, rv);
        // Actuator: current loop.
        let (a_num, a_den) = match hw.current_loop_hz {
            Some(f) => {
                let w = T::two_pi() * f * dt;
                let eps = (-w).exp();
                let phi = (one - eps) / w;
                (lin(phi * (one - eps) - eps * (one - phi), one - phi), lin(-eps, one))
            }
            None => (Poly::constant(one), Poly::constant(one)),
        };
        let delay = Poly::monomial(hw.sensor_delay + hw.actuator_delay);
        // Estimator q̃ → q̂̇ (None: the exact q̇, through the plant's velocity output).
        let estimator = match hw.estimator {
            LoopEstimator::Exact => None,
            LoopEstimator::BackwardDifference | LoopEstimator::Levant(_) => {
                Some((lin(-one / dt, one / dt), Poly::monomial(1)))
            }
            LoopEstimator::LowPass(f) => {
                let a = one - (-T::two_pi() * f * dt).exp();
                Some((lin(-a / dt, a / dt), lin(a - one, one)))
            }
            LoopEstimator::AlphaBeta(f) => {
                let th = (-T::two_pi() * f * dt).exp();
                let (al, be) = (one - th * th, (one - th) * (one - th));
                let num = Poly::from_ascending(&[T::zero(), -be / dt, be / dt]);
                let den = lin(be - one, one).mul(&lin(al - one, one)).unwrap_or_else(Poly::zero);
                Some((num, den.add(&Poly::constant(be * (one - al)))))
            }
        };
        let zero = T::zero();
        let with_integral = r.kappa_i != zero;
        let with_network = r.kappa_n != zero || r.beta_n != zero;
        let integ_den = if with_integral { lin(-one, one) } else { Poly::constant(one) };
        let net_den = if with_network { lin(r.leak * dt - one, one) } else { Poly::constant(one) };
        let (e_num, e_den) = estimator.unwrap_or((Poly::zero(), Poly::constant(one)));
        // The controller over the common denominator (z − 1)(z − 1 + ℓ dt) E_d: each term as
        // (measured-path numerator, plant-path numerator). The plant path is the term's
        // numerator times A_n and the plant's position output, or for the exact q̇ (no
        // estimator) its velocity output.
        let velocity_term = |gain: T, rest: &[&Poly<T>]| -> Result<(Poly<T>, Poly<T>), Error> {
            let rest = product(rest)?;
            if estimator.is_some() {
                let meas = product(&[&Poly::constant(gain), &e_num, &rest])?;
                Ok((product(&[&a_num, &pq, &meas])?, meas))
            } else {
                Ok((product(&[&a_num, &pv, &Poly::constant(gain), &rest])?, Poly::zero()))
            }
        };
        let position_term = |gain: T, rest: &[&Poly<T>]| -> Result<(Poly<T>, Poly<T>), Error> {
            let meas = product(&[&Poly::constant(gain), &e_den, &product(rest)?])?;
            Ok((product(&[&a_num, &pq, &meas])?, meas))
        };
        let c_den = product(&[&integ_den, &net_den, &e_den])?;
        let (pos_plant, pos_meas) = position_term(r.kappa, &[&integ_den, &net_den])?;
        let (vel_plant, vel_meas) = velocity_term(r.beta, &[&integ_den, &net_den])?;
        let (int_plant, int_meas) = if with_integral {
            position_term(r.kappa_i * dt, &[&net_den])?
        } else {
            (Poly::zero(), Poly::zero())
        };
        let (net_plant, net_meas) = if with_network {
            let (a, b) = position_term(r.kappa_n * dt, &[&integ_den])?;
            let (c, d) = velocity_term(r.beta_n * dt, &[&integ_den])?;
            (a.add(&c), b.add(&d))
        } else {
            (Poly::zero(), Poly::zero())
        };
        let base = product(&[&delay, &a_den, &c_den, &p_den])?;
        let noise_num = pos_meas.add(&int_meas).add(&vel_meas).add(&net_meas);
        let noise_base = product(&[&delay, &a_den, &p_den])?;
        if r.kappa == zero && !with_integral && !with_network {
            // Velocity feedback alone leaves the position free: the root z = 1 of the plant
            // stays, shared by every term. The loop's stability is that of the rest.
            return Ok(Self {
                base: base.deflate_at_one(),
                position: Poly::zero(),
                integral: Poly::zero(),
                network: Poly::zero(),
                velocity: vel_plant.deflate_at_one(),
                noise_num: noise_num.deflate_at_one(),
                noise_base,
            });
        }
        Ok(Self {
            base,
            position: pos_plant,
            integral: int_plant,
            network: net_plant,
            velocity: vel_plant,
            noise_num,
            noise_base,
        })
    }

    fn characteristic(&self) -> Poly<T> {
        self.base.add(&self.position).add(&self.integral).add(&self.velocity).add(&self.network)
    }
}

/// The largest g ≤ `cap` with `fixed` + g·`scaled` Schur stable for every gain in (0, g]
/// (module docs: the stable gains form one interval from 0); 0 when even a small g is not
/// stable, `cap` when `scaled` is zero or every g is.
fn largest_stable_gain<T: RealField + Copy>(fixed: &Poly<T>, scaled: &Poly<T>, cap: T) -> T {
    if scaled.degree() == 0 && scaled.coefficient(0) == T::zero() {
        return cap;
    }
    let stable = |g: T| fixed.add(&scaled.scale(g)).is_schur_stable();
    let two: T = nalgebra::convert(2.0);
    let tiny: T = nalgebra::convert(1e-6);
    let (mut lo, mut hi);
    if stable(T::one()) {
        lo = T::one();
        loop {
            let next = lo * two;
            if next > cap {
                if stable(cap) {
                    return cap;
                }
                hi = cap;
                break;
            }
            if !stable(next) {
                hi = next;
                break;
            }
            lo = next;
        }
    } else {
        hi = T::one();
        loop {
            let next = hi / two;
            if next < tiny {
                return T::zero();
            }
            if stable(next) {
                lo = next;
                break;
            }
            hi = next;
        }
    }
    for _ in 0..BISECTION_STEPS {
        let mid = (lo * hi).sqrt();
        if stable(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// (velocity, stiffness, integral, network) margins of one joint loop. The first three leave
/// the network out (its loop is a separate question: a fast network would otherwise make every
/// factor 0, and the fit would lower the feedback it needs); the network's factor is taken
/// with the feedback at g₀. The stiffness, integral and network factors are taken with the
/// other gains at g₀ = min(1, velocity / 2): a loop that is past its
/// velocity limit is first slowed down to where the question has an answer (with ideal
/// hardware the stiffness factor 2 K_v / (dt K_x) does not depend on g₀).
fn loop_margins<T: RealField + Copy>(l: &JointLoop<T>, cap: T) -> [T; 4] {
    let all = l.position.add(&l.integral).add(&l.velocity);
    let velocity = largest_stable_gain(&l.base, &all, cap);
    let half: T = nalgebra::convert(0.5);
    let g0 = (velocity * half).min(T::one());
    if g0 <= T::zero() {
        return [velocity, T::zero(), T::zero(), T::zero()];
    }
    let (pos, int, vel) = (l.position.scale(g0), l.integral.scale(g0), l.velocity.scale(g0));
    let stiffness = largest_stable_gain(&l.base.add(&int).add(&vel), &pos, cap);
    let integral = largest_stable_gain(&l.base.add(&pos).add(&vel), &int, cap);
    let network = largest_stable_gain(&l.base.add(&pos).add(&vel).add(&int), &l.network, cap);
    [velocity, stiffness, integral, network]
}

fn at<T: RealField + Copy, const N: usize>(v: &SVector<T, N>, i: usize) -> T {
    v.get(i).copied().unwrap_or_else(T::zero)
}

/// The rates of joint `j` at inertia `m` (kg·m²) with velocity rate `beta` (1/s).
fn rates_at<T, const N: usize, G>(gains: &G, chain: &Chain<T, N>, j: usize, m: T, beta: T) -> Rates<T>
where
    T: RealField + Copy,
    G: LoopGains<T, N> + ?Sized,
{
    let viscous = chain.joints().get(j).map_or(T::zero(), |jt| jt.friction.viscous);
    let (g_x, g_v, leak) = gains.network(j);
    Rates {
        beta,
        kappa: gains.stiffness(j) / m + gains.model_stiffness(j),
        kappa_i: gains.integral(j) / m + gains.model_integral(j),
        kappa_n: g_x.max(T::zero()) / m,
        beta_n: g_v.max(T::zero()) / m,
        leak: leak.max(T::zero()),
        damping: viscous / m,
    }
}

/// Each joint's discrete-time stability margin for `gains` on `chain` at control period `dt`
/// (s) through the hardware `hw`, the coupled mode's, and the torque ripple (module docs).
///
/// Errors as [`crate::stability_margins`], and `InvalidHardware` for a delay beyond
/// [`MAX_DELAY_SAMPLES`] or a non-positive estimator or current-loop bandwidth.
pub fn hardware_margins<T, const N: usize, G>(
    gains: &G,
    chain: &Chain<T, N>,
    dt: T,
    hw: &LoopHardware<T>,
) -> Result<HardwareMargins<T, N>, Error>
where
    T: RealField + Copy,
    G: LoopGains<T, N> + ?Sized,
{
    gains.check()?;
    check_time_step(dt)?;
    hw.check()?;
    let cap: T = nalgebra::convert(STABILITY_MARGIN_CAP);
    let mut out: HardwareMargins<T, N> = HardwareMargins {
        margins: SVector::repeat(cap),
        velocity: SVector::repeat(cap),
        stiffness: SVector::repeat(cap),
        integral: SVector::repeat(cap),
        network: SVector::repeat(cap),
        coupled: cap,
        torque_ripple: SVector::zeros(),
    };
    // Per joint: the worst margin's rates and inertia, for the ripple.
    let mut worst: [Option<(Rates<T>, T)>; N] = [None; N];
    let mut failure: Result<(), Error> = Ok(());
    inertia_sweep(chain, |p| {
        if failure.is_err() {
            return;
        }
        let s = velocity_matrix(gains, p, dt);
        let (b, lambda) = velocity_loop(gains, &s, dt);
        for j in 0..N {
            let m_diag = at(&p.diag, j);
            let kv = gains.plant_damping(j, m_diag).max(T::zero());
            let rate = gains.model_rate(j);
            let bj = at(&b, j);
            // m_v: the inertia whose own loop has the joint's share b_j of the fastest mode.
            let plant_b = bj - dt * rate;
            let m_v = if kv > T::zero() && plant_b > T::zero() { dt * kv / plant_b } else { at(&p.eff, j) };
            // The velocity loop at m_v, the stiffness at M_eff (the joint's own loop, the
            // others free, as the analytic position condition), the integral at M_jj.
            let m_eff = at(&p.eff, j);
            let loops = [
                (m_v, bj / dt),
                (m_eff, kv / m_eff + rate),
                (m_diag, gains.plant_damping(j, m_diag).max(T::zero()) / m_diag + rate),
            ];
            // The stiffness and integral loops are only built where those gains exist.
            let needed = [true, rates_at(gains, chain, j, m_eff, T::zero()).kappa != T::zero(), {
                let r = rates_at(gains, chain, j, m_diag, loops[2].1);
                r.kappa_i != T::zero() || r.kappa_n != T::zero() || r.beta_n != T::zero()
            }];
            let mut found = [[cap; 4]; 3];
            for ((slot, (m, beta)), need) in found.iter_mut().zip(loops).zip(needed) {
                if !need {
                    continue;
                }
                let r = rates_at(gains, chain, j, m, beta);
                match JointLoop::new(hw, &r, dt) {
                    Ok(l) => *slot = loop_margins(&l, cap),
                    Err(e) => {
                        failure = Err(e);
                        return;
                    }
                }
            }
            let (v, k, i, n) = (found[0][0], found[1][1], found[2][2], found[2][3]);
            let m_all = v.min(k).min(i).min(n);
            if let Some(x) = out.velocity.get_mut(j) {
                *x = x.min(v);
            }
            if let Some(x) = out.stiffness.get_mut(j) {
                *x = x.min(k);
            }
            if let Some(x) = out.integral.get_mut(j) {
                *x = x.min(i);
            }
            if let Some(x) = out.network.get_mut(j) {
                *x = x.min(n);
            }
            if let Some(x) = out.margins.get_mut(j) {
                if m_all < *x || worst.get(j).is_some_and(|w| w.is_none()) {
                    *x = x.min(m_all);
                    if let Some(w) = worst.get_mut(j) {
                        *w = Some((rates_at(gains, chain, j, m_v, bj / dt), m_v));
                    }
                }
            }
        }
        // The coupled velocity mode through the hardware: a loop of rate λ_max / dt (plus the
        // model's rates, as in [`crate::coupled_margin`], charged at their largest).
        let model = (0..N).fold(T::zero(), |m, j| m.max(gains.model_rate(j)));
        let mode = Rates::velocity(lambda / dt + model);
        match JointLoop::new(hw, &mode, dt) {
            Ok(l) => {
                let v = largest_stable_gain(&l.base, &l.velocity, cap);
                out.coupled = out.coupled.min(v);
            }
            Err(e) => failure = Err(e),
        }
    })?;
    failure?;
    let sigma = hw.measurement_noise();
    for (j, w) in worst.iter().enumerate() {
        let Some((r, m)) = w else { continue };
        let l = JointLoop::new(hw, r, dt)?;
        let infinite = T::one() / T::zero();
        let ripple = if at(&out.margins, j) <= T::one() {
            infinite
        } else if sigma == T::zero() {
            T::zero()
        } else {
            let num = l.noise_num.mul(&l.noise_base).unwrap_or_else(Poly::zero);
            impulse_energy(&num, &l.characteristic(), RIPPLE_STEPS)
                .map_or(infinite, |e| *m * sigma * e.sqrt())
        };
        if let Some(x) = out.torque_ripple.get_mut(j) {
            *x = ripple;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::stability::stability_margins;
    use crate::{exoskeleton_arm, ComputedTorqueGains, PidGains, RbfnnDobGains};

    fn frictionless() -> Chain<f64, 4> {
        let arm = exoskeleton_arm::<f64>(1.75, 75.0).unwrap();
        let mut joints = *arm.joints();
        for j in joints.iter_mut() {
            j.friction.viscous = 0.0;
        }
        Chain::new(joints, arm.gravity_vector()).unwrap()
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs())
    }

    /// With ideal hardware and no friction the loop model gives the analytic margins of
    /// `stability_margins` (the velocity loop 2 / b_j and the stiffness 2 K_v / (dt K_x)
    /// exactly; the PID's integral loop, continuous-time there, at most as large and within 25 %; computed torque's
    /// integral loop, which the analytic model leaves out, at least near the Routh–Hurwitz 9 of (s + ω)³ without damping).
    #[test]
    fn ideal_hardware_reproduces_the_analytic_margins() {
        let arm = frictionless();
        let hw = LoopHardware::ideal();
        for dt in [1e-3, 5e-4] {
            let rbf = RbfnnDobGains::<f64, 4>::paper();
            let got = hardware_margins(&rbf, &arm, dt, &hw).unwrap();
            let want = stability_margins(&rbf, &arm, dt).unwrap();
            for j in 0..4 {
                assert!(
                    close(got.margins[j], want[j], 1e-3),
                    "rbfnn dt {dt} joint {j}: {} vs {}",
                    got.margins[j],
                    want[j]
                );
            }
            let ct = ComputedTorqueGains::<f64, 4>::default_gains();
            let got = hardware_margins(&ct, &arm, dt, &hw).unwrap();
            let want = stability_margins(&ct, &arm, dt).unwrap();
            // The analytic model leaves computed torque's integral loop out; the loop model has
            // it (K_d K_p / K_i = 9 for the triple pole), so compare the two loops it has.
            for j in 0..4 {
                let both = got.velocity[j].min(got.stiffness[j]);
                assert!(close(both, want[j], 0.02), "ct dt {dt} joint {j}: {both} vs {}", want[j]);
                assert!(got.integral[j] > 8.0, "ct integral {}", got.integral[j]);
            }
            // A PD: exactly the analytic loops. With the integral: the sampled integrator (one
            // sample behind, crate::Pid) has a lower limit than the continuous Routh–Hurwitz one
            // of the analytic model, by < 25 % at ω dt = 0.045.
            let pid = PidGains::<f64, 4>::for_arm(&arm, dt).unwrap();
            let pd = PidGains { ki: SVector::zeros(), ..pid };
            let d_only = PidGains { kp: SVector::zeros(), ..pd };
            let got = hardware_margins(&d_only, &arm, dt, &hw).unwrap();
            let want = stability_margins(&d_only, &arm, dt).unwrap();
            let (cg, cw) = (got.coupled, crate::coupled_margin(&d_only, &arm, dt).unwrap_or(0.0));
            assert!(close(cg, cw, 1e-3), "d-only coupled dt {dt}: {cg} vs {cw}");
            for j in 0..4 {
                assert!(
                    close(got.margins[j], want[j], 1e-3),
                    "d dt {dt} joint {j}: {} vs {}",
                    got.margins[j],
                    want[j]
                );
            }
            let got = hardware_margins(&pd, &arm, dt, &hw).unwrap();
            let want = stability_margins(&pd, &arm, dt).unwrap();
            for j in 0..4 {
                assert!(
                    close(got.margins[j], want[j], 1e-3),
                    "pd dt {dt} joint {j}: {} vs {}",
                    got.margins[j],
                    want[j]
                );
            }
            let got = hardware_margins(&pid, &arm, dt, &hw).unwrap();
            let want = stability_margins(&pid, &arm, dt).unwrap();
            for j in 0..4 {
                let (g, w) = (got.margins[j], want[j]);
                assert!(g <= w * (1.0 + 1e-6) && g >= 0.75 * w, "pid dt {dt} joint {j}: {g} vs {w}");
            }
        }
    }

    /// Delay, an estimator and a current loop only lower the margins, and a delay of a few
    /// samples lowers them a lot; a bad delay is refused.
    #[test]
    fn hardware_lowers_the_margins() {
        let arm = frictionless();
        let gains = RbfnnDobGains::<f64, 4>::for_arm(&arm, 1e-3).unwrap();
        let ideal = hardware_margins(&gains, &arm, 1e-3, &LoopHardware::ideal()).unwrap();
        let mut previous = ideal.margins;
        for delay in 1..4 {
            let hw = LoopHardware {
                actuator_delay: delay,
                estimator: LoopEstimator::AlphaBeta(400.0),
                current_loop_hz: Some(1000.0),
                ..LoopHardware::ideal()
            };
            let m = hardware_margins(&gains, &arm, 1e-3, &hw).unwrap().margins;
            for j in 0..4 {
                assert!(m[j] < previous[j], "delay {delay} joint {j}: {} !< {}", m[j], previous[j]);
            }
            previous = m;
        }
        let bad = LoopHardware { actuator_delay: MAX_DELAY_SAMPLES + 1, ..LoopHardware::ideal() };
        assert!(matches!(hardware_margins(&gains, &arm, 1e-3, &bad), Err(Error::InvalidHardware { .. })));
    }
}
