//! `exo._core.Hardware`: exo-core's hardware models (`exo_core::Hardware`: encoder, velocity
//! estimator, actuator) for a run of `simulate` / `simulate_batch`. Built from plain numbers,
//! each checked by exo-core's own setter, an error naming the argument; the presets are
//! exo-core's `Hardware::ideal()` and `Hardware::typical()`, not retyped here. The run itself
//! stays in Rust, without the GIL.
//!
//! The parameters are the same for every joint but the encoder offsets: a `Hardware` without
//! offsets serves a plant of any joint count, one with offsets only a plant of as many joints
//! (a run of another count is refused naming both counts).

use exo_core::{Actuator, Encoder, Estimator, Hardware};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{array, axis_len};
use crate::dispatch::{mismatch, unsupported};
use crate::errors::{core_err, invalid};

/// The velocity estimators by name, with the meaning of their one parameter.
pub const ESTIMATOR_NAMES: [&str; 4] = ["backward_difference", "low_pass", "alpha_beta", "levant"];

/// The parameters of a `Hardware`, as its constructor takes them (units there).
#[derive(Clone, PartialEq, Debug, Default)]
struct Params {
    sensor_resolution: f64,
    sensor_noise: f64,
    /// Per joint (its length is the joint count), or None: zero for every joint count.
    sensor_offset: Option<Vec<f64>>,
    sensor_dropout: f64,
    sensor_delay: usize,
    estimator: Option<&'static str>,
    estimator_param: Option<f64>,
    actuator_delay: usize,
    current_loop_hz: Option<f64>,
    torque_resolution: f64,
    torque_noise: f64,
}

/// The sensors, velocity estimator and actuators of a run (`exo_core::Hardware<f64, N>` for the
/// plant's `N` joints, built from its parameters, each checked on construction).
#[pyclass(name = "Hardware", module = "exo._core", frozen, skip_from_py_object)]
#[derive(Clone)]
pub struct PyHardware {
    params: Params,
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

/// The estimator's name as one of [`ESTIMATOR_NAMES`].
fn estimator_name(kind: Option<&str>) -> PyResult<Option<&'static str>> {
    match kind {
        None => Ok(None),
        Some(k) => ESTIMATOR_NAMES.iter().find(|n| **n == k).copied().map(Some).ok_or_else(|| {
            invalid(format!("estimator: expected None or one of {}, got {k:?}", ESTIMATOR_NAMES.join(", ")))
        }),
    }
}

fn parse_estimator<const N: usize>(
    kind: Option<&str>,
    param: Option<f64>,
) -> PyResult<Option<Estimator<f64, N>>> {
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

impl Params {
    /// The parameters of exo-core's `h` (the offsets kept only when one is not zero).
    fn of<const N: usize>(h: &Hardware<f64, N>) -> Self {
        let e = &h.encoder;
        let (estimator, estimator_param) = match &h.estimator {
            None => (None, None),
            Some(Estimator::BackwardDifference(_)) => (Some("backward_difference"), None),
            Some(Estimator::LowPass(x)) => (Some("low_pass"), Some(x.cutoff())),
            Some(Estimator::AlphaBeta(x)) => (Some("alpha_beta"), Some(x.bandwidth())),
            Some(Estimator::Levant(x)) => (Some("levant"), Some(x.lipschitz())),
        };
        let offset = e.offset();
        let a = &h.actuator;
        Self {
            sensor_resolution: e.resolution(),
            sensor_noise: e.noise(),
            sensor_offset: offset.iter().any(|x| *x != 0.0).then(|| offset.iter().copied().collect()),
            sensor_dropout: e.dropout(),
            sensor_delay: e.delay(),
            estimator,
            estimator_param,
            actuator_delay: a.delay(),
            current_loop_hz: a.bandwidth(),
            torque_resolution: a.resolution(),
            torque_noise: a.noise(),
        }
    }

    /// exo-core's hardware for `N` joints, every parameter checked by its setter (an error
    /// naming the parameter); offsets for another joint count are refused.
    fn build<const N: usize>(&self, arg: &str) -> PyResult<Hardware<f64, N>> {
        let max = exo_core::MAX_DELAY_SAMPLES;
        let Self {
            sensor_resolution,
            sensor_noise,
            ref sensor_offset,
            sensor_dropout,
            sensor_delay,
            estimator,
            estimator_param,
            actuator_delay,
            current_loop_hz,
            torque_resolution,
            torque_noise,
        } = *self;
        let mut enc = refused(
            Encoder::ideal().with_resolution(sensor_resolution),
            "sensor_resolution",
            "a finite resolution >= 0 rad per count",
            sensor_resolution,
        )?;
        enc =
            refused(enc.with_noise(sensor_noise), "sensor_noise", "a finite std dev >= 0 rad", sensor_noise)?;
        if let Some(off) = sensor_offset {
            if off.len() != N {
                return Err(mismatch(arg, "sensor offsets", off.len(), N));
            }
            let off = exo_core::SVector::<f64, N>::from_row_slice(off);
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
        let est = parse_estimator::<N>(estimator, estimator_param)?;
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
        Ok(Hardware::new(enc, est, act))
    }
}

#[pymethods]
impl PyHardware {
    /// Hardware from its parameters (every default is the ideal part). `sensor_resolution`
    /// rad per count (0: continuous), `sensor_noise` rad (std dev), `sensor_offset` rad per joint
    /// (None: zero; given, the hardware serves plants of as many joints), `sensor_dropout`
    /// probability per sample in [0, 1), `sensor_delay` samples; `estimator` None (the exact q̇)
    /// or a name of `ESTIMATOR_NAMES` with `estimator_param` (low_pass: cutoff Hz; alpha_beta:
    /// bandwidth Hz; levant: Lipschitz constant rad/s²); `actuator_delay` samples,
    /// `current_loop_hz` (None: infinite), `torque_resolution` N·m per LSB (0: continuous),
    /// `torque_noise` N·m (std dev).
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
        let sensor_offset = match sensor_offset.filter(|o| !o.is_none()) {
            None => None,
            Some(o) => {
                let n = axis_len("sensor_offset", o, 0)?;
                Some(array("sensor_offset", o, &[n])?)
            }
        };
        let params = Params {
            sensor_resolution,
            sensor_noise,
            sensor_offset,
            sensor_dropout,
            sensor_delay,
            estimator: estimator_name(estimator)?,
            estimator_param,
            actuator_delay,
            current_loop_hz,
            torque_resolution,
            torque_noise,
        };
        // Checked once here, for the offsets' joint count (any count when there are none).
        let n = params.sensor_offset.as_ref().map_or(1, Vec::len);
        with_count!(n, |N| params.build::<N>("sensor_offset").map(|_| ())?, n => return Err(unsupported("sensor_offset", n)));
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
        Ok(d)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyHardware>().is_ok_and(|o| o.get().params == self.params)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        Ok(format!("Hardware(**{})", self.params(py)?.repr()?))
    }
}

/// The hardware argument of `simulate` for a plant of `N` joints: None (no hardware) or an
/// `exo._core.Hardware` (its offsets, if any, for `N` joints).
pub fn parse_hardware<const N: usize>(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Hardware<f64, N>>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => match o.cast::<PyHardware>() {
            Ok(h) => h.get().params.build::<N>("hardware").map(Some),
            Err(_) => Err(invalid(format!(
                "hardware: expected None or an exo.Hardware, got {}",
                crate::convert::describe(o)
            ))),
        },
    }
}
