//! The thresholds of the safety layer, each with its unit, usual range and a default derived
//! from the nominal model's limits ([`SafetyConfig::from_model`]).

use nalgebra::{RealField, SVector};

use crate::effective_inertia::{posture, FIT_POSTURES};
use crate::error::{Error, Threshold};
use crate::model::Chain;

/// Default width of the soft zone as a fraction of each joint's range (dimensionless).
pub const SOFT_MARGIN_FRACTION: f64 = 0.1;
/// Default start of the velocity soft zone as a fraction of the velocity limit.
pub const VELOCITY_SOFT_FRACTION: f64 = 0.8;
/// Default implausibility margin beyond a position limit, as a fraction of the joint's range.
pub const POSITION_PLAUSIBLE_FRACTION: f64 = 0.25;
/// Default physically possible speed as a multiple of the velocity limit.
pub const VELOCITY_PLAUSIBLE_FACTOR: f64 = 3.0;
/// Default jump allowance (encoder noise and quantisation), rad.
pub const JUMP_ALLOWANCE: f64 = 5e-3;
/// Default number of steps an encoder may repeat its value under commanded motion.
pub const STUCK_STEPS: u32 = 20;
/// Default commanded speed above which a repeated encoder value counts as stuck, rad/s.
pub const STUCK_SPEED: f64 = 0.1;
/// Default number of deadline overruns within [`OVERRUN_WINDOW`] cycles that trip the watchdog.
pub const OVERRUN_LIMIT: u32 = 3;
/// Default window of the watchdog, cycles: [`OVERRUN_LIMIT`] overruns among the last
/// `OVERRUN_WINDOW` cycles trip it (so 2 overruns in every 3 cycles trip it after 4 cycles).
pub const OVERRUN_WINDOW: u32 = 10;
/// Default longest single cycle as a multiple of the deadline: one cycle longer trips at once.
pub const MAX_CYCLE_FACTOR: f64 = 10.0;
/// Default number of consecutive readings whose sequence counter did not advance that trip.
pub const STALE_LIMIT: u32 = 2;
/// Default modulus of the sequence counter, bits: the counter counts modulo 2^bits and wraps
/// from 2^bits − 1 to 0 without a fault (64: a plain u64).
pub const SEQUENCE_BITS: u32 = 64;
/// Default number of consecutive readings, without a sequence counter, whose whole frame (every
/// position and velocity) repeats exactly that make the frame stale: 10 (5 ms at 2 kHz).
pub const STALE_FRAME_LIMIT: u32 = 10;
/// Default tolerance of the actuator check as a fraction of the effort limit.
pub const ACTUATOR_TOLERANCE_FRACTION: f64 = 0.05;
/// Default window of the actuator check, s.
pub const ACTUATOR_WINDOW: f64 = 0.02;
/// Effective velocity error between consecutive `actuator_window` means of the momentum
/// observer's input, rad/s, from which the default bandwidth `actuator_observer_rate` is
/// derived: the residual carries the velocity reading's error through p = M q̇ with gain K_o, so
/// its window means move, with no fault, by ≈ K_o · S_i · δ, S_i = max over the range of
/// Σ_j |M_ij| (the coupled joints' errors enter too). Fitted on `Hardware::typical` (a 14-bit
/// encoder, the 400 Hz tracker; the survey of docs/safety.md, K_o = 200 1/s): SR / SP / EP moved
/// by 4.3 / 7.0 / 2.7 N·m, S = 0.77 / 1.03 / 0.40 kg·m², δ = 0.028 / 0.034 / 0.034 rad/s; the
/// largest is taken. A finer encoder or better velocity estimate has a smaller δ.
pub const ACTUATOR_VELOCITY_ERROR: f64 = 0.034;
/// Share of `actuator_tolerance` the velocity error may take in the residual's window means
/// (dimensionless): the default K_o,i = fraction · tolerance_i / (S_i · δ).
pub const ACTUATOR_NOISE_FRACTION: f64 = 0.5;
/// Smallest default `actuator_observer_rate`, 1/s (a heavy joint: slower than this the
/// residual takes longer than 5 windows to follow a fault).
pub const ACTUATOR_OBSERVER_RATE_MIN: f64 = 10.0;
/// Largest default `actuator_observer_rate`, 1/s (a light joint, where the noise term is small:
/// 400 1/s follows a torque change within 2.5 ms, K_o·dt = 0.4 at 1 kHz).
pub const ACTUATOR_OBSERVER_RATE_MAX: f64 = 400.0;
/// Largest `actuator_observer_rate` the layer accepts, 1/s (a time constant of 1 ms). The
/// discrete observer r_k = (1 − K_o dt) r_{k−1} + K_o (Δp − (τ − n) dt) is monotone for
/// K_o·dt < 1: at run time the rate used is min(K_o, [`ACTUATOR_OBSERVER_DT_FRACTION`] / dt), so
/// K_o·dt ≤ 0.5 at every step (a rate above 0.5/dt runs at 0.5/dt: 1000 1/s needs dt ≤ 0.5 ms).
pub const ACTUATOR_OBSERVER_RATE_LIMIT: f64 = 1000.0;
/// Largest K_o·dt of the actuator observer at run time (dimensionless): a step with a larger
/// K_o·dt runs the observer at `ACTUATOR_OBSERVER_DT_FRACTION / dt` (0.5: the residual's pole
/// at 0.5, well inside the unit circle).
pub const ACTUATOR_OBSERVER_DT_FRACTION: f64 = 0.5;
/// Default predicted travel of a joint whose reading does not change, rad, that trips.
pub const FROZEN_TRAVEL: f64 = 5e-3;
/// Time constant of the low-pass filter on the applied torque that the frozen-reading check
/// (`standstill.rs`) compares, s: the arm is a double integrator, so a torque that alternates
/// from one step to the next (a controller ringing against a quantised reading, 2 – 4 ms
/// periods) moves it by a fraction of a count; unfiltered, the check took the sample at the
/// freeze for the equilibrium torque and predicted travel from that ringing alone. 10 ms keeps
/// the latency of a real freeze ≈ 10 ms longer.
pub const FROZEN_TORQUE_FILTER: f64 = 0.01;
/// Default torque change a frozen reading must hide before it counts, as a fraction of the
/// effort limit (covers a patient changing their own effort).
pub const FROZEN_TORQUE_FRACTION: f64 = 0.05;
/// Default window of the drift check (q against ∫q̇), s.
pub const DRIFT_WINDOW: f64 = 0.1;
/// Default tolerance of the drift check over its window, rad.
pub const DRIFT_TOLERANCE: f64 = 0.01;
/// Default window of the velocity-consistency check, s.
pub const VELOCITY_CHECK_WINDOW: f64 = 0.02;
/// Default tolerance of the velocity-consistency check over its window, rad.
pub const VELOCITY_CHECK_TOLERANCE: f64 = 0.01;
/// Default window of the chatter detector, steps.
pub const CHATTER_WINDOW: u32 = 20;
/// Default sign reversals at the limit within the window that count as a chatter warning.
pub const CHATTER_WARN: u32 = 4;
/// Default sign reversals at the limit within the window that latch a chatter fault. The
/// paper's gains at 1 kHz ring on the wrist with 10 – 11 reversals in 20 steps (warnings, no
/// fault); a 1000× K_l reaches 20.
pub const CHATTER_LIMIT: u32 = 16;
/// Default minimum time in the safe state before a fault may be cleared, s.
pub const MIN_SAFE_TIME: f64 = 0.5;
/// Required discrete-time stability margin of the hold, 1 − (a + 2b)/4 (see
/// [`SafetyConfig::control_period`]): 0.5 keeps the hold's poles away from −1 (no chatter).
pub const HOLD_STABILITY_MARGIN: f64 = 0.5;

