//! `exo._core.Controller`: every built-in controller behind one class, and user-defined
//! Python controllers wrapped for the simulation loop.

use exo_core::{
    ComputedTorque, ComputedTorqueGains, Controller, Error, ObserverSign, Pid, PidGains, RbfInput, RbfnnDob,
    RbfnnDobGains, Reference, SMatrix, SVector, State, StepInputs,
};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;

use crate::arm::{PyArmModel, JOINTS};
use crate::convert::{array, finite, scalar, scalar_or_vector, to_py1, vector};
use crate::errors::{core_err, invalid};

/// Hidden units of the binding's RBF network (the paper's 128).
pub const UNITS: usize = 128;

type V = SVector<f64, JOINTS>;
type Arrays3<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);
/// The controller with a 4-input network (x = q).
pub type RbfQ = RbfnnDob<f64, JOINTS, JOINTS, UNITS>;
/// The controller with an 8-input network (x = [q; q̇] or [e; ė]).
pub type RbfX = RbfnnDob<f64, JOINTS, { 2 * JOINTS }, UNITS>;

/// One of the built-in controllers (exo-sim's, at the binding's joint count).
pub type Builtin = exo_sim::BuiltinController<JOINTS>;

/// A controller of exo (construct with the static methods; the Python classes
/// `exo.RbfnnDobController`, `exo.PidController`, `exo.ComputedTorqueController` wrap it).
#[pyclass(name = "Controller", module = "exo._core", skip_from_py_object)]
pub struct PyController {
    /// The controller and its state.
    pub inner: Builtin,
}

fn parse_input(inputs: &str) -> PyResult<RbfInput> {
    match inputs {
        "q" => Ok(RbfInput::Q),
        "q_qd" => Ok(RbfInput::QQd),
        "e_ed" => Ok(RbfInput::EEd),
        other => Err(invalid(format!("inputs: expected one of 'q', 'q_qd', 'e_ed', got {other:?}"))),
    }
}

fn build_rbf<const IN: usize>(
    nominal: &PyArmModel,
    gains: RbfnnDobGains<f64, JOINTS>,
    input: RbfInput,
    centers: Option<&Bound<'_, PyAny>>,
    widths: Option<&Bound<'_, PyAny>>,
) -> PyResult<RbfnnDob<f64, JOINTS, IN, UNITS>> {
    let ctx = "RbfnnDobController";
    let mut c = RbfnnDob::<f64, JOINTS, IN, UNITS>::with_default_network(nominal.chain, gains, input)
        .map_err(|e| core_err(ctx, e))?;
    if centers.is_some() || widths.is_some() {
        let net = c.network();
        let centers = match centers {
            // Python gives (units, inputs), one row per unit; the core stores one column per unit.
            Some(obj) => {
                let v = array("centers", obj, &[UNITS, IN])?;
                SMatrix::<f64, IN, UNITS>::from_fn(|i, h| v.get(h * IN + i).copied().unwrap_or(0.0))
            }
            None => *net.centers(),
        };
        let widths = match widths {
            Some(obj) => {
                let w: SVector<f64, UNITS> = if let Ok(x) = obj.extract::<f64>() {
                    SVector::repeat(finite("widths", x)?)
                } else {
                    SVector::from_row_slice(&array("widths", obj, &[UNITS])?)
                };
                if let Some((i, x)) = w.iter().enumerate().find(|(_, x)| **x <= 0.0) {
                    return Err(invalid(format!("widths: expected every width > 0, got {x} at index {i}")));
                }
                w
            }
            None => *net.widths(),
        };
        c.set_centers_widths(centers, widths).map_err(|e| core_err(ctx, e))?;
    }
    Ok(c)
}

fn positive_vec(name: &str, obj: &Bound<'_, PyAny>, allow_zero: bool) -> PyResult<V> {
    let v = scalar_or_vector::<JOINTS>(name, obj)?;
    if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| if allow_zero { **x < 0.0 } else { **x <= 0.0 })
    {
        let want = if allow_zero { ">= 0" } else { "> 0" };
        return Err(invalid(format!("{name}: expected every value {want}, got {x} at joint {i}")));
    }
    Ok(v)
}

