//! `exo._core.Hardware`: exo-core's hardware models (`exo_core::Hardware`: encoder, velocity
//! estimator, actuator) for a run of `simulate` / `simulate_batch`. Built from plain numbers,
//! each checked by exo-core's own setter, an error naming the argument; the presets are
//! exo-core's `Hardware::ideal()` and `Hardware::typical()`, not retyped here. The run itself
//! stays in Rust, without the GIL.

use exo_core::{Actuator, Encoder, Estimator, Hardware};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arm::JOINTS;
use crate::convert::{to_py1, vector};
use crate::errors::{core_err, invalid};

/// The velocity estimators by name, with the meaning of their one parameter.
pub const ESTIMATOR_NAMES: [&str; 4] = ["backward_difference", "low_pass", "alpha_beta", "levant"];

/// The sensors, velocity estimator and actuators of a run (`exo_core::Hardware<f64, 4>`).
#[pyclass(name = "Hardware", module = "exo._core", frozen, skip_from_py_object)]
#[derive(Clone)]
pub struct PyHardware {
    /// The models.
    pub inner: Hardware<f64, JOINTS>,
}

/// `arg: expected <what>, got <v>` when exo-core's setter refused `v`.
fn refused<T>(
    r: Result<T, exo_core::Error>,
    arg: &str,
    what: &str,
    got: impl std::fmt::Display,
) -> PyResult<T> {
    r.map_err(|_| invalid(format!("{arg}: expected {what}, got {got}")))
}

fn parse_estimator(kind: Option<&str>, param: Option<f64>) -> PyResult<Option<Estimator<f64, JOINTS>>> {
    let need = |what: &str| {
        param.ok_or_else(|| {
            invalid(format!("estimator_param: expected {what} for estimator {kind:?}, got None"))
        })
    };
    let p = |v: f64| v.to_string();
    Ok(match kind {
        None => None,
        Some("backward_difference") => {
            if let Some(v) = param {
                return Err(invalid(format!(
                    "estimator_param: expected None for 'backward_difference' (it has no parameter), got {v}"
                )));
            }
            Some(Estimator::backward_difference())
        }
        Some("low_pass") => {
            let v = need("the cutoff, Hz")?;
            Some(refused(Estimator::low_pass(v), "estimator_param", "a cutoff > 0 Hz", p(v))?)
        }
        Some("alpha_beta") => {
            let v = need("the bandwidth, Hz")?;
            Some(refused(Estimator::alpha_beta(v), "estimator_param", "a bandwidth > 0 Hz", p(v))?)
        }
        Some("levant") => {
            let v = need("the Lipschitz constant of q̈, rad/s²")?;
            Some(refused(Estimator::levant(v), "estimator_param", "a Lipschitz constant > 0 rad/s²", p(v))?)
        }
        Some(other) => {
            return Err(invalid(format!(
                "estimator: expected None or one of {}, got {other:?}",
                ESTIMATOR_NAMES.join(", ")
            )))
        }
    })
}