/// Time over which the hold moves a newly distrusted joint's torque from the output at that
/// moment (clamped between 0 and gravity) to the gravity torque at the last trusted posture, s
/// (`hold.rs`). 50 ms: short against a fall (the output before the fault already carried most
/// of gravity), long enough not to jerk the arm.
pub const HOLD_GRAVITY_RAMP: f64 = 0.05;

/// What the layer outputs while a fault is latched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SafeMode<T: RealField + Copy, const N: usize> {
    /// τ = 0 on every joint (safe torque off; a stop of category 0). The arm is then carried by
    /// the patient and the mechanism alone.
    ZeroTorque,
    /// τ = G_nominal(q) − D q̇, saturated at the effort limits: the arm is held against gravity
    /// (from the *nominal* model, eq. (5)) and braked by the damping D, N·m·s/rad (≥ 0; usual
    /// 0.1 – 10; keep dt·D_i/M_ii < 2). q is the last plausible position when the position
    /// reading is suspect; a suspect velocity reading is clamped to ±`velocity_plausible` (0 if
    /// it is not finite).
    HoldGravity {
        /// Damping D per joint, N·m·s/rad.
        damping: SVector<T, N>,
    },
}

impl<T: RealField + Copy, const N: usize> SafeMode<T, N> {
    /// The hold damping, N·m·s/rad (zero for [`SafeMode::ZeroTorque`]).
    pub fn damping(&self) -> SVector<T, N> {
        match self {
            SafeMode::ZeroTorque => SVector::zeros(),
            SafeMode::HoldGravity { damping } => *damping,
        }
    }
}