#[pymethods]
impl PyController {
    /// The paper's controller, eq. (58). Gains are scalars or (4,) arrays.
    #[staticmethod]
    #[pyo3(signature = (nominal, lam, k_obs, k_l, alpha, xi, sigma, centers, widths, inputs, use_rbf, use_observer, observer_sign, saturate))]
    #[allow(clippy::too_many_arguments)]
    fn rbfnn_dob(
        nominal: PyRef<'_, PyArmModel>,
        lam: &Bound<'_, PyAny>,
        k_obs: &Bound<'_, PyAny>,
        k_l: &Bound<'_, PyAny>,
        alpha: &Bound<'_, PyAny>,
        xi: &Bound<'_, PyAny>,
        sigma: f64,
        centers: Option<&Bound<'_, PyAny>>,
        widths: Option<&Bound<'_, PyAny>>,
        inputs: &str,
        use_rbf: bool,
        use_observer: bool,
        observer_sign: &str,
        saturate: bool,
    ) -> PyResult<Self> {
        let gains = RbfnnDobGains {
            lambda: positive_vec("lam", lam, false)?,
            k_obs: positive_vec("k_obs", k_obs, false)?,
            k_l: positive_vec("k_l", k_l, false)?,
            alpha: positive_vec("alpha", alpha, false)?,
            xi: positive_vec("xi", xi, false)?,
            sigma: {
                let s = finite("sigma", sigma)?;
                if s < 0.0 {
                    return Err(invalid(format!("sigma: expected a number >= 0, got {s}")));
                }
                s
            },
        };
        let sign = match observer_sign {
            "corrected" => ObserverSign::Corrected,
            "printed" => ObserverSign::Printed,
            other => {
                return Err(invalid(format!(
                    "observer_sign: expected 'corrected' or 'printed', got {other:?}"
                )))
            }
        };
        let input = parse_input(inputs)?;
        let inner: Box<dyn exo_sim::AdaptiveController<JOINTS>> = match input {
            RbfInput::Q => {
                let mut c: RbfQ = build_rbf(&nominal, gains, input, centers, widths)?;
                configure(&mut c, use_rbf, use_observer, sign, saturate);
                Box::new(c)
            }
            _ => {
                let mut c: RbfX = build_rbf(&nominal, gains, input, centers, widths)?;
                configure(&mut c, use_rbf, use_observer, sign, saturate);
                Box::new(c)
            }
        };
        Ok(Self { inner: Builtin::RbfnnDob(inner) })
    }

    /// PID τ = Kp e + Ki ∫e + Kd ė with e = q_d − q; gains scalars or (4,) arrays (≥ 0).
    #[staticmethod]
    fn pid(kp: &Bound<'_, PyAny>, ki: &Bound<'_, PyAny>, kd: &Bound<'_, PyAny>) -> PyResult<Self> {
        let gains = PidGains {
            kp: positive_vec("kp", kp, true)?,
            ki: positive_vec("ki", ki, true)?,
            kd: positive_vec("kd", kd, true)?,
        };
        Ok(Self { inner: Builtin::Pid(Pid::new(gains).map_err(|e| core_err("PidController", e))?) })
    }

