//! `exo._core.Hardware`: exo-core's hardware models (`exo_core::Hardware`: encoder, velocity
//! estimator, actuator) for a run of `simulate` / `simulate_batch`. Built from plain numbers,
//! each checked by exo-core's own setter, an error naming the argument; the presets are
//! exo-core's `Hardware::ideal()` and `Hardware::typical()`, not retyped here. The run itself
//! stays in Rust, without the GIL.
//!
//! The parameters are the same for every joint but the encoder offsets and the brakes' holding
//! torques: a `Hardware` without them serves a plant of any joint count, one with them only a
//! plant of as many joints (a run of another count is refused naming both counts).

use exo_core::Hardware;
use exo_sim::any::AnyError;
pub use exo_sim::hardware::ESTIMATOR_NAMES;
use exo_sim::hardware::{estimator_name, BrakeConfig, HardwareConfig as Params};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{any_real, array, axis_len, count, describe, Obj};
use crate::errors::{any_err, core_err, invalid};
use crate::errors::{mismatch, supported};

/// The sensors, velocity estimator and actuators of a run (exo-sim's `HardwareConfig`, built
/// into exo-core's hardware for the plant's joint count by exo-sim's run-time `any::hardware`).
#[pyclass(name = "Hardware", module = "exo._core", frozen, skip_from_py_object)]
#[derive(Clone)]
pub struct PyHardware {
    params: Params,
}

/// exo-sim's run-time `any::hardware` for `n` joints, its errors mapped (`arg` names the
/// offsets' owner).
fn build(params: &Params, arg: &str, n: usize) -> PyResult<Box<dyn exo_sim::any::Hardware>> {
    exo_sim::any::hardware(params, n).map_err(|e| match e {
        AnyError::Hardware(m) => invalid(m),
        AnyError::Mismatch { part, expected, got } => {
            let what = if part == "sensor_offset" { "sensor offsets" } else { "brake holding torques" };
            mismatch(arg, what, got, expected)
        }
        other => any_err(arg, other),
    })
}

