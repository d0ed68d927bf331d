//! `exo._core.Controller`: every built-in controller behind one class (exo-sim's run-time
//! `any::Controller`), and user-defined Python controllers wrapped for the simulation loop.

use std::sync::{Mutex, MutexGuard, PoisonError};

use exo_core::StepInputs;
use exo_sim::any::{self, AnyError};
use exo_sim::{ComputedTorqueConfig, Gain, PidConfig, RbfnnDobConfig};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arm::PyArmModel;
use crate::convert::{array, axis_len, describe, scalar, values, values_into, Obj};
use crate::errors::supported;
use crate::errors::{any_err, build_err, core_err, invalid};
use crate::safety::fault_dict;

/// Hidden units of the binding's RBF network (the paper's 128; one source: exo-sim's run-time layer).
pub const UNITS: usize = exo_sim::any::RBF_UNITS;

type Arrays3<'py> = (Obj<'py>, Obj<'py>, Obj<'py>);

/// A controller of exo (construct with the static methods; the Python classes
/// `exo.RbfnnDobController`, `exo.PidController`, `exo.ComputedTorqueController` wrap it).
#[pyclass(name = "Controller", module = "exo._core", skip_from_py_object)]
pub struct PyController {
    /// The controller and its state (a built-in one), behind a lock: a controller is `Send`,
    /// not `Sync` (the methods that take `&mut self` reach it without locking).
    pub inner: Mutex<Box<dyn any::Controller>>,
}

impl PyController {
    /// A controller object around `inner`.
    pub fn new(inner: Box<dyn any::Controller>) -> Self {
        Self { inner: Mutex::new(inner) }
    }

    /// The controller, locked (a poisoned lock, after a panic the guard caught, is taken as is).
    pub fn c(&self) -> MutexGuard<'_, Box<dyn any::Controller>> {
        self.inner.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// The controller, for a method that has `&mut self`.
    pub fn m(&mut self) -> &mut Box<dyn any::Controller> {
        self.inner.get_mut().unwrap_or_else(PoisonError::into_inner)
    }

    fn of(inner: Result<Box<dyn any::Controller>, AnyError>, context: &str) -> PyResult<Self> {
        Ok(Self::new(inner.map_err(|e| any_err(context, e))?))
    }

    fn copy(&self) -> PyResult<Self> {
        Self::of(self.c().boxed_clone(), "copy")
    }

    /// One step with the arguments of `Controller.step` (`cycle_time`: of `step_timed`):
    /// inside a safety layer any reading passes (a bad one latches a fault instead of raising);
    /// otherwise every value is checked. The step runs under the panic guard.
    fn step_of<'py>(
        &mut self,
        py: Python<'py>,
        [t, q, qd, q_ref, qd_ref, qdd_ref, dt]: [&Obj<'py>; 7],
        cycle_time: Option<&Obj<'py>>,
        sequence: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        let n = self.m().joints();
        if self.m().kind() == "safety_layer" {
            let mut tau = vec![0.0; n];
            let real = crate::convert::any_real;
            let (t, dt) = (real("t", t, "s")?, real("dt", dt, "s")?);
            let read = |name: &str, o: &Obj<'py>| crate::safety::reading(name, o, n);
            let (q, qd) = (read("q", q)?, read("qd", qd)?);
            let r = [read("q_ref", q_ref)?, read("qd_ref", qd_ref)?, read("qdd_ref", qdd_ref)?];
            // Any real number: a NaN, negative or huge cycle time is an overrun the watchdog judges.
            let cycle_time = cycle_time.map(|ct| real("cycle_time", ct, "s")).transpose()?;
            let context = if cycle_time.is_some() { "step_timed" } else { "step" };
            let inputs = StepInputs { cycle_time, sequence: sequence_number(sequence)? };
            let c = self.m();
            crate::guard::guard(context, || {
                c.step_safe(t, &q, &qd, [&r[0], &r[1], &r[2]], dt, inputs, &mut tau)
            })?
            .map_err(|e| any_err(context, e))?;
            return Ok(PyArray1::from_vec(py, tau).into_any());
        }
        if cycle_time.is_some() {
            return Err(invalid("step_timed: only a SafetyLayer has a watchdog"));
        }
        if sequence.is_some_and(|s| !s.is_none()) {
            return Err(invalid("sequence: only a SafetyLayer checks a reading's sequence counter"));
        }
        let t = scalar("t", t, "s")?;
        let dt = scalar("dt", dt, "s")?;
        // On the stack (no allocation per step): q, q̇, the reference's three, τ.
        let mut buf = [[0.0; any::MAX_JOINTS]; 6];
        let [q_, qd_, r0, r1, r2, tau] = buf.each_mut().map(|b| b.get_mut(..n).unwrap_or_default());
        for (name, obj, out) in [
            ("q", q, &mut *q_),
            ("qd", qd, &mut *qd_),
            ("q_ref", q_ref, &mut *r0),
            ("qd_ref", qd_ref, &mut *r1),
        ] {
            values_into(name, obj, out)?;
        }
        values_into("qdd_ref", qdd_ref, r2)?;
        let dt = exo_sim::positive("dt", dt, "s").map_err(invalid)?;
        let c = self.m();
        crate::guard::guard("step", || c.step(t, q_, qd_, [r0, r1, r2], dt, tau))?
            .map_err(|e| any_err("step", e))?;
        Ok(PyArray1::from_slice(py, tau).into_any())
    }
}