/// Thresholds of [`crate::SafetyLayer`]; all per joint except the scalars at the end.
///
/// Build with [`SafetyConfig::from_model`] and change fields as needed; the layer validates
/// them ([`SafetyConfig::validate`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyConfig<T: RealField + Copy, const N: usize> {
    /// Torque saturation, N·m (> 0): every output satisfies |τ_i| ≤ effort_limit_i.
    /// Default: the nominal model's effort limits (default arm 10 – 60 N·m).
    pub effort_limit: SVector<T, N>,
    /// Optional torque-rate limit, N·m/s (> 0): |τ_k − τ_{k−1}| ≤ rate·dt in normal operation
    /// (the first step after a reset ramps from 0). Default `None` (off); usual 100 – 10⁴.
    pub torque_rate_limit: Option<SVector<T, N>>,
    /// Hard lower position limit, rad: a plausible reading below it is a protective stop.
    /// Default: the nominal model's lower limit.
    pub position_lower: SVector<T, N>,
    /// Hard upper position limit, rad (> lower). Default: the nominal model's upper limit.
    pub position_upper: SVector<T, N>,
    /// Width of the soft zone inside each limit, rad (≥ 0, ≤ half the range; 0 disables it).
    /// Default 10 % of the range (default arm 0.10 – 0.37 rad).
    pub soft_margin: SVector<T, N>,
    /// Restoring stiffness in the soft zone, N·m/rad (≥ 0): τ = k·depth pushes back.
    /// Default effort_limit / soft_margin (full effort at the hard limit; default arm 104 – 230).
    pub soft_stiffness: SVector<T, N>,
    /// Damping in the soft zone against motion towards the limit, N·m·s/rad (≥ 0).
    /// Default 2√(k·m), m = M_ii of the nominal model at mid-range (critical damping; default
    /// arm ≈ 7.7, 18.7, 7.7, 1.3). Keep dt·d/M_ii < 2.
    pub soft_damping: SVector<T, N>,
    /// Hard velocity limit, rad/s (> 0): a plausible |q̇_i| above it is a protective stop.
    /// Default: the nominal model's velocity limit (default arm 3 – 4 rad/s).
    pub velocity_limit: SVector<T, N>,
    /// Start of the velocity soft zone, rad/s (0 < soft ≤ limit): above it a damping torque
    /// −d_v (|q̇| − soft) sign(q̇) brakes the joint. Default 0.8 × velocity_limit.
    pub velocity_soft: SVector<T, N>,
    /// Damping of the velocity soft zone, N·m·s/rad (≥ 0). Default = `soft_damping`.
    pub velocity_damping: SVector<T, N>,
    /// A position reading farther than this beyond a hard limit is physically impossible (a
    /// sensor fault, not a protective stop), rad (≥ 0). Default 25 % of the range.
    pub position_plausible_margin: SVector<T, N>,
    /// Largest physically possible speed, rad/s (≥ velocity_limit): a faster velocity reading is
    /// a sensor fault; it also bounds a plausible position change per step. Default 3 ×
    /// velocity_limit (default arm 9 – 12 rad/s).
    pub velocity_plausible: SVector<T, N>,
    /// Allowance for encoder noise and quantisation in the jump check, rad (≥ 0): a reading
    /// with |q_k − q_{k−1}| > velocity_plausible·dt·(h + 1) + allowance is a sensor fault, where
    /// h is the number of steps q_{k−1} had been held unchanged (a dropout lets the joint move on).
    /// Default [`JUMP_ALLOWANCE`] = 5 mrad; usual 1e-4 – 1e-2.
    pub jump_allowance: SVector<T, N>,
    /// An encoder that repeats its value exactly for this many consecutive steps while the
    /// velocity reading says |q̇| ≥ `stuck_speed` is stuck (0 disables the check). A reference
    /// commanding motion is no evidence (it counted until session 23): a joint that lags, is
    /// held by the patient or starts late repeats its quantised reading while the reference
    /// moves on — through `Hardware::typical` that latched `EncoderStuck` in 6 of 15 completing
    /// runs. A frozen reading under torque is the frozen-reading check's (`frozen_travel`). Default
    /// [`STUCK_STEPS`] = 20 (20 ms at 1 kHz, ≥ 2 mrad of expected travel at the default speed);
    /// usual 10 – 200. With an encoder of resolution r, keep N·dt·stuck_speed ≥ a few r. Short
    /// enough matters: with a frozen reading the disturbance observer takes the missing motion
    /// for a disturbance and winds the torque up to the limit (docs/safety.md).
    pub stuck_steps: u32,
    /// Commanded (or measured) speed that makes a repeated encoder value suspicious, rad/s (> 0).
    /// Default [`STUCK_SPEED`] = 0.1; usual 0.01 – 0.5.
    pub stuck_speed: T,
    /// Deadline of one control cycle for the watchdog, s (> 0); `None` uses the step's dt.
    /// Default `None`.
    pub deadline: Option<T>,
    /// Overruns (measured cycle time > deadline, or a non-finite or negative measurement) among
    /// the last `overrun_window` cycles that latch a fault, ≥ 1. Default [`OVERRUN_LIMIT`] = 3;
    /// usual 1 – 10. With `overrun_window = overrun_limit` only consecutive overruns count.
    pub overrun_limit: u32,
    /// Window of the watchdog, cycles (overrun_limit ≤ window ≤ 64). Default
    /// [`OVERRUN_WINDOW`] = 10: 3 overruns in any 10 cycles trip (2 in every 3 trip after 4).
    pub overrun_window: u32,
    /// A single cycle longer than `max_cycle_factor` × deadline trips at once (≥ 1). Default
    /// [`MAX_CYCLE_FACTOR`] = 10; usual 2 – 20.
    pub max_cycle_factor: T,
    /// Readings whose sequence counter (passed with [`crate::SafetyLayer::step_with`]) did not
    /// advance, consecutively, that latch [`crate::Check::StaleReading`] (≥ 1); a counter going
    /// backwards trips at once. Default [`STALE_LIMIT`] = 2 (one repeated frame tolerated);
    /// usual 1 – 5.
    pub stale_limit: u32,
    /// Modulus of the sequence counter, bits (8 – 64): the counter counts modulo 2^bits (an 8-,
    /// 16- or 32-bit bus counter), a step from 2^bits − 1 to 0 is an advance, and a step of
    /// 2^(bits−1) or more (modulo 2^bits) counts as going backwards. Larger values are reduced
    /// modulo 2^bits. Default [`SEQUENCE_BITS`] = 64.
    pub sequence_bits: u32,
    /// Without a sequence counter: consecutive readings whose whole frame — every position and
    /// velocity — repeats exactly that latch [`crate::Check::StaleReading`], whatever the torque
    /// (0 disables). A real arm's readings never repeat bit for bit on every joint at once
    /// while the loop applies torque, unless the encoders are coarse and the arm at rest: such a
    /// device must pass the counter (with a counter this check is off). Default
    /// [`STALE_FRAME_LIMIT`] = 10; usual 5 – 50.
    pub stale_frame_limit: u32,
    /// Actuator plausibility (`actuator.rs`): a momentum observer estimates the torque the
    /// plant felt beyond the one the layer commanded (the patient's torque, model errors — and
    /// an actuator that does not apply the command); a change of that residual by more than
    /// `actuator_tolerance` within `actuator_window` latches [`crate::Check::ActuatorImplausible`]
    /// (a patient's or model's torque changes slowly; a frozen or late actuator makes it jump).
    /// N·m (≥ 0; 0 disables). Default 5 % of `effort_limit` ([`ACTUATOR_TOLERANCE_FRACTION`]).
    pub actuator_tolerance: SVector<T, N>,
    /// Window of the actuator check, s (> 0). Default [`ACTUATOR_WINDOW`] = 20 ms.
    pub actuator_window: T,
    /// Bandwidth K_o of the actuator check's momentum observer per joint, 1/s (finite, > 0,
    /// ≤ [`ACTUATOR_OBSERVER_RATE_LIMIT`] = 1000; at run time at most
    /// [`ACTUATOR_OBSERVER_DT_FRACTION`]/dt, so K_o·dt ≤ 0.5 whatever the step):
    /// the residual follows a torque the actuator did not apply with time constant 1/K_o, and
    /// carries the velocity reading's error with gain K_o (r ∋ K_o M δq̇). Default per joint,
    /// from the nominal model: K_o,i = [`ACTUATOR_NOISE_FRACTION`] · actuator_tolerance_i /
    /// (S_i · [`ACTUATOR_VELOCITY_ERROR`]), S_i the largest Σ_j |M_ij| over the range, clamped to
    /// [[`ACTUATOR_OBSERVER_RATE_MIN`], [`ACTUATOR_OBSERVER_RATE_MAX`]] (default arm ≈ 57, 43,
    /// 55, 230: slow on the heavy joints, fast on the light wrist); usual 20 – 400.
    pub actuator_observer_rate: SVector<T, N>,
    /// Frozen reading at standstill: while a joint's position reading repeats exactly, the
    /// layer integrates the motion the nominal model predicts from the change of the applied
    /// torque since the reading froze (M⁻¹ Δτ, eq. (1), with |Δτ_i| reduced by
    /// `frozen_torque_allowance`); more than `frozen_travel` rad of predicted travel latches
    /// [`crate::Check::FrozenReading`] (≥ 0 rad; 0 disables). Default [`FROZEN_TRAVEL`] =
    /// 5 mrad (a few encoder counts); usual 1e-3 – 0.05.
    pub frozen_travel: SVector<T, N>,
    /// Torque change a frozen reading may hide without counting, N·m (≥ 0): the patient's own
    /// effort changing at standstill. Default 5 % of `effort_limit` (default arm 3, 3, 1.5,
    /// 0.5 N·m); usual 1 – 20 % of the effort limit.
    pub frozen_torque_allowance: SVector<T, N>,
    /// Window of the drift check, s (> 0): every window, |Δq − ∫q̇ dt| (trapezoidal) is compared
    /// with `drift_tolerance`. Default [`DRIFT_WINDOW`] = 0.1 s; usual 0.05 – 1.
    pub drift_window: T,
    /// Tolerance of the drift check, rad (> 0): a larger disagreement latches
    /// [`crate::Check::PositionDrift`]. Detects a position drifting against a true velocity
    /// (or a velocity offset) faster than tolerance/window (default 0.1 rad/s). Default
    /// [`DRIFT_TOLERANCE`] = 0.01 rad; keep ≥ 5√2 σ_q of the position noise.
    pub drift_tolerance: SVector<T, N>,
    /// Window of the velocity-consistency check, s (> 0): the same comparison over a short
    /// window, for a velocity reading grossly inconsistent with the position's change. Default
    /// [`VELOCITY_CHECK_WINDOW`] = 0.02 s; usual 0.005 – 0.05.
    pub velocity_check_window: T,
    /// Tolerance of the velocity-consistency check, rad (> 0): a larger disagreement latches
    /// [`crate::Check::VelocityInconsistent`] (detects velocity errors above tolerance/window,
    /// default 0.5 rad/s). Default [`VELOCITY_CHECK_TOLERANCE`] = 0.01 rad.
    pub velocity_check_tolerance: SVector<T, N>,
    /// Window of the chatter detector, steps (1 – 64). Default [`CHATTER_WINDOW`] = 20.
    pub chatter_window: u32,
    /// Sign reversals of the wanted torque at the effort limit (two consecutive steps at ±limit)
    /// within the window that count one chatter warning per step
    /// ([`crate::SafetyLayer::chatter_warnings`]). Default [`CHATTER_WARN`] = 4.
    pub chatter_warn: u32,
    /// Sign reversals at the limit within the window that latch [`crate::Check::Chatter`]
    /// (warn ≤ limit ≤ window). Default [`CHATTER_LIMIT`] = 16; usual 8 – 20.
    pub chatter_limit: u32,
    /// Position stiffness of the hold around the last trusted posture, N·m/rad (≥ 0): τ = G(q_h)
    /// + K (q_h − q) − D q̇. Default = `soft_stiffness` (with the default damping, critical).
    pub hold_stiffness: SVector<T, N>,
    /// The control period the layer runs at, s (> 0). When given, the discrete-time stability
    /// of the hold (hold and soft-zone gains, per joint, on the smallest effective inertia
    /// 1/(M⁻¹)_ii over the range) is checked on construction: a margin 1 − (a + 2b)/4 below
    /// [`HOLD_STABILITY_MARGIN`] (a = dt²k/m, b = dt·d/m) is refused with
    /// [`Error::UnstableHold`]. Whatever the period, at run time the hold's gains are scaled down
    /// to that margin for the step's dt. Default `None`.
    pub control_period: Option<T>,
    /// Minimum time in the safe state before [`crate::SafetyLayer::clear_fault`] may clear, s
    /// (≥ 0); it also counts from the last implausible reading seen in the safe state. Default
    /// [`MIN_SAFE_TIME`] = 0.5 s; usual 0.2 – 5.
    pub min_safe_time: T,
    /// Whether the device has a brake: [`crate::SafetyLayer::brake`] then asks for it while a
    /// fault is latched. Default `false`.
    pub brake: bool,
    /// Output while a fault is latched. Default: hold with gravity compensation and damping =
    /// `soft_damping`.
    pub safe_mode: SafeMode<T, N>,
}

