//! `exo._core.read_mcap`: an exo MCAP recording read back by exo-mcap, as the arrays
//! `exo._core.simulate` returns. A truncated file (a killed process) yields the steps of its
//! completed chunks, with `truncated = True`.

use std::collections::BTreeMap;

use exo_mcap::Extra;
use exo_sim::FieldShape;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use crate::errors::invalid;

/// Reads `path`; a file that is not MCAP, or not written by exo, raises `ValidationError`.
#[pyfunction]
pub fn read_mcap<'py>(py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyDict>> {
    let r = exo_mcap::read(path).map_err(invalid)?;
    // Any joint count: the recording names its joints.
    let (steps, joints) = (r.steps, r.joint_names.len());
    let d = PyDict::new(py);
    d.set_item("t", PyArray1::from_vec(py, r.t))?;
    for (f, v) in r.columns {
        let arr = PyArray1::from_vec(py, v);
        match f.shape {
            FieldShape::PerJoint => d.set_item(f.name, arr.reshape([steps, joints])?)?,
            FieldShape::Scalar => d.set_item(f.name, arr)?,
        }
    }
    d.set_item("status", r.status)?;
    d.set_item("reason", r.reason)?;
    d.set_item("diverged_at", r.diverged_at)?;
    d.set_item("steps", steps)?;
    d.set_item("truncated", r.truncated)?;
    d.set_item("joint_names", r.joint_names)?;
    d.set_item("metadata", r.metadata.into_iter().collect::<BTreeMap<_, _>>())?;
    let att = PyDict::new(py);
    for (name, media, data) in r.attachments {
        att.set_item(name, (media, PyBytes::new(py, &data)))?;
    }
    d.set_item("attachments", att)?;
    let ex = PyDict::new(py);
    let n_extra = r.extra_t.len();
    for (k, v) in r.extra {
        match v {
            Extra::Scalar(v) => ex.set_item(&k, PyArray1::from_vec(py, v))?,
            Extra::Rows { width, values } => {
                ex.set_item(&k, PyArray1::from_vec(py, values).reshape([n_extra, width])?)?
            }
        }
    }
    d.set_item("extra", ex)?;
    d.set_item("extra_t", PyArray1::from_vec(py, r.extra_t))?;
    Ok(d)
}
