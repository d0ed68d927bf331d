//! A holding brake in the simulated plant, engaged by the safety layer's
//! [`crate::SafetyLayer::brake`]: per joint an engage time and a holding torque.
//!
//! A friction brake either sticks (the joint does not move; the brake supplies whatever torque
//! that takes, up to its holding torque) or slips (it opposes the motion with the holding
//! torque). Modelled elasto-plastically: once engaged, joint i is tied to its lock posture l_i
//! by a stiff spring-damper on its own inertia m_i = M_ii(l) (as [`crate::HardStop`]),
//!
//! τ_brake,i = −clamp(m_i (ω² (q_i − l_i) + 2ω q̇_i), ±holding_i),  ω = ρ / h,
//!
//! with ρ = [`crate::HARD_STOP_STEP_FRACTION`] and h the plant's RK4 step (so the lock is well
//! inside RK4's stability region). The torque is a function of the state alone (it is evaluated
//! at every RK4 stage); a load beyond the holding torque makes the joint slip against the
//! holding torque, and the lock posture stays where the brake engaged (the model is meant for
//! loads below the holding torque; a slipped joint is pulled back towards the lock posture by
//! at most the holding torque).
//! Static deflection under a load τ < holding: τ / (m ω²) (default wrist at 2 kHz: 1 N·m →
//! 0.3 mrad). The brake engages `engage_time` after it is first asked for and releases at once
//! when the request ends. Used as a disturbance ([`Braked`]): the torque adds to the plant's.

use core::cell::Cell;

use nalgebra::{RealField, SVector};

use crate::disturbance::Disturbance;
use crate::error::{Error, Setting};
use crate::integrate::State;
use crate::model::Chain;
use crate::plant_limits::HARD_STOP_STEP_FRACTION;

/// Default engage time of [`Brake`], s: spring-applied holding brakes of servo joints engage in
/// 10 – 50 ms.
pub const BRAKE_ENGAGE_TIME: f64 = 0.02;