impl<T: RealField + Copy, const N: usize> SafetyConfig<T, N> {
    /// Defaults derived from the limits and inertias of `nominal` (see each field).
    pub fn from_model(nominal: &Chain<T, N>) -> Self {
        let c = |x: f64| nalgebra::convert::<f64, T>(x);
        let joints = nominal.joints();
        let per =
            |f: &dyn Fn(&crate::model::Joint<T>) -> T| SVector::<T, N>::from_iterator(joints.iter().map(f));
        let lower = per(&|j| j.limits.lower);
        let upper = per(&|j| j.limits.upper);
        let range = upper - lower;
        let effort = nominal.effort_limits();
        let velocity = nominal.velocity_limits();
        let soft_margin = range * c(SOFT_MARGIN_FRACTION);
        let soft_stiffness =
            effort.zip_map(&soft_margin, |e, m| if m > T::zero() { e / m } else { T::zero() });
        let mid = (lower + upper) * c(0.5);
        let m_diag = nominal.mass_matrix(&mid).diagonal();
        let two = c(2.0);
        let soft_damping = soft_stiffness.zip_map(&m_diag, |k, m| {
            let d = two * (k * m.max(T::zero())).sqrt();
            if d.is_finite() {
                d
            } else {
                T::zero()
            }
        });
        Self {
            effort_limit: effort,
            torque_rate_limit: None,
            position_lower: lower,
            position_upper: upper,
            soft_margin,
            soft_stiffness,
            soft_damping,
            velocity_limit: velocity,
            velocity_soft: velocity * c(VELOCITY_SOFT_FRACTION),
            velocity_damping: soft_damping,
            position_plausible_margin: range * c(POSITION_PLAUSIBLE_FRACTION),
            velocity_plausible: velocity * c(VELOCITY_PLAUSIBLE_FACTOR),
            jump_allowance: SVector::repeat(c(JUMP_ALLOWANCE)),
            stuck_steps: STUCK_STEPS,
            stuck_speed: c(STUCK_SPEED),
            deadline: None,
            overrun_limit: OVERRUN_LIMIT,
            overrun_window: OVERRUN_WINDOW,
            max_cycle_factor: c(MAX_CYCLE_FACTOR),
            stale_limit: STALE_LIMIT,
            sequence_bits: SEQUENCE_BITS,
            stale_frame_limit: STALE_FRAME_LIMIT,
            actuator_tolerance: effort * c(ACTUATOR_TOLERANCE_FRACTION),
            actuator_window: c(ACTUATOR_WINDOW),
            actuator_observer_rate: actuator_observer_rate(
                nominal,
                &(effort * c(ACTUATOR_TOLERANCE_FRACTION)),
            ),
            frozen_travel: SVector::repeat(c(FROZEN_TRAVEL)),
            frozen_torque_allowance: effort * c(FROZEN_TORQUE_FRACTION),
            drift_window: c(DRIFT_WINDOW),
            drift_tolerance: SVector::repeat(c(DRIFT_TOLERANCE)),
            velocity_check_window: c(VELOCITY_CHECK_WINDOW),
            velocity_check_tolerance: SVector::repeat(c(VELOCITY_CHECK_TOLERANCE)),
            chatter_window: CHATTER_WINDOW,
            chatter_warn: CHATTER_WARN,
            chatter_limit: CHATTER_LIMIT,
            hold_stiffness: soft_stiffness,
            control_period: None,
            min_safe_time: c(MIN_SAFE_TIME),
            brake: false,
            safe_mode: SafeMode::HoldGravity { damping: soft_damping },
        }
    }