#[pymethods]
impl PyHardware {
    /// Hardware from its parameters (every default is the ideal part). `sensor_resolution`
    /// rad per count (0: continuous), `sensor_noise` rad (std dev), `sensor_offset` rad per joint,
    /// `sensor_dropout` probability per sample in [0, 1), `sensor_delay` samples; `estimator`
    /// None (the exact q̇) or a name of `ESTIMATOR_NAMES` with `estimator_param` (low_pass:
    /// cutoff Hz; alpha_beta: bandwidth Hz; levant: Lipschitz constant rad/s²);
    /// `actuator_delay` samples, `current_loop_hz` (None: infinite), `torque_resolution` N·m
    /// per LSB (0: continuous), `torque_noise` N·m (std dev).
    #[new]
    #[pyo3(signature = (*, sensor_resolution=0.0, sensor_noise=0.0, sensor_offset=None, sensor_dropout=0.0, sensor_delay=0, estimator=None, estimator_param=None, actuator_delay=0, current_loop_hz=None, torque_resolution=0.0, torque_noise=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        sensor_resolution: f64,
        sensor_noise: f64,
        sensor_offset: Option<&Bound<'_, PyAny>>,
        sensor_dropout: f64,
        sensor_delay: usize,
        estimator: Option<&str>,
        estimator_param: Option<f64>,
        actuator_delay: usize,
        current_loop_hz: Option<f64>,
        torque_resolution: f64,
        torque_noise: f64,
    ) -> PyResult<Self> {
        let max = exo_core::MAX_DELAY_SAMPLES;
        let mut enc = refused(
            Encoder::ideal().with_resolution(sensor_resolution),
            "sensor_resolution",
            "a finite resolution >= 0 rad per count",
            sensor_resolution,
        )?;
        enc =
            refused(enc.with_noise(sensor_noise), "sensor_noise", "a finite std dev >= 0 rad", sensor_noise)?;
        if let Some(o) = sensor_offset.filter(|o| !o.is_none()) {
            let off = vector::<JOINTS>("sensor_offset", o)?;
            enc = refused(enc.with_offset(off), "sensor_offset", "finite offsets, rad", off.transpose())?;
        }
        enc = refused(
            enc.with_dropout(sensor_dropout),
            "sensor_dropout",
            "a probability in [0, 1)",
            sensor_dropout,
        )?;
        enc = refused(
            enc.with_delay(sensor_delay),
            "sensor_delay",
            &format!("at most {max} samples"),
            sensor_delay,
        )?;
        let est = parse_estimator(estimator, estimator_param)?;
        let mut act = refused(
            Actuator::ideal().with_delay(actuator_delay),
            "actuator_delay",
            &format!("at most {max} samples"),
            actuator_delay,
        )?;
        if let Some(hz) = current_loop_hz {
            act = refused(act.with_bandwidth(hz), "current_loop_hz", "None or a bandwidth > 0 Hz", hz)?;
        }
        act = refused(
            act.with_resolution(torque_resolution),
            "torque_resolution",
            "a finite resolution >= 0 N·m per LSB",
            torque_resolution,
        )?;
        act =
            refused(act.with_noise(torque_noise), "torque_noise", "a finite std dev >= 0 N·m", torque_noise)?;
        Ok(Self { inner: Hardware::new(enc, est, act) })
    }

    /// Perfect hardware (exo-core's `Hardware::ideal()`): runs are bit-identical to runs
    /// without hardware.
    #[staticmethod]
    fn ideal() -> Self {
        Self { inner: Hardware::ideal() }
    }

    /// exo-core's `Hardware::typical()`: 14-bit encoder, alpha-beta tracker at 400 Hz, one
    /// sample of actuator delay, a 1 kHz current loop, 0.01 N·m torque steps
    /// (`docs/hardware.md` has the sources).
    #[staticmethod]
    fn typical() -> PyResult<Self> {
        Ok(Self { inner: Hardware::typical().map_err(|e| core_err("typical", e))? })
    }

    /// The parameters, keyed as the constructor takes them (`Hardware(**h.params())` rebuilds it).
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let e = &self.inner.encoder;
        d.set_item("sensor_resolution", e.resolution())?;
        d.set_item("sensor_noise", e.noise())?;
        d.set_item("sensor_offset", to_py1(py, &e.offset()))?;
        d.set_item("sensor_dropout", e.dropout())?;
        d.set_item("sensor_delay", e.delay())?;
        let (kind, param) = match &self.inner.estimator {
            None => (None, None),
            Some(Estimator::BackwardDifference(_)) => (Some("backward_difference"), None),
            Some(Estimator::LowPass(x)) => (Some("low_pass"), Some(x.cutoff())),
            Some(Estimator::AlphaBeta(x)) => (Some("alpha_beta"), Some(x.bandwidth())),
            Some(Estimator::Levant(x)) => (Some("levant"), Some(x.lipschitz())),
        };
        d.set_item("estimator", kind)?;
        d.set_item("estimator_param", param)?;
        let a = &self.inner.actuator;
        d.set_item("actuator_delay", a.delay())?;
        d.set_item("current_loop_hz", a.bandwidth())?;
        d.set_item("torque_resolution", a.resolution())?;
        d.set_item("torque_noise", a.noise())?;
        Ok(d)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyHardware>().is_ok_and(|o| o.get().inner == self.inner)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!("Hardware(**{})", self.params(py)?.repr()?))
    }
}

/// The hardware argument of `simulate`: None (no hardware) or an `exo._core.Hardware`.
pub fn parse_hardware(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Hardware<f64, JOINTS>>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => o.cast::<PyHardware>().map(|h| Some(h.get().inner.clone())).map_err(|_| {
            invalid(format!(
                "hardware: expected None or an exo.Hardware, got {}",
                crate::convert::describe(o)
            ))
        }),
    }
}
