//! `exo._core`: the PyO3 binding of exo-core. Conversion, validation and error mapping only;
//! every algorithm lives in exo-core.

mod arm;
mod batch;
mod callback;
mod constants;
mod controller;
mod convert;
mod coupled;
mod disturbance;
mod errors;
mod fit;
mod guard;
mod hardware;
mod mcap;
mod mcap_read;
mod modes;
mod plant_limits;
mod safety;
mod simulate;
mod trajectory;
mod urdf;

use pyo3::prelude::*;

/// The compiled core of exo.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<arm::PyArmModel>()?;
    m.add_class::<controller::PyController>()?;
    m.add_class::<trajectory::PyTrajectory>()?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(batch::simulate_batch, m)?)?;
    m.add_class::<batch::PyRunConfig>()?;
    m.add_class::<hardware::PyHardware>()?;
    m.add("ESTIMATOR_NAMES", hardware::ESTIMATOR_NAMES.to_vec())?;
    m.add("SUPPORTED_JOINT_COUNTS", pyo3::types::PyTuple::new(m.py(), errors::supported_joint_counts())?)?;
    m.add("PARAM_KEYS", arm::PARAM_KEYS.to_vec())?;
    m.add("RBF_UNITS", controller::UNITS)?;
    m.add("MAX_MULTISINE_TERMS", trajectory::MAX_TERMS)?;
    m.add_class::<disturbance::PyDisturbanceModel>()?;
    m.add("MAX_VIA_POINTS", trajectory::MAX_VIA_POINTS)?;
    m.add("MAX_RECORD_BYTES", exo_sim::MAX_RECORD_BYTES)?;
    m.add_class::<mcap::PyMcapRecorder>()?;
    m.add_function(wrap_pyfunction!(mcap_read::read_mcap, m)?)?;
    m.add("MCAP_STEP_FIELDS", mcap::step_field_names())?;
    m.add("STEP_SCHEMA", mcap::step_schema())?;
    m.add("LIVE_LIMITS", mcap::live_limits(m.py())?)?;
    errors::register(m)?;
    urdf::register(m)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    constants::register(m)?;
    fit::register(m)?;
    plant_limits::register(m)?;
    coupled::register(m)?;
    modes::register(m)?;
    Ok(())
}