    /// Checks every threshold against the range given in its documentation; the error names
    /// the first invalid threshold and joint.
    pub fn validate(&self) -> Result<(), Error> {
        let zero = T::zero();
        let check = |v: &SVector<T, N>, threshold: Threshold, ok: &dyn Fn(usize, T) -> bool| match v
            .iter()
            .enumerate()
            .position(|(i, &x)| !(x.is_finite() && ok(i, x)))
        {
            Some(joint) => Err(Error::InvalidThreshold { threshold, joint }),
            None => Ok(()),
        };
        let at = |v: &SVector<T, N>, i: usize| v.get(i).copied().unwrap_or(zero);
        let scalar = |x: T, threshold: Threshold, ok: &dyn Fn(T) -> bool| {
            if x.is_finite() && ok(x) {
                Ok(())
            } else {
                Err(Error::InvalidThreshold { threshold, joint: 0 })
            }
        };
        check(&self.effort_limit, Threshold::EffortLimit, &|_, x| x > zero)?;
        if let Some(r) = &self.torque_rate_limit {
            check(r, Threshold::TorqueRateLimit, &|_, x| x > zero)?;
        }
        check(&self.position_lower, Threshold::PositionLimits, &|_, _| true)?;
        check(&self.position_upper, Threshold::PositionLimits, &|i, x| x > at(&self.position_lower, i))?;
        let half = nalgebra::convert::<f64, T>(0.5);
        check(&self.soft_margin, Threshold::SoftMargin, &|i, x| {
            x >= zero && x <= (at(&self.position_upper, i) - at(&self.position_lower, i)) * half
        })?;
        check(&self.soft_stiffness, Threshold::SoftStiffness, &|_, x| x >= zero)?;
        check(&self.soft_damping, Threshold::SoftDamping, &|_, x| x >= zero)?;
        check(&self.velocity_limit, Threshold::VelocityLimit, &|_, x| x > zero)?;
        check(&self.velocity_soft, Threshold::VelocitySoft, &|i, x| {
            x > zero && x <= at(&self.velocity_limit, i)
        })?;
        check(&self.velocity_damping, Threshold::VelocityDamping, &|_, x| x >= zero)?;
        check(&self.position_plausible_margin, Threshold::PositionPlausible, &|_, x| x >= zero)?;
        check(&self.velocity_plausible, Threshold::VelocityPlausible, &|i, x| {
            x >= at(&self.velocity_limit, i)
        })?;
        check(&self.jump_allowance, Threshold::JumpAllowance, &|_, x| x >= zero)?;
        if !(self.stuck_speed.is_finite() && self.stuck_speed > zero) {
            return Err(Error::InvalidThreshold { threshold: Threshold::StuckSpeed, joint: 0 });
        }
        if let Some(d) = self.deadline {
            if !(d.is_finite() && d > zero) {
                return Err(Error::InvalidThreshold { threshold: Threshold::Deadline, joint: 0 });
            }
        }
        if self.overrun_limit == 0 {
            return Err(Error::InvalidThreshold { threshold: Threshold::OverrunLimit, joint: 0 });
        }
        if !(self.overrun_limit..=64).contains(&self.overrun_window) {
            return Err(Error::InvalidThreshold { threshold: Threshold::OverrunWindow, joint: 0 });
        }
        scalar(self.max_cycle_factor, Threshold::MaxCycleFactor, &|x| x >= T::one())?;
        if self.stale_limit == 0 {
            return Err(Error::InvalidThreshold { threshold: Threshold::StaleLimit, joint: 0 });
        }
        if !(8..=64).contains(&self.sequence_bits) {
            return Err(Error::InvalidThreshold { threshold: Threshold::SequenceBits, joint: 0 });
        }
        check(&self.actuator_tolerance, Threshold::ActuatorTolerance, &|_, x| x >= zero)?;
        scalar(self.actuator_window, Threshold::ActuatorWindow, &|x| x > zero)?;
        let rate_limit = nalgebra::convert::<f64, T>(ACTUATOR_OBSERVER_RATE_LIMIT);
        check(&self.actuator_observer_rate, Threshold::ActuatorObserverRate, &|_, x| {
            x > zero && x <= rate_limit
        })?;
        check(&self.frozen_travel, Threshold::FrozenTravel, &|_, x| x >= zero)?;
        check(&self.frozen_torque_allowance, Threshold::FrozenTorqueAllowance, &|_, x| x >= zero)?;
        scalar(self.drift_window, Threshold::ConsistencyWindow, &|x| x > zero)?;
        scalar(self.velocity_check_window, Threshold::ConsistencyWindow, &|x| x > zero)?;
        check(&self.drift_tolerance, Threshold::ConsistencyTolerance, &|_, x| x > zero)?;
        check(&self.velocity_check_tolerance, Threshold::ConsistencyTolerance, &|_, x| x > zero)?;
        let (w, warn, lim) = (self.chatter_window, self.chatter_warn, self.chatter_limit);
        if !(1 <= warn && warn <= lim && lim <= w && w <= 64) {
            return Err(Error::InvalidThreshold { threshold: Threshold::Chatter, joint: 0 });
        }
        check(&self.hold_stiffness, Threshold::HoldStiffness, &|_, x| x >= zero)?;
        if let Some(p) = self.control_period {
            scalar(p, Threshold::ControlPeriod, &|x| x > zero)?;
        }
        scalar(self.min_safe_time, Threshold::MinSafeTime, &|x| x >= zero)?;
        if let SafeMode::HoldGravity { damping } = &self.safe_mode {
            check(damping, Threshold::HoldDamping, &|_, x| x >= zero)?;
        }
        Ok(())
    }

