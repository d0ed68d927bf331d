//! Actuator plausibility: does the motion follow the torque the layer commanded? A generalised
//! momentum observer (De Luca's residual) on the nominal model of eq. (1), with p = M(q) q̇,
//!
//! ṗ = τ + d − C(q, q̇) q̇ − G(q) − τ_f(q̇) + Ṁ(q) q̇,
//! r_k = K_o [p_k − p_0 − Σ_j (τ_j − n(q_j, q̇_j) + Ṁ_j q̇_j + r_j) dt],
//!
//! n = C q̇ + G + τ_f (the inverse dynamics at q̈ = 0), Ṁ by the difference of M over the step,
//! τ_j the layer's output over the step, K_o = diag(`actuator_observer_rate`) (per joint, at
//! most [`ACTUATOR_OBSERVER_DT_FRACTION`]/dt). r_i follows, with time constant 1/K_o,i, the
//! torque the plant felt that the layer did not command: the patient's torque d, the model's
//! errors — and the error of an actuator that does not apply the command (frozen, late, a
//! broken transmission). The first two change slowly (with the
//! motion); a frozen or late actuator makes the residual jump as soon as the command moves on.
//! Every `actuator_window`, the mean of r_i over the window is compared with the mean over the
//! window before: a change by more than `actuator_tolerance_i` is
//! [`Check::ActuatorImplausible`] (the means average out the sensor noise that p = M q̇ carries).

use nalgebra::{RealField, SVector};

use crate::integrate::State;
use crate::model::Chain;
use crate::safety::config::{SafetyConfig, ACTUATOR_OBSERVER_DT_FRACTION};
use crate::safety::fault::Check;

/// The observer's state and the window's start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ActuatorMonitor<T: RealField + Copy, const N: usize> {
    /// The previous reading and its mass matrix M(q).
    last: Option<(State<T, N>, nalgebra::SMatrix<T, N, N>)>,
    /// p_0, N·m·s.
    p0: SVector<T, N>,
    /// Σ (τ − n + Ṁ q̇ + r) dt, N·m·s.
    integral: SVector<T, N>,
    /// The residual r, N·m.
    residual: SVector<T, N>,
    /// The mean residual over the previous window, N·m.
    previous: Option<SVector<T, N>>,
    /// Σ r dt over the present window, N·m·s.
    sum: SVector<T, N>,
    /// Time since the window's start, s.
    elapsed: T,
    /// Readings fed since the start (the first windows only settle the observer).
    fed: u32,
}

impl<T: RealField + Copy, const N: usize> ActuatorMonitor<T, N> {
    pub(crate) fn new() -> Self {
        let z = SVector::zeros();
        Self {
            last: None,
            p0: z,
            integral: z,
            residual: z,
            previous: None,
            sum: z,
            elapsed: T::zero(),
            fed: 0,
        }
    }

    /// Feeds one (plausible) reading and the torque the layer commanded over the interval that
    /// led to it. Errors with (ActuatorImplausible, joint, change of the residual in N·m).
    pub(crate) fn feed(
        &mut self,
        cfg: &SafetyConfig<T, N>,
        nominal: &Chain<T, N>,
        state: &State<T, N>,
        commanded: &SVector<T, N>,
        dt: T,
    ) -> Result<(), (Check, usize, T)> {
        if cfg.actuator_tolerance.iter().all(|x| *x <= T::zero()) {
            return Ok(());
        }
        let m = nominal.mass_matrix(&state.q);
        let p = m * state.qd;
        let Some((prev, m_prev)) = self.last.replace((*state, m)) else {
            self.p0 = p;
            return Ok(());
        };
        let n = nominal.inverse_dynamics(&prev.q, &prev.qd, &SVector::zeros());
        let m_dot_qd = (m - m_prev) * prev.qd / dt;
        self.integral += (commanded - n + m_dot_qd + self.residual) * dt;
        // K_o per joint, at most ACTUATOR_OBSERVER_DT_FRACTION / dt (a monotone observer).
        let k_max = nalgebra::convert::<f64, T>(ACTUATOR_OBSERVER_DT_FRACTION) / dt;
        let k = cfg.actuator_observer_rate.map(|x| x.min(k_max));
        let r = (p - self.p0 - self.integral).component_mul(&k);
        if !r.iter().all(|x| x.is_finite()) {
            *self = Self::new();
            return Ok(());
        }
        self.residual = r;
        self.elapsed += dt;
        self.sum += r * dt;
        if self.elapsed < cfg.actuator_window {
            return Ok(());
        }
        let mean = self.sum / self.elapsed;
        let previous = self.previous.replace(mean);
        self.sum = SVector::zeros();
        self.elapsed = T::zero();
        self.fed = self.fed.saturating_add(1);
        // The first windows let the observer settle from r = 0 to the patient's torque.
        let Some(previous) = previous.filter(|_| self.fed > 2) else {
            return Ok(());
        };
        let change = mean - previous;
        let rows = change.iter().zip(cfg.actuator_tolerance.iter()).enumerate();
        for (i, (&c, &tol)) in rows {
            if tol > T::zero() && c.abs() > tol {
                return Err((Check::ActuatorImplausible, i, c));
            }
        }
        Ok(())
    }
}