#[pymethods]
impl PyHardware {
    /// Hardware from its parameters (every default is the ideal part). `sensor_resolution`
    /// rad per count (0: continuous), `sensor_noise` rad (std dev), `sensor_offset` rad per joint
    /// (None: zero; given, the hardware serves plants of as many joints), `sensor_dropout`
    /// probability per sample in [0, 1), `sensor_delay` samples (None: 0); `estimator` None (the exact q̇)
    /// or a name of `ESTIMATOR_NAMES` with `estimator_param` (low_pass: cutoff Hz; alpha_beta:
    /// bandwidth Hz; levant: Lipschitz constant rad/s²); `actuator_delay` samples (None: 0),
    /// `current_loop_hz` (None: infinite), `torque_resolution` N·m per LSB (0: continuous),
    /// `torque_noise` N·m (std dev); `brake_engage_time` s (None: no brakes; else holding
    /// brakes on every joint that engage this long after the safety layer asks, its `brake`
    /// setting; usual 0.005 – 0.1, `BRAKE_ENGAGE_TIME` = 0.02) and `brake_holding_torque` N·m
    /// per joint (None: the plant's effort limits, taken when a run starts; given, the hardware
    /// serves plants of as many joints; usual 0.5 – 2 × the effort limit). A number left out
    /// (None) is the ideal part's (0, or none); an array, string or bool given for a number is
    /// an error naming the argument.
    #[new]
    #[pyo3(signature = (*, sensor_resolution=None, sensor_noise=None, sensor_offset=None, sensor_dropout=None, sensor_delay=None, estimator=None, estimator_param=None, actuator_delay=None, current_loop_hz=None, torque_resolution=None, torque_noise=None, brake_engage_time=None, brake_holding_torque=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        sensor_resolution: Option<&Obj<'_>>,
        sensor_noise: Option<&Obj<'_>>,
        sensor_offset: Option<&Obj<'_>>,
        sensor_dropout: Option<&Obj<'_>>,
        sensor_delay: Option<&Obj<'_>>,
        estimator: Option<&Obj<'_>>,
        estimator_param: Option<&Obj<'_>>,
        actuator_delay: Option<&Obj<'_>>,
        current_loop_hz: Option<&Obj<'_>>,
        torque_resolution: Option<&Obj<'_>>,
        torque_noise: Option<&Obj<'_>>,
        brake_engage_time: Option<&Obj<'_>>,
        brake_holding_torque: Option<&Obj<'_>>,
    ) -> PyResult<Self> {
        // Every number through `any_real`: an array, a string or a bool where a number belongs
        // is an `exo.ValidationError` naming the argument (exo-sim's setters then judge the
        // value, NaN and infinities included).
        let optional = |name: &str, o: Option<&Obj<'_>>, unit: &str| -> PyResult<Option<f64>> {
            o.filter(|o| !o.is_none()).map(|o| any_real(name, o, unit)).transpose()
        };
        let real = |name: &str, o: Option<&Obj<'_>>, unit: &str| -> PyResult<f64> {
            Ok(optional(name, o, unit)?.unwrap_or(0.0))
        };
        let estimator: Option<String> = match estimator.filter(|o| !o.is_none()) {
            None => None,
            Some(o) => Some(o.extract::<String>().map_err(|_| {
                invalid(format!(
                    "estimator: expected None or one of {}, got {}",
                    ESTIMATOR_NAMES.join(", "),
                    describe(o)
                ))
            })?),
        };
        let per_joint = |name: &str, o: Option<&Obj<'_>>| -> PyResult<Option<Vec<f64>>> {
            match o.filter(|o| !o.is_none()) {
                None => Ok(None),
                Some(o) => {
                    let n = axis_len(name, o, 0)?;
                    Ok(Some(array(name, o, &[n])?))
                }
            }
        };
        let sensor_offset = per_joint("sensor_offset", sensor_offset)?;
        let holding_torque = per_joint("brake_holding_torque", brake_holding_torque)?;
        let brake =
            match optional("brake_engage_time", brake_engage_time, "s")? {
                Some(engage_time) => Some(BrakeConfig { engage_time, holding_torque }),
                None if holding_torque.is_some() => return Err(invalid(
                    "brake_holding_torque: expected None without brake_engage_time (no brakes), got an array",
                )),
                None => None,
            };
        let params = Params {
            sensor_resolution: real("sensor_resolution", sensor_resolution, "rad per count")?,
            sensor_noise: real("sensor_noise", sensor_noise, "rad")?,
            sensor_offset,
            sensor_dropout: real("sensor_dropout", sensor_dropout, "probability per sample")?,
            sensor_delay: sensor_delay.map_or(Ok(0), |d| count("sensor_delay", d, 0))?,
            estimator: estimator_name(estimator.as_deref()).map_err(invalid)?,
            estimator_param: optional("estimator_param", estimator_param, "the estimator's unit")?,
            actuator_delay: actuator_delay.map_or(Ok(0), |d| count("actuator_delay", d, 0))?,
            current_loop_hz: optional("current_loop_hz", current_loop_hz, "Hz")?,
            torque_resolution: real("torque_resolution", torque_resolution, "N·m per LSB")?,
            torque_noise: real("torque_noise", torque_noise, "N·m")?,
            brake,
        };
        // Checked once here, for the joint count of the offsets, else of the holding torques
        // (any count when there are neither; the two counts differing is refused by exo-sim).
        let holding = params.brake.as_ref().and_then(|b| b.holding_torque.as_ref());
        let (arg, given) = match (&params.sensor_offset, holding) {
            (Some(o), _) => ("sensor_offset", Some(o.len())),
            (None, Some(h)) => ("brake_holding_torque", Some(h.len())),
            (None, None) => ("sensor_offset", None),
        };
        let n = supported(arg, given.unwrap_or(1))?;
        exo_sim::any::hardware(&params, n).map_err(|e| match e {
            AnyError::Hardware(m) => invalid(m),
            AnyError::Mismatch { part, expected, got } => invalid(format!(
                "{part}: expected values for the {expected} joints of sensor_offset, got {got}"
            )),
            other => any_err("Hardware", other),
        })?;
        Ok(Self { params })
    }

    /// Perfect hardware (exo-core's `Hardware::ideal()`): runs are bit-identical to runs
    /// without hardware.
    #[staticmethod]
    fn ideal() -> Self {
        Self { params: Params::of(&Hardware::<f64, 1>::ideal()) }
    }

    /// exo-core's `Hardware::typical()`: 14-bit encoder, alpha-beta tracker at 400 Hz, one
    /// sample of actuator delay, a 1 kHz current loop, 0.01 N·m torque steps
    /// (`docs/hardware.md` has the sources).
    #[staticmethod]
    fn typical() -> PyResult<Self> {
        let h = Hardware::<f64, 1>::typical().map_err(|e| core_err("typical", e))?;
        Ok(Self { params: Params::of(&h) })
    }

    /// The parameters, keyed as the constructor takes them (`Hardware(**h.params())` rebuilds
    /// it); `sensor_offset` is None when no offsets were given.
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let p = &self.params;
        let d = PyDict::new(py);
        d.set_item("sensor_resolution", p.sensor_resolution)?;
        d.set_item("sensor_noise", p.sensor_noise)?;
        d.set_item("sensor_offset", p.sensor_offset.as_ref().map(|o| PyArray1::from_slice(py, o)))?;
        d.set_item("sensor_dropout", p.sensor_dropout)?;
        d.set_item("sensor_delay", p.sensor_delay)?;
        d.set_item("estimator", p.estimator)?;
        d.set_item("estimator_param", p.estimator_param)?;
        d.set_item("actuator_delay", p.actuator_delay)?;
        d.set_item("current_loop_hz", p.current_loop_hz)?;
        d.set_item("torque_resolution", p.torque_resolution)?;
        d.set_item("torque_noise", p.torque_noise)?;
        d.set_item("brake_engage_time", p.brake.as_ref().map(|b| b.engage_time))?;
        let holding = p.brake.as_ref().and_then(|b| b.holding_torque.as_ref());
        d.set_item("brake_holding_torque", holding.map(|h| PyArray1::from_slice(py, h)))?;
        Ok(d)
    }

    fn __eq__(&self, other: &Obj<'_>) -> bool {
        other.cast::<PyHardware>().is_ok_and(|o| o.get().params == self.params)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!("Hardware(**{})", self.params(py)?.repr()?))
    }
}

impl PyHardware {
    /// Its parameters.
    pub fn config(&self) -> &Params {
        &self.params
    }
}

/// The hardware argument of `simulate` for a plant of `n` joints: None (no hardware) or an
/// `exo._core.Hardware` (its offsets, if any, for `n` joints).
pub fn parse_hardware(obj: Option<&Obj<'_>>, n: usize) -> PyResult<Option<Box<dyn exo_sim::any::Hardware>>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => match o.cast::<PyHardware>() {
            Ok(h) => build(&h.get().params, "hardware", n).map(Some),
            Err(_) => Err(invalid(format!(
                "hardware: expected None or an exo.Hardware, got {}",
                crate::convert::describe(o)
            ))),
        },
    }
}