    /// Checks that no limit exceeds the model's (URDF) limits: `effort_limit` ≤ the model's
    /// effort, `velocity_limit` ≤ its velocity, and the position range inside its range.
    pub fn validate_against(&self, nominal: &Chain<T, N>) -> Result<(), Error> {
        let f = |x: T| x.to_subset().unwrap_or(f64::NAN);
        let rows = nominal.joints().iter().enumerate();
        for (i, j) in rows {
            let get = |v: &SVector<T, N>| v.get(i).copied().unwrap_or_else(T::zero);
            let beyond = |threshold, given: T, model: T| Error::LimitBeyondModel {
                threshold,
                joint: i,
                given: f(given),
                model: f(model),
            };
            let l = &j.limits;
            let (e, v) = (get(&self.effort_limit), get(&self.velocity_limit));
            let (lo, hi) = (get(&self.position_lower), get(&self.position_upper));
            if e > l.effort {
                return Err(beyond(Threshold::EffortLimit, e, l.effort));
            }
            if v > l.velocity {
                return Err(beyond(Threshold::VelocityLimit, v, l.velocity));
            }
            if lo < l.lower {
                return Err(beyond(Threshold::PositionLimits, lo, l.lower));
            }
            if hi > l.upper {
                return Err(beyond(Threshold::PositionLimits, hi, l.upper));
            }
        }
        Ok(())
    }

