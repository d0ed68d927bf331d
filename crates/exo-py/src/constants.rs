//! The constants Python reads from the core instead of retyping them: the paper's gains of the
//! proposed controller and of its PID baseline (§4), the defaults of the tuned PID and of
//! computed torque, the default arm's joint names and patient models, and the safety layer's
//! threshold keys.

use pyo3::prelude::*;
use pyo3::types::PyDict;

/// `PAPER_RBFNN_DOB_GAINS`, `PAPER_PID_GAINS` (dicts keyed as the Python constructors' keywords),
/// `TUNED_OMEGA`, `TUNED_EXTRA_DAMPING`, `CTC_OMEGA`, `PERIODIC_OFFSET` (the middle of the
/// periodic reference, rad, where the tuned PID is linearised), `ARM_JOINT_NAMES`, the patient
/// models `ARM_PASSIVE_*`, `ARM_REST_POSTURE`, `ARM_RESISTIVE_*`, `RESISTIVE_SPEED`, the
/// recordings' `MCAP_ENCODINGS` and `MCAP_PRECISIONS`, and `SAFETY_THRESHOLD_KEYS` on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    // The paper's gains are the same on every joint (reading 4): one joint gives the scalars
    // (Λ 1/s, eq. 15; K N·m·s/rad, eqs. 50–54; K_l N·m·s/rad and α, eq. 58; Ξ and σ, eq. 59;
    // PID: kp N·m/rad, ki N·m/(rad·s), kd N·m·s/rad).
    let scalars = |g: exo_sim::NamedGains<1>| -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in g.per_joint {
            d.set_item(k, v.x)?;
        }
        if let Some(s) = g.sigma {
            d.set_item("sigma", s)?;
        }
        Ok(d)
    };
    m.add("PAPER_RBFNN_DOB_GAINS", scalars((&exo_core::RbfnnDobGains::<f64, 1>::paper()).into())?)?;
    m.add("PAPER_PID_GAINS", scalars((&exo_core::PidGains::<f64, 1>::paper()).into())?)?;
    m.add("TUNED_OMEGA", exo_core::TUNED_OMEGA)?;
    m.add("TUNED_EXTRA_DAMPING", exo_core::TUNED_EXTRA_DAMPING)?;
    m.add("CTC_OMEGA", exo_core::CTC_OMEGA)?;
    m.add("PERIODIC_OFFSET", exo_core::PERIODIC_OFFSET.to_vec())?;
    m.add("ARM_JOINT_NAMES", exo_core::ARM_JOINT_NAMES.to_vec())?;
    // The default patient models of the scenarios (docs/scenarios.md), per joint of the default arm.
    m.add("ARM_PASSIVE_STIFFNESS", exo_core::ARM_PASSIVE_STIFFNESS.to_vec())?; // N·m/rad
    m.add("ARM_PASSIVE_DAMPING", exo_core::ARM_PASSIVE_DAMPING.to_vec())?; // N·m·s/rad
    m.add("ARM_REST_POSTURE", exo_core::ARM_REST_POSTURE.to_vec())?; // rad
    m.add("ARM_RESISTIVE_DAMPING", exo_core::ARM_RESISTIVE_DAMPING.to_vec())?; // N·m·s/rad
    m.add("ARM_RESISTIVE_FRICTION", exo_core::ARM_RESISTIVE_FRICTION.to_vec())?; // N·m
    m.add("RESISTIVE_SPEED", exo_core::RESISTIVE_SPEED)?; // rad/s
    m.add("HUMAN_REST_FRACTION", exo_core::HUMAN_REST_FRACTION)?; // of each joint's range
    m.add("FOURIER_HARMONICS", exo_core::FOURIER_HARMONICS)?;
    m.add("MAX_DELAY_SAMPLES", exo_core::MAX_DELAY_SAMPLES)?; // samples, of a delay line
    m.add("BRAKE_ENGAGE_TIME", exo_core::BRAKE_ENGAGE_TIME)?; // s, a holding brake's default

    // What a recording can be written as, the default first.
    m.add("MCAP_ENCODINGS", exo_mcap::Encoding::ALL.map(exo_mcap::Encoding::name).to_vec())?;
    m.add("MCAP_PRECISIONS", exo_mcap::Precision::ALL.map(exo_mcap::Precision::name).to_vec())?;
    let keys: Vec<&str> =
        crate::safety::VECTOR_KEYS.iter().chain(&crate::safety::SCALAR_KEYS).copied().collect();
    m.add("SAFETY_THRESHOLD_KEYS", keys)?;
    Ok(())
}