/// A holding brake on every joint (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Brake<T: RealField + Copy, const N: usize> {
    /// Time from the request to the brake holding, s (finite, ≥ 0). Default
    /// [`BRAKE_ENGAGE_TIME`] = 20 ms; usual 0.005 – 0.1.
    pub engage_time: T,
    /// Largest torque the engaged brake holds per joint, N·m (finite, ≥ 0). Default: the
    /// plant's effort limits; usual 0.5 – 2 × the effort limit. Ignored (replaced by the run's
    /// plant's effort limits) while [`Brake::holds_effort_limits`].
    pub holding_torque: SVector<T, N>,
    /// The holding torques are the effort limits of the plant of the run ([`Brake::of`] with
    /// None), taken by [`Brake::for_run`].
    from_plant: bool,
    /// The plant's RK4 step h = dt / substeps, s (> 0): sets the lock's stiffness.
    step: T,
    lock: Option<SVector<T, N>>,
    inertia: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> Brake<T, N> {
    /// A brake for `plant` simulated with RK4 step `step` = dt / substeps (s), with the default
    /// engage time and the plant's effort limits as holding torques.
    pub fn new(plant: &Chain<T, N>, step: T) -> Result<Self, Error> {
        let b = Self {
            engage_time: nalgebra::convert(BRAKE_ENGAGE_TIME),
            holding_torque: plant.effort_limits(),
            from_plant: false,
            step,
            lock: None,
            inertia: SVector::zeros(),
        };
        b.validate()?;
        Ok(b)
    }

    /// A brake for any plant of `N` joints, before its run is known: engage time `engage_time`
    /// (s, finite, ≥ 0; [`BRAKE_ENGAGE_TIME`] is the usual default) and holding torques
    /// `holding` (N·m per joint, finite, ≥ 0), or None: the effort limits of the plant it runs
    /// on, taken when the run starts ([`Brake::for_run`], as `exo_core::simulate_with_hardware`
    /// does). The lock's stiffness follows the run's RK4 step, also set then (until then the
    /// step is 1 s). Errors as [`Brake::validate`].
    pub fn of(engage_time: T, holding: Option<SVector<T, N>>) -> Result<Self, Error> {
        let b = Self {
            engage_time,
            holding_torque: holding.unwrap_or_else(SVector::zeros),
            from_plant: holding.is_none(),
            step: T::one(),
            lock: None,
            inertia: SVector::zeros(),
        };
        b.validate()?;
        Ok(b)
    }

    /// Whether the holding torques are the run's plant's effort limits ([`Brake::of`] with
    /// None), not [`Brake::holding_torque`].
    pub fn holds_effort_limits(&self) -> bool {
        self.from_plant
    }

    /// This brake for a run of `plant` with RK4 step `step` = dt / substeps (s, > 0): the step
    /// sets the lock's stiffness, and a brake that [`Brake::holds_effort_limits`] takes the
    /// plant's effort limits as its holding torques. Errors as [`Brake::validate`].
    pub fn for_run(mut self, plant: &Chain<T, N>, step: T) -> Result<Self, Error> {
        if self.from_plant {
            self.holding_torque = plant.effort_limits();
        }
        self.for_step(step)
    }

    /// The same brake for a plant simulated with RK4 step `step` (s, > 0): the lock's stiffness
    /// follows the step. Errors as [`Brake::validate`].
    pub fn for_step(mut self, step: T) -> Result<Self, Error> {
        self.step = step;
        self.validate()?;
        Ok(self)
    }

    /// Checks the engage time and holding torques finite and ≥ 0 and the step finite and > 0
    /// (`InvalidSetting { setting: Brake }`).
    pub fn validate(&self) -> Result<(), Error> {
        let zero = T::zero();
        let ok = self.engage_time.is_finite()
            && self.engage_time >= zero
            && self.step.is_finite()
            && self.step > zero
            && self.holding_torque.iter().all(|x| x.is_finite() && *x >= zero);
        if ok {
            Ok(())
        } else {
            Err(Error::InvalidSetting { setting: Setting::Brake })
        }
    }

    /// Whether the brake holds at `t` when it was first asked for at `requested` (None: not
    /// asked for).
    pub fn engaged(&self, t: T, requested: Option<T>) -> bool {
        requested.is_some_and(|r| t >= r + self.engage_time)
    }

    /// Releases the brake (the start of a new run).
    pub fn release(&mut self) {
        self.lock = None;
    }

    /// The brake torque at `t` and `state` for a request since `requested`, N·m (module docs);
    /// zero while not engaged. The lock posture is set on engagement.
    pub fn torque(
        &mut self,
        plant: &Chain<T, N>,
        t: T,
        state: &State<T, N>,
        requested: Option<T>,
    ) -> SVector<T, N> {
        if !self.engaged(t, requested) {
            self.lock = None;
            return SVector::zeros();
        }
        let lock = match self.lock {
            Some(l) => l,
            None => {
                self.inertia = plant.mass_matrix_diagonal(&state.q);
                self.lock = Some(state.q);
                state.q
            }
        };
        let w = nalgebra::convert::<f64, T>(HARD_STOP_STEP_FRACTION) / self.step;
        let two = nalgebra::convert::<f64, T>(2.0);
        let zero = T::zero();
        let tau = SVector::<T, N>::from_fn(|i, _| {
            let get = |x: &SVector<T, N>| x.get(i).copied().unwrap_or(zero);
            let (m, hold, q, v, l) =
                (get(&self.inertia), get(&self.holding_torque), get(&state.q), get(&state.qd), get(&lock));
            let tau = -m * (w * w * (q - l) + two * w * v);
            if tau.is_finite() {
                tau.max(-hold).min(hold)
            } else {
                zero
            }
        });
        tau
    }
}

/// A disturbance with the brake acting too: `inner`'s torque plus the brake's, the brake
/// requested since the time in `request` (the controller side sets it from
/// [`crate::SafetyLayer::brake`] after each step: the first step asking for it, None when not).
pub struct Braked<'a, T: RealField + Copy, const N: usize, D> {
    /// The patient / external disturbance.
    pub inner: D,
    /// The brake.
    pub brake: Brake<T, N>,
    /// The plant (for the brake's inertia).
    pub plant: Chain<T, N>,
    /// When the brake was first requested (None: not requested).
    pub request: &'a Cell<Option<T>>,
}

impl<T: RealField + Copy, const N: usize, D: Disturbance<T, N>> Disturbance<T, N> for Braked<'_, T, N, D> {
    fn torque(&mut self, t: T, state: &State<T, N>) -> SVector<T, N> {
        let request = self.request.get();
        self.inner.torque(t, state) + self.brake.torque(&self.plant, t, state, request)
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.brake.release();
        self.request.set(None);
    }
}

/// Updates a brake request after a control step at `t`: the first time `wanted`, the request
/// starts at `t`; when not wanted, it ends.
pub fn update_brake_request<T: RealField + Copy>(request: &Cell<Option<T>>, t: T, wanted: bool) {
    match (request.get(), wanted) {
        (None, true) => request.set(Some(t)),
        (Some(_), false) => request.set(None),
        _ => {}
    }
}