    /// Checks that `self` (the new configuration) tightens or keeps every limit of `current`:
    /// effort, velocity, position range and torque rate.
    pub fn check_not_looser(&self, current: &Self) -> Result<(), Error> {
        let looser =
            |new: &SVector<T, N>, old: &SVector<T, N>, threshold, wider: &dyn Fn(T, T) -> bool| match new
                .iter()
                .zip(old.iter())
                .position(|(&n, &o)| wider(n, o))
            {
                Some(joint) => Err(Error::LimitLoosened { threshold, joint }),
                None => Ok(()),
            };
        let above = |n: T, o: T| n > o;
        let below = |n: T, o: T| n < o;
        looser(&self.effort_limit, &current.effort_limit, Threshold::EffortLimit, &above)?;
        looser(&self.velocity_limit, &current.velocity_limit, Threshold::VelocityLimit, &above)?;
        looser(&self.position_lower, &current.position_lower, Threshold::PositionLimits, &below)?;
        looser(&self.position_upper, &current.position_upper, Threshold::PositionLimits, &above)?;
        match (&self.torque_rate_limit, &current.torque_rate_limit) {
            (None, Some(_)) => Err(Error::LimitLoosened { threshold: Threshold::TorqueRateLimit, joint: 0 }),
            (Some(n), Some(o)) => looser(n, o, Threshold::TorqueRateLimit, &above),
            _ => Ok(()),
        }
    }
}