/// A gain as given (a number, or an array of one value per joint); exo-sim checks its length
/// and range.
pub fn gain(name: &str, obj: &Obj<'_>) -> PyResult<Gain> {
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(Gain::Scalar(x));
    }
    let n = axis_len(name, obj, 0).map_err(|_| {
        invalid(format!("{name}: expected a number or a 1-D array of numbers, got {}", describe(obj)))
    })?;
    Ok(Gain::PerJoint(array(name, obj, &[n])?))
}

#[pymethods]
impl PyController {
    /// The paper's controller, eq. (58), for the joints of `nominal`. Gains are scalars or (n,)
    /// arrays. With `device` (the device-alone model) and `mode` (`(name, params)`, crate
    /// `modes`) it runs inside exo-core's `ModalController` (switch rate `rate_limit` N·m/s).
    #[staticmethod]
    #[pyo3(signature = (nominal, lam, k_obs, k_l, alpha, xi, sigma, centers, widths, inputs, use_rbf, use_observer, observer_sign, saturate, delay_compensation, device=None, mode=None, rate_limit=None))]
    #[allow(clippy::too_many_arguments)]
    fn rbfnn_dob(
        nominal: PyRef<'_, PyArmModel>,
        lam: &Obj<'_>,
        k_obs: &Obj<'_>,
        k_l: &Obj<'_>,
        alpha: &Obj<'_>,
        xi: &Obj<'_>,
        sigma: f64,
        centers: Option<&Obj<'_>>,
        widths: Option<&Obj<'_>>,
        inputs: &str,
        use_rbf: bool,
        use_observer: bool,
        observer_sign: &str,
        saturate: bool,
        delay_compensation: usize,
        device: Option<PyRef<'_, PyArmModel>>,
        mode: Option<&Obj<'_>>,
        rate_limit: Option<&Obj<'_>>,
    ) -> PyResult<Self> {
        let sign = exo_sim::observer_sign(observer_sign).map_err(build_err)?;
        let centers = match centers {
            Some(obj) => {
                let shape = [axis_len("centers", obj, 0)?, axis_len("centers", obj, 1)?];
                Some((array("centers", obj, &shape)?, shape))
            }
            None => None,
        };
        let cfg = RbfnnDobConfig {
            lam: gain("lam", lam)?,
            k_obs: gain("k_obs", k_obs)?,
            k_l: gain("k_l", k_l)?,
            alpha: gain("alpha", alpha)?,
            xi: gain("xi", xi)?,
            sigma,
            centers,
            widths: widths.map(|w| gain("widths", w)).transpose()?,
            input: exo_sim::rbf_input(inputs).map_err(build_err)?,
            use_rbf,
            use_observer,
            sign,
            saturate,
            delay_compensation,
        };
        if let Some(device) = device {
            let mode = mode.map(crate::modes::mode_spec).transpose()?.unwrap_or(any::ModeSpec::Tracking);
            let rate = rate_limit.map(|r| values("rate_limit", r, nominal.joints())).transpose()?;
            let c = any::modal_controller(
                &cfg,
                nominal.arm.as_ref(),
                device.arm.as_ref(),
                &mode,
                rate.as_deref(),
            );
            return Self::of(c, "rbfnn_dob");
        }
        Self::of(any::controller(&any::ControllerSpec::RbfnnDob(cfg), nominal.arm.as_ref()), "rbfnn_dob")
    }