    /// Tuned PID gains by pole placement on the nominal diagonal inertia at `q0`: (kp, ki, kd).
    #[staticmethod]
    fn pid_tuned_gains<'py>(
        py: Python<'py>,
        nominal: PyRef<'_, PyArmModel>,
        q0: &Bound<'py, PyAny>,
        omega: f64,
        extra_damping: f64,
    ) -> PyResult<Arrays3<'py>> {
        let q0 = vector::<JOINTS>("q0", q0)?;
        if !(omega.is_finite() && omega > 0.0) {
            return Err(invalid(format!("omega: expected a finite number > 0 rad/s, got {omega}")));
        }
        if !(extra_damping.is_finite() && extra_damping >= 0.0) {
            return Err(invalid(format!(
                "extra_damping: expected a finite number >= 0 N·m·s/rad, got {extra_damping}"
            )));
        }
        let g = PidGains::tuned(&nominal.chain, &q0, omega, extra_damping)
            .map_err(|e| core_err("PidController.tuned", e))?;
        Ok((to_py1(py, &g.kp), to_py1(py, &g.ki), to_py1(py, &g.kd)))
    }

    /// Computed-torque control on the nominal model: τ = ID(q, q̇, q̈_d + Kd ė + Kp e + Ki ∫e) + D ė.
    #[staticmethod]
    fn computed_torque(
        nominal: PyRef<'_, PyArmModel>,
        kp: &Bound<'_, PyAny>,
        ki: &Bound<'_, PyAny>,
        kd: &Bound<'_, PyAny>,
        damping: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let gains = ComputedTorqueGains {
            kp: positive_vec("kp", kp, true)?,
            ki: positive_vec("ki", ki, true)?,
            kd: positive_vec("kd", kd, true)?,
            damping: positive_vec("damping", damping, true)?,
        };
        let c =
            ComputedTorque::new(nominal.chain, gains).map_err(|e| core_err("ComputedTorqueController", e))?;
        Ok(Self { inner: Builtin::ComputedTorque(c) })
    }

    /// One control step: the torque τ_c (4,), N·m. `sequence` (a safety layer only): the
    /// reading's sequence counter, which must advance with every reading.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (t, q, qd, q_ref, qd_ref, qdd_ref, dt, sequence=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        q_ref: &Bound<'py, PyAny>,
        qd_ref: &Bound<'py, PyAny>,
        qdd_ref: &Bound<'py, PyAny>,
        dt: &Bound<'py, PyAny>,
        sequence: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        if let Builtin::Safe(l) = &mut self.inner {
            let (t, state, reference, dt) = safe_inputs(t, q, qd, q_ref, qd_ref, qdd_ref, dt)?;
            let inputs = StepInputs { cycle_time: None, sequence: sequence_number(sequence)? };
            let tau = crate::guard::guard("step", || l.step_with(t, &state, &reference, dt, inputs))?
                .map_err(|e| core_err("step", e))?;
            return Ok(to_py1(py, &tau));
        }
        if sequence.is_some_and(|s| !s.is_none()) {
            return Err(invalid("sequence: only a SafetyLayer checks a reading's sequence counter"));
        }
        let t = scalar("t", t, "s")?;
        let dt = scalar("dt", dt, "s")?;
        let state = State { q: vector::<JOINTS>("q", q)?, qd: vector::<JOINTS>("qd", qd)? };
        let reference = Reference {
            q: vector::<JOINTS>("q_ref", q_ref)?,
            qd: vector::<JOINTS>("qd_ref", qd_ref)?,
            qdd: vector::<JOINTS>("qdd_ref", qdd_ref)?,
        };
        if dt <= 0.0 {
            return Err(invalid(format!("dt: expected a finite number > 0 s, got {dt}")));
        }
        let tau = crate::guard::guard("step", || self.inner.step(t, &state, &reference, dt))?
            .map_err(|e| core_err("step", e))?;
        Ok(to_py1(py, &tau))
    }

    /// Back to the initial state (weights, observer, integral).
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// `controller` inside the safety layer; `thresholds` maps names to values (None keeps the
    /// default derived from `nominal`). See `exo.SafetyLayer`.
    #[staticmethod]
    #[pyo3(signature = (controller, nominal, thresholds=None))]
    fn safety_layer(
        controller: PyRef<'_, PyController>,
        nominal: PyRef<'_, PyArmModel>,
        thresholds: Option<&Bound<'_, pyo3::types::PyDict>>,
    ) -> PyResult<Self> {
        Ok(Self { inner: crate::safety::wrap(&controller, &nominal, thresholds)? })
    }

    /// As `step`, feeding the watchdog with the measured duration of the previous cycle, s.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (t, q, qd, q_ref, qd_ref, qdd_ref, dt, cycle_time, sequence=None))]
    fn step_timed<'py>(
        &mut self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        q_ref: &Bound<'py, PyAny>,
        qd_ref: &Bound<'py, PyAny>,
        qdd_ref: &Bound<'py, PyAny>,
        dt: &Bound<'py, PyAny>,
        cycle_time: &Bound<'py, PyAny>,
        sequence: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let Builtin::Safe(l) = &mut self.inner else {
            return Err(invalid("step_timed: only a SafetyLayer has a watchdog"));
        };
        let (t, state, reference, dt) = safe_inputs(t, q, qd, q_ref, qd_ref, qdd_ref, dt)?;
        // Any real number: a NaN, negative or huge cycle time is an overrun the watchdog judges.
        let cycle_time = crate::convert::any_real("cycle_time", cycle_time, "s")?;
        let inputs = StepInputs { cycle_time: Some(cycle_time), sequence: sequence_number(sequence)? };
        let tau = crate::guard::guard("step_timed", || l.step_with(t, &state, &reference, dt, inputs))?
            .map_err(|e| core_err("step_timed", e))?;
        Ok(to_py1(py, &tau))
    }

    /// Tightens the safety layer's thresholds (`thresholds` as for `safety_layer`); loosening
    /// a limit raises and changes nothing.
    fn set_config(&mut self, thresholds: &Bound<'_, pyo3::types::PyDict>) -> PyResult<()> {
        crate::safety::set_config(&mut self.inner, thresholds)
    }

    /// Per joint, whether the safe state trusts the (position, velocity) readings, or None.
    #[getter]
    fn trusted(&self) -> Option<(Vec<bool>, Vec<bool>)> {
        match &self.inner {
            Builtin::Safe(l) => {
                let (p, v) = l.trusted();
                Some((p.to_vec(), v.to_vec()))
            }
            _ => None,
        }
    }

    /// The first sensor failure seen while the fault was latched, as a dict, or None.
    #[getter]
    fn hold_fault<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, pyo3::types::PyDict>>> {
        match &self.inner {
            Builtin::Safe(l) => l.hold_fault().map(|f| crate::safety::fault_dict(py, &f)).transpose(),
            _ => Ok(None),
        }
    }

    /// Whether the device should engage its brake (a safety layer with `brake=True` and a
    /// latched fault).
    #[getter]
    fn brake(&self) -> bool {
        matches!(&self.inner, Builtin::Safe(l) if l.brake())
    }

    /// Chatter warnings of a safety layer since reset (0 otherwise).
    #[getter]
    fn chatter_warnings(&self) -> u64 {
        match &self.inner {
            Builtin::Safe(l) => l.chatter_warnings(),
            _ => 0,
        }
    }

    /// A full copy (the Rust state is cloned, nothing is shared).
    fn __copy__(&self) -> Self {
        Self { inner: self.inner.clone() }
    }

    /// A full copy (the Rust state is cloned, nothing is shared).
    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        Self { inner: self.inner.clone() }
    }

    /// The latched fault of a safety layer as a dict, or None.
    #[getter]
    fn fault<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, pyo3::types::PyDict>>> {
        match &self.inner {
            Builtin::Safe(l) => l.fault().map(|f| crate::safety::fault_dict(py, &f)).transpose(),
            _ => Ok(None),
        }
    }

    /// Clears the latched fault of a safety layer if the guarded conditions hold, resetting the
    /// wrapped controller's adaptive states unless `keep_adaptation` (no-op without a layer);
    /// raises naming the reason when refused.
    #[pyo3(signature = (keep_adaptation=None))]
    fn clear_fault(&mut self, keep_adaptation: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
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
        if let Builtin::Safe(l) = &mut self.inner {
            l.clear_fault(adaptation).map_err(|e| core_err("clear_fault", e))?;
        }
        Ok(())
    }

    /// The safety layer's thresholds as a dict, or None.
    fn safety_config<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, pyo3::types::PyDict>>> {
        match &self.inner {
            Builtin::Safe(l) => crate::safety::config_dict(py, l.config()).map(Some),
            _ => Ok(None),
        }
    }

    /// (saturated steps, envelope steps) of a safety layer since reset, or None.
    #[getter]
    fn safety_counters(&self) -> Option<(u64, u64)> {
        match &self.inner {
            Builtin::Safe(l) => Some((l.saturated_steps(), l.envelope_steps())),
            _ => None,
        }
    }

    /// A copy of the controller inside a safety layer (None otherwise).
    fn wrapped(&self) -> Option<PyController> {
        match &self.inner {
            Builtin::Safe(l) => Some(PyController { inner: l.inner().clone() }),
            _ => None,
        }
    }

    /// Bounded adaptation of the RBFNN controller: ‖ω̂_j‖ ≤ weight_bound_j and
    /// |Q̂_j| ≤ disturbance_bound_j (N·m); None disables a bound.
    #[pyo3(signature = (weight_bound=None, disturbance_bound=None))]
    fn set_adaptation_bounds(
        &mut self,
        weight_bound: Option<&Bound<'_, PyAny>>,
        disturbance_bound: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        crate::safety::set_bounds(&mut self.inner, weight_bound, disturbance_bound)
    }

    /// Steps since reset in which the RBFNN controller's (weight, disturbance) bound was reached,
    /// or None for controllers without adaptation.
    #[getter]
    fn bound_hits(&self) -> Option<(u64, u64)> {
        crate::safety::bound_hits(&self.inner)
    }

    /// "rbfnn_dob", "pid" or "computed_torque".
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind()
    }

    /// Q̂ of the last step (4,), N·m, or None for controllers without observer.
    #[getter]
    fn disturbance_estimate<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.internals().map(|i| to_py1(py, &i.disturbance_estimate))
    }

    /// z = Λe + ė of the last step (4,), or None.
    #[getter]
    fn z<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner.internals().map(|i| to_py1(py, &i.z))
    }

    /// ω̂ as (units, joints), or None.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, numpy::PyArray2<f64>>>> {
        let Builtin::RbfnnDob(c) = &self.inner else { return Ok(None) };
        Ok(Some(PyArray1::from_vec(py, c.weights()).reshape([c.units(), JOINTS])?))
    }

    /// RBF centres as (units, inputs), or None.
    #[getter]
    fn centers<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, numpy::PyArray2<f64>>>> {
        let Builtin::RbfnnDob(c) = &self.inner else { return Ok(None) };
        Ok(Some(PyArray1::from_vec(py, c.centers()).reshape([c.units(), c.inputs()])?))
    }

    /// RBF widths σ_i (units,), or None.
    #[getter]
    fn widths<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        match &self.inner {
            Builtin::RbfnnDob(c) => Some(PyArray1::from_vec(py, c.widths())),
            _ => None,
        }
    }

    /// The gains as a dict of (4,) arrays (and scalar sigma).
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let d = pyo3::types::PyDict::new(py);
        fn rbf<'py>(
            py: Python<'py>,
            d: &Bound<'py, pyo3::types::PyDict>,
            c: &dyn exo_sim::AdaptiveController<JOINTS>,
        ) -> PyResult<()> {
            let g = c.gains();
            d.set_item("lam", to_py1(py, &g.lambda))?;
            d.set_item("k_obs", to_py1(py, &g.k_obs))?;
            d.set_item("k_l", to_py1(py, &g.k_l))?;
            d.set_item("alpha", to_py1(py, &g.alpha))?;
            d.set_item("xi", to_py1(py, &g.xi))?;
            d.set_item("sigma", g.sigma)?;
            Ok(())
        }
        match &self.inner {
            Builtin::RbfnnDob(c) => rbf(py, &d, c.as_ref())?,
            Builtin::Pid(c) => {
                let g = c.gains();
                d.set_item("kp", to_py1(py, &g.kp))?;
                d.set_item("ki", to_py1(py, &g.ki))?;
                d.set_item("kd", to_py1(py, &g.kd))?;
            }
            Builtin::ComputedTorque(c) => {
                let g = c.gains();
                d.set_item("kp", to_py1(py, &g.kp))?;
                d.set_item("ki", to_py1(py, &g.ki))?;
                d.set_item("kd", to_py1(py, &g.kd))?;
                d.set_item("damping", to_py1(py, &g.damping))?;
            }
            Builtin::Safe(l) => {
                let inner = PyController { inner: l.inner().clone() };
                return inner.gains(py);
            }
        }
        Ok(d)
    }
}