/// The default bandwidth of the actuator check's observer per joint, 1/s
/// ([`SafetyConfig::actuator_observer_rate`]): fraction · tolerance_i / (S_i · δ), S_i the
/// largest Σ_j |M_ij| over the [`FIT_POSTURES`] postures of the range, clamped to
/// [[`ACTUATOR_OBSERVER_RATE_MIN`], [`ACTUATOR_OBSERVER_RATE_MAX`]] (the largest where S_i or
/// the tolerance is not positive and finite).
fn actuator_observer_rate<T: RealField + Copy, const N: usize>(
    nominal: &Chain<T, N>,
    tolerance: &SVector<T, N>,
) -> SVector<T, N> {
    let c = |x: f64| nalgebra::convert::<f64, T>(x);
    let mut coupled = SVector::<T, N>::zeros();
    for k in 0..FIT_POSTURES {
        let m = nominal.mass_matrix(&posture(nominal, k));
        for (s, row) in coupled.iter_mut().zip(m.row_iter()) {
            let sum = row.iter().fold(T::zero(), |a, x| a + x.abs());
            if sum.is_finite() {
                *s = s.max(sum);
            }
        }
    }
    let (lo, hi) = (c(ACTUATOR_OBSERVER_RATE_MIN), c(ACTUATOR_OBSERVER_RATE_MAX));
    tolerance.zip_map(&coupled, |tol, s| {
        let k = c(ACTUATOR_NOISE_FRACTION) * tol / (s * c(ACTUATOR_VELOCITY_ERROR));
        if k.is_finite() && k > T::zero() {
            k.max(lo).min(hi)
        } else {
            hi
        }
    })
}