    /// The rehabilitation mode as `(name, params)`, or None for a controller without modes.
    #[getter]
    fn mode<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, pyo3::types::PyTuple>>> {
        self.mode_of(py)
    }

    /// Switches the rehabilitation mode (`(name, params)`) bumplessly.
    fn set_mode(&mut self, mode: &Obj<'_>) -> PyResult<()> {
        self.set_mode_to(mode)
    }

    /// The patient-effort estimate τ̂_h of the last step (n,), N·m, or None without modes.
    #[getter]
    fn effort<'py>(&self, py: Python<'py>) -> Option<Obj<'py>> {
        self.effort_of(py)
    }

    /// PID τ = Kp e + Ki ∫e + Kd ė with e = q_d − q for `n_joints` joints; gains scalars or
    /// (n_joints,) arrays (≥ 0).
    #[staticmethod]
    fn pid(n_joints: usize, kp: &Obj<'_>, ki: &Obj<'_>, kd: &Obj<'_>) -> PyResult<Self> {
        let cfg = PidConfig { kp: gain("kp", kp)?, ki: gain("ki", ki)?, kd: gain("kd", kd)? };
        Self::of(any::pid(&cfg, supported("n_joints", n_joints)?), "pid")
    }

    /// Tuned PID gains by pole placement on the nominal diagonal inertia at `q0`: (kp, ki, kd).
    #[staticmethod]
    fn pid_tuned_gains<'py>(
        py: Python<'py>,
        nominal: PyRef<'_, PyArmModel>,
        q0: &Obj<'py>,
        omega: f64,
        extra_damping: f64,
    ) -> PyResult<Arrays3<'py>> {
        let q0 = values("q0", q0, nominal.joints())?;
        let [kp, ki, kd] = any::tuned_pid_gains(nominal.arm.as_ref(), &q0, omega, extra_damping)
            .map_err(|e| any_err("pid_tuned_gains", e))?;
        let arr = |v: Vec<f64>| PyArray1::from_vec(py, v).into_any();
        Ok((arr(kp), arr(ki), arr(kd)))
    }

    /// Computed-torque control on the nominal model: τ = ID(q, q̇, q̈_d + Kd ė + Kp e + Ki ∫e) + D ė.
    #[staticmethod]
    fn computed_torque(
        nominal: PyRef<'_, PyArmModel>,
        kp: &Obj<'_>,
        ki: &Obj<'_>,
        kd: &Obj<'_>,
        damping: &Obj<'_>,
    ) -> PyResult<Self> {
        let cfg = ComputedTorqueConfig {
            kp: gain("kp", kp)?,
            ki: gain("ki", ki)?,
            kd: gain("kd", kd)?,
            damping: gain("damping", damping)?,
        };
        Self::of(
            any::controller(&any::ControllerSpec::ComputedTorque(cfg), nominal.arm.as_ref()),
            "computed_torque",
        )
    }

    /// One control step: the torque τ_c (n,), N·m. `sequence` (a safety layer only): the
    /// reading's sequence counter, which must advance with every reading.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (t, q, qd, q_ref, qd_ref, qdd_ref, dt, sequence=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: &Obj<'py>,
        q: &Obj<'py>,
        qd: &Obj<'py>,
        q_ref: &Obj<'py>,
        qd_ref: &Obj<'py>,
        qdd_ref: &Obj<'py>,
        dt: &Obj<'py>,
        sequence: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        self.step_of(py, [t, q, qd, q_ref, qd_ref, qdd_ref, dt], None, sequence)
    }

    /// Back to the initial state (weights, observer, integral).
    fn reset(&mut self) {
        self.m().reset()
    }

    /// `controller` inside the safety layer; `thresholds` maps names to values (None keeps the
    /// default derived from `nominal`). See `exo.SafetyLayer`.
    #[staticmethod]
    #[pyo3(signature = (controller, nominal, thresholds=None))]
    fn safety_layer(
        controller: PyRef<'_, PyController>,
        nominal: PyRef<'_, PyArmModel>,
        thresholds: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let (n, given) = (nominal.joints(), controller.c().joints());
        if n != given {
            return Err(crate::errors::mismatch("controller", "a controller", given, n));
        }
        if controller.c().kind() == "safety_layer" {
            return Err(invalid(
                "controller: expected a controller that is not already inside a SafetyLayer",
            ));
        }
        let thresholds = crate::safety::thresholds(thresholds, n)?;
        Self::of(controller.c().safety_layer(nominal.arm.as_ref(), &thresholds), "SafetyLayer")
    }

    /// As `step`, feeding the watchdog with the measured duration of the previous cycle, s.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (t, q, qd, q_ref, qd_ref, qdd_ref, dt, cycle_time, sequence=None))]
    fn step_timed<'py>(
        &mut self,
        py: Python<'py>,
        t: &Obj<'py>,
        q: &Obj<'py>,
        qd: &Obj<'py>,
        q_ref: &Obj<'py>,
        qd_ref: &Obj<'py>,
        qdd_ref: &Obj<'py>,
        dt: &Obj<'py>,
        cycle_time: &Obj<'py>,
        sequence: Option<&Obj<'py>>,
    ) -> PyResult<Obj<'py>> {
        self.step_of(py, [t, q, qd, q_ref, qd_ref, qdd_ref, dt], Some(cycle_time), sequence)
    }

    /// Tightens the safety layer's thresholds (`thresholds` as for `safety_layer`); loosening
    /// a limit raises and changes nothing.
    fn set_config(&mut self, thresholds: &Bound<'_, PyDict>) -> PyResult<()> {
        if self.m().kind() != "safety_layer" {
            return Err(invalid("set_config: only a SafetyLayer has thresholds"));
        }
        let thresholds = crate::safety::thresholds(Some(thresholds), self.m().joints())?;
        self.m().set_thresholds(&thresholds).map_err(|e| any_err("set_config", e))
    }

    /// Per joint, whether the safe state trusts the (position, velocity) readings, or None.
    #[getter]
    fn trusted(&self) -> Option<(Vec<bool>, Vec<bool>)> {
        self.c().safety().map(|s| s.trusted)
    }

    /// The first sensor failure seen while the fault was latched, as a dict, or None.
    #[getter]
    fn hold_fault<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.c().safety().and_then(|s| s.hold_fault).map(|f| fault_dict(py, &f)).transpose()
    }

    /// Whether the device should engage its brake (a safety layer with `brake=True` and a
    /// latched fault).
    #[getter]
    fn brake(&self) -> bool {
        self.c().safety().is_some_and(|s| s.brake)
    }

    /// Chatter warnings of a safety layer since reset (0 otherwise).
    #[getter]
    fn chatter_warnings(&self) -> u64 {
        self.c().safety().map_or(0, |s| s.chatter_warnings)
    }

    /// A full copy (the Rust state is cloned, nothing is shared).
    fn __copy__(&self) -> PyResult<Self> {
        self.copy()
    }

    /// A full copy (the Rust state is cloned, nothing is shared).
    fn __deepcopy__(&self, _memo: &Obj<'_>) -> PyResult<Self> {
        self.copy()
    }

    /// The latched fault of a safety layer as a dict, or None.
    #[getter]
    fn fault<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.c().safety().and_then(|s| s.fault).map(|f| fault_dict(py, &f)).transpose()
    }

    /// Clears the latched fault of a safety layer if the guarded conditions hold, resetting the
    /// wrapped controller's adaptive states unless `keep_adaptation` (no-op without a layer);
    /// raises naming the reason when refused.
    #[pyo3(signature = (keep_adaptation=None))]
    fn clear_fault(&mut self, keep_adaptation: Option<&Obj<'_>>) -> PyResult<()> {
        let keep = match keep_adaptation {
            None => false,
            Some(k) if k.is_none() => false,
            Some(k) if k.is_instance_of::<pyo3::types::PyBool>() => k.extract::<bool>()?,
            Some(k) => {
                return Err(invalid(format!(
                    "keep_adaptation: expected True or False, got {}",
                    crate::convert::describe(k)
                )))
            }
        };
        let adaptation = if keep { exo_core::Adaptation::Keep } else { exo_core::Adaptation::Reset };
        self.m().clear_fault(adaptation).map_err(|e| any_err("clear_fault", e))
    }

    /// The safety layer's thresholds as a dict, or None.
    fn safety_config<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.c().safety().map(|s| crate::safety::config_dict(py, s.config)).transpose()
    }

    /// (saturated steps, envelope steps) of a safety layer since reset, or None.
    #[getter]
    fn safety_counters(&self) -> Option<(u64, u64)> {
        self.c().safety().map(|s| s.counters)
    }

    /// A copy of the controller inside a safety layer (None otherwise).
    fn wrapped(&self) -> PyResult<Option<PyController>> {
        Ok(self.c().wrapped().map(PyController::new))
    }

    /// Bounded adaptation of the RBFNN controller: ‖ω̂_j‖ ≤ weight_bound_j and
    /// |Q̂_j| ≤ disturbance_bound_j (N·m); None disables a bound.
    #[pyo3(signature = (weight_bound=None, disturbance_bound=None))]
    fn set_adaptation_bounds(
        &mut self,
        weight_bound: Option<&Obj<'_>>,
        disturbance_bound: Option<&Obj<'_>>,
    ) -> PyResult<()> {
        let n = self.m().joints();
        let (w, q) = (
            crate::safety::bound("weight_bound", weight_bound, n)?,
            crate::safety::bound("disturbance_bound", disturbance_bound, n)?,
        );
        match self.m().set_adaptation_bounds(w.as_deref(), q.as_deref()) {
            Ok(true) => Ok(()),
            Ok(false) => {
                Err(invalid("set_adaptation_bounds: only the RBFNN controller has adaptation bounds"))
            }
            Err((name, e)) => Err(core_err(name, e)),
        }
    }

    /// Steps since reset in which the RBFNN controller's (weight, disturbance) bound was reached,
    /// or None for controllers without adaptation.
    #[getter]
    fn bound_hits(&self) -> Option<(u64, u64)> {
        self.c().bound_hits()
    }

    /// "rbfnn_dob", "pid" or "computed_torque".
    #[getter]
    fn kind(&self) -> &'static str {
        self.c().kind()
    }

    /// The number of joints.
    #[getter]
    fn n_joints(&self) -> usize {
        self.c().joints()
    }

    /// Q̂ of the last step (n,), N·m, or None for controllers without observer.
    #[getter]
    fn disturbance_estimate<'py>(&self, py: Python<'py>) -> Option<Obj<'py>> {
        self.c().internals().map(|(q_hat, _)| PyArray1::from_vec(py, q_hat).into_any())
    }

    /// z = Λe + ė of the last step (n,), or None.
    #[getter]
    fn z<'py>(&self, py: Python<'py>) -> Option<Obj<'py>> {
        self.c().internals().map(|(_, z)| PyArray1::from_vec(py, z).into_any())
    }

    /// ω̂ as (units, joints), or None.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Option<Obj<'py>>> {
        let n = self.c().joints();
        let Some(c) = self.c().network() else { return Ok(None) };
        Ok(Some(PyArray1::from_vec(py, c.weights).reshape([c.units, n])?.into_any()))
    }

    /// RBF centres as (units, inputs), or None.
    #[getter]
    fn centers<'py>(&self, py: Python<'py>) -> PyResult<Option<Obj<'py>>> {
        let Some(c) = self.c().network() else { return Ok(None) };
        Ok(Some(PyArray1::from_vec(py, c.centers).reshape([c.units, c.inputs])?.into_any()))
    }

    /// The delay compensation d of the RBFNN controller (control periods), or None.
    #[getter]
    fn delay_compensation(&self) -> Option<usize> {
        self.c().delay_compensation()
    }

    /// RBF widths σ_i (units,), or None.
    #[getter]
    fn widths<'py>(&self, py: Python<'py>) -> Option<Obj<'py>> {
        self.c().network().map(|c| PyArray1::from_vec(py, c.widths).into_any())
    }

    /// The gains as a dict of (n,) arrays (and scalar sigma).
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let gains = self.c().gains().ok_or_else(|| invalid("gains: a custom controller has none"))?;
        crate::fit::gains_dict(py, gains)
    }
}

/// The optional sequence counter of a reading: an integer 0 ≤ n < 2⁶⁴, or None.
fn sequence_number(sequence: Option<&Obj<'_>>) -> PyResult<Option<u64>> {
    match sequence {
        None => Ok(None),
        Some(s) if s.is_none() => Ok(None),
        Some(s) => {
            let bad = || {
                invalid(format!(
                    "sequence: expected an integer from 0 to 2**64 - 1 (the reading's counter), got {}",
                    crate::convert::describe(s)
                ))
            };
            if s.is_instance_of::<pyo3::types::PyBool>() || s.is_instance_of::<pyo3::types::PyFloat>() {
                return Err(bad());
            }
            s.extract::<u64>().map(Some).map_err(|_| bad())
        }
    }
}