fn configure<const IN: usize>(
    c: &mut RbfnnDob<f64, JOINTS, IN, UNITS>,
    use_rbf: bool,
    use_observer: bool,
    sign: ObserverSign,
    saturate: bool,
) {
    c.set_use_rbf(use_rbf);
    c.set_use_observer(use_observer);
    c.set_observer_sign(sign);
    c.set_saturation(saturate);
}

/// A Python object with `step(t, q, qd, q_ref, qd_ref, qdd_ref, dt)` and `reset()`, driven from
/// the Rust loop (with the GIL). A Python exception is kept and re-raised after the run.
pub struct PyCallbackController {
    /// The object.
    pub obj: Py<PyAny>,
    /// The first exception it raised.
    pub error: Option<PyErr>,
}

impl exo_sim::CustomController<JOINTS> for PyCallbackController {
    fn needs_gil(&self) -> bool {
        true
    }

    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
}

impl Controller<f64, JOINTS> for PyCallbackController {
    fn reset(&mut self) {
        let r = Python::attach(|py| self.obj.bind(py).call_method0("reset").map(|_| ()));
        if let Err(e) = r {
            self.error.get_or_insert(e);
        }
    }

    fn step(
        &mut self,
        t: f64,
        s: &State<f64, JOINTS>,
        r: &Reference<f64, JOINTS>,
        dt: f64,
    ) -> Result<V, Error> {
        let out = Python::attach(|py| -> PyResult<V> {
            let args = (
                t,
                to_py1(py, &s.q),
                to_py1(py, &s.qd),
                to_py1(py, &r.q),
                to_py1(py, &r.qd),
                to_py1(py, &r.qdd),
                dt,
            );
            let tau = self.obj.bind(py).call_method1("step", args)?;
            vector::<JOINTS>("controller.step() return value", &tau)
        });
        out.map_err(|e| {
            self.error.get_or_insert(e);
            Error::NonFiniteOutput
        })
    }
}

/// The inputs of a safety layer's step: t and dt any real number (NaN included: the layer
/// judges them), readings of any float values; only types and shapes are refused.
#[allow(clippy::type_complexity)]
fn safe_inputs(
    t: &Bound<'_, PyAny>,
    q: &Bound<'_, PyAny>,
    qd: &Bound<'_, PyAny>,
    q_ref: &Bound<'_, PyAny>,
    qd_ref: &Bound<'_, PyAny>,
    qdd_ref: &Bound<'_, PyAny>,
    dt: &Bound<'_, PyAny>,
) -> PyResult<(f64, State<f64, JOINTS>, Reference<f64, JOINTS>, f64)> {
    let real = crate::convert::any_real;
    let (t, dt) = (real("t", t, "s")?, real("dt", dt, "s")?);
    let read = crate::safety::reading;
    let state = State { q: read("q", q)?, qd: read("qd", qd)? };
    let reference =
        Reference { q: read("q_ref", q_ref)?, qd: read("qd_ref", qd_ref)?, qdd: read("qdd_ref", qdd_ref)? };
    Ok((t, state, reference, dt))
}

/// The optional sequence counter of a reading: an integer 0 ≤ n < 2⁶⁴, or None.
fn sequence_number(sequence: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u64>> {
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
