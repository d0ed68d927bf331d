//! numpy ↔ nalgebra conversion with argument checks that name the argument.

use exo_core::SMatrix;
use numpy::ndarray::Array2;
use numpy::{
    AllowTypeChange, PyArray1, PyArrayDyn, PyArrayLikeDyn, PyArrayMethods, PyUntypedArrayMethods, ToPyArray,
};
use pyo3::prelude::*;

use crate::errors::invalid;

/// A shape as numpy prints it: `(3,)`, `(2, 4)`.
pub fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!("({})", shape.iter().map(|d| d.to_string()).collect::<Vec<_>>().join(", ")),
    }
}

/// Reads `obj` as a float64 array of exactly `shape` with finite values, in C (row-major) order.
pub fn array(name: &str, obj: &Obj<'_>, shape: &[usize]) -> PyResult<Vec<f64>> {
    if obj.is_instance_of::<pyo3::types::PyString>() || obj.is_instance_of::<pyo3::types::PyBytes>() {
        return Err(invalid(format!(
            "{name}: expected an array of numbers with shape {}, got {}",
            shape_str(shape),
            describe(obj)
        )));
    }
    // Fast path: a float64 numpy array of the right shape in C order is read as one slice
    // (no conversion object); anything else goes through the converting reader below.
    // C order only: a Fortran-ordered (n, m) array is contiguous too, but its memory is column
    // by column. `to_vec` copies at once, without rust-numpy's borrow bookkeeping (a hash-map
    // entry per borrow: about half of `ctrl.step`'s conversion instructions).
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        if a.shape() == shape && a.is_c_contiguous() {
            if let Ok(values) = a.to_vec() {
                return finite_values(name, values);
            }
        }
    }
    // Anything else: numpy's own reading of it (a list, a 0-d array, …), refused unless its
    // dtype is a real number: bools are not positions, complex parts are not dropped silently.
    let expected = format!("an array of numbers with shape {}", shape_str(shape));
    let as_array = real_array(name, obj, &expected)?;
    let obj = &as_array;
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract().map_err(|_| {
        let ty = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
        invalid(format!("{name}: expected an array of numbers with shape {}, got {ty}", shape_str(shape)))
    })?;
    if arr.shape() != shape {
        return Err(invalid(format!(
            "{name}: expected shape {}, got shape {}",
            shape_str(shape),
            shape_str(arr.shape())
        )));
    }
    finite_values(name, arr.as_array().iter().copied().collect())
}

/// `obj` as a numpy array (itself if it is one, else `numpy.asarray(obj)`) whose dtype is a
/// real number (see [`real_dtype`]); `expected` describes the wanted value for the message.
pub fn real_array<'py>(name: &str, obj: &Obj<'py>, expected: &str) -> PyResult<Obj<'py>> {
    let arr = if obj.is_instance_of::<numpy::PyUntypedArray>() {
        obj.clone()
    } else {
        obj.py()
            .import("numpy")?
            .call_method1("asarray", (obj,))
            .map_err(|_| invalid(format!("{name}: expected {expected}, got {}", describe(obj))))?
    };
    real_dtype_of(name, &arr, obj)?;
    Ok(arr)
}

/// Refuses a numpy value (array or scalar) whose dtype is not a real number: bool, complex,
/// object, string, datetime. Plain Python objects (no `dtype`) pass; bools are refused apart.
pub fn real_dtype(name: &str, obj: &Obj<'_>) -> PyResult<()> {
    real_dtype_of(name, obj, obj)
}

/// As [`real_dtype`] for `obj`, numpy's reading of `given` (which the message describes).
fn real_dtype_of(name: &str, obj: &Obj<'_>, given: &Obj<'_>) -> PyResult<()> {
    if obj.is_exact_instance_of::<pyo3::types::PyFloat>() || obj.cast::<PyArrayDyn<f64>>().is_ok() {
        return Ok(()); // the usual cases, without looking the dtype up by name
    }
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(invalid(format!("{name}: expected a number, got a bool")));
    }
    let Ok(dtype) = obj.getattr("dtype") else { return Ok(()) };
    let kind: String = dtype.getattr("kind").and_then(|k| k.extract()).unwrap_or_default();
    if matches!(kind.as_str(), "f" | "i" | "u") {
        return Ok(());
    }
    let what = match kind.as_str() {
        "b" => "bool".to_string(),
        "c" => "complex".to_string(),
        "O" => "object".to_string(),
        _ => dtype.str().map(|s| s.to_string()).unwrap_or_else(|_| "?".into()),
    };
    Err(invalid(format!(
        "{name}: expected real numbers (a float or integer dtype), got {} of dtype {what}",
        describe(given)
    )))
}

/// A real number from any Python or numpy number, any value including NaN and ±inf (for the
/// safety layer, which judges them); bools, complex, strings, None and ints beyond the float
/// range are refused naming `name`.
pub fn any_real(name: &str, obj: &Obj<'_>, unit: &str) -> PyResult<f64> {
    // A Python float (t and dt of every control step): its value, no dtype to look at.
    if let Ok(x) = obj.cast_exact::<pyo3::types::PyFloat>() {
        return Ok(x.value());
    }
    real_dtype(name, obj)
        .map_err(|_| invalid(format!("{name}: expected a number in {unit}, got {}", describe(obj))))?;
    obj.extract::<f64>()
        .map_err(|_| invalid(format!("{name}: expected a number in {unit}, got {}", describe(obj))))
}

/// `values` if every one is finite, else an error naming `name` and the first bad index.
fn finite_values(name: &str, values: Vec<f64>) -> PyResult<Vec<f64>> {
    if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(invalid(format!("{name}: expected finite values, got {v} at flat index {i}")));
    }
    Ok(values)
}

/// Reads a finite vector of `n` values (one per joint). Fast path (every control step): a
/// float64 1-D numpy array of `n` finite values, read element by element through its strides;
/// anything else, and any non-finite value (for its message), through [`array`].
pub fn values(name: &str, obj: &Obj<'_>, n: usize) -> PyResult<Vec<f64>> {
    let mut v = vec![0.0; n];
    values_into(name, obj, &mut v)?;
    Ok(v)
}

/// [`values`] into `out` (its length the joint count), without allocating on the fast path
/// (every control step).
pub fn values_into(name: &str, obj: &Obj<'_>, out: &mut [f64]) -> PyResult<()> {
    let n = out.len();
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        if a.len() == n {
            for (i, x) in out.iter_mut().enumerate() {
                *x = a.get_owned(i).unwrap_or(f64::NAN);
            }
            if out.iter().all(|x| x.is_finite()) {
                return Ok(());
            }
        }
    }
    let read = array(name, obj, &[n])?;
    for (x, r) in out.iter_mut().zip(read) {
        *x = r;
    }
    Ok(())
}

/// `v` as an (n,) numpy array if every value is finite, else [`finite_result`]'s error.
pub fn out1<'py>(py: Python<'py>, context: &str, v: Vec<f64>) -> PyResult<Obj<'py>> {
    finite_out(context, &v)?;
    Ok(PyArray1::from_vec(py, v).into_any())
}

/// `m` (row-major, `n` columns) as an (len / n, n) numpy array if every value is finite, else
/// [`finite_result`]'s error.
pub fn out2<'py>(py: Python<'py>, context: &str, m: Vec<f64>, n: usize) -> PyResult<Obj<'py>> {
    finite_out(context, &m)?;
    let rows = m.len().checked_div(n).unwrap_or(0);
    Ok(Array2::from_shape_vec((rows, n), m)
        .map_err(|e| invalid(format!("{context}: {e}")))?
        .to_pyarray(py)
        .into_any())
}

/// [`finite_result`]'s check of a slice.
fn finite_out(context: &str, v: &[f64]) -> PyResult<()> {
    finite_result(
        context,
        SMatrix::<f64, 1, 1>::new(if v.iter().all(|x| x.is_finite()) { 0.0 } else { f64::NAN }),
    )
    .map(|_| ())
}

/// Reads a scalar or an (n,) vector of finite values (a gain given for all joints or per joint).
pub fn scalar_or_vector(name: &str, obj: &Obj<'_>, n: usize) -> PyResult<Vec<f64>> {
    if let Ok(x) = any_real(name, obj, "its unit") {
        if !x.is_finite() {
            return Err(invalid(format!("{name}: expected a finite number, got {x}")));
        }
        return Ok(vec![x; n]);
    }
    values(name, obj, n).map_err(|_| {
        invalid(format!("{name}: expected a number or an array of shape ({n},), got {}", describe(obj)))
    })
}

/// A short description of a Python value for messages: a number, bool or string as its repr
/// (cut at 40 characters), else its type and, for arrays, its shape.
pub fn describe(obj: &Obj<'_>) -> String {
    use pyo3::types::{PyBool, PyFloat, PyInt, PyString};
    let plain = obj.is_instance_of::<PyBool>()
        || obj.is_instance_of::<PyInt>()
        || obj.is_instance_of::<PyFloat>()
        || obj.is_instance_of::<PyString>();
    if let Some(repr) = plain.then(|| obj.repr().ok()).flatten() {
        let repr = repr.to_string();
        return match repr.char_indices().nth(40) {
            Some((cut, _)) => format!("{}…", repr.get(..cut).unwrap_or_default()),
            None => repr,
        };
    }
    let ty = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
    match obj.getattr("shape").and_then(|s| s.extract::<Vec<usize>>()) {
        Ok(shape) => format!("{ty} of shape {}", shape_str(&shape)),
        Err(_) => ty,
    }
}

/// A finite real number from any Python number (bools and strings refused), in `unit`.
pub fn scalar(name: &str, obj: &Obj<'_>, unit: &str) -> PyResult<f64> {
    match any_real(name, obj, unit) {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(x) => Err(invalid(format!("{name}: expected a finite number in {unit}, got {x}"))),
        Err(e) => Err(e),
    }
}

/// A finite float.
pub fn finite(name: &str, x: f64) -> PyResult<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(invalid(format!("{name}: expected a finite number, got {x}")))
    }
}

/// `x` if finite, else the same error as [`finite_result`] (for the energies).
pub fn finite_scalar(context: &str, x: f64) -> PyResult<f64> {
    finite_result(context, SMatrix::<f64, 1, 1>::new(x)).map(|m| m.x)
}

/// `m` if every value is finite; else a validation error from `context`: finite inputs so
/// large that the dynamics overflow (inf − inf inside) give no result rather than NaN.
pub fn finite_result<const R: usize, const C: usize>(
    context: &str,
    m: SMatrix<f64, R, C>,
) -> PyResult<SMatrix<f64, R, C>> {
    if m.iter().all(|x| x.is_finite()) {
        Ok(m)
    } else {
        Err(invalid(format!(
            "{context}: the result is not finite for these inputs: expected inputs of physical size (their magnitudes overflow the dynamics)"
        )))
    }
}

/// A Python object (the type of most arguments).
pub type Obj<'py> = Bound<'py, PyAny>;

/// The length of axis `axis` of the array `obj` (the joint count of a per-joint argument).
pub fn axis_len(name: &str, obj: &Obj<'_>, axis: usize) -> PyResult<usize> {
    let want = || {
        invalid(format!(
            "{name}: expected an array of numbers with {} dimension(s), got {}",
            axis + 1,
            describe(obj)
        ))
    };
    if obj.is_instance_of::<pyo3::types::PyString>() || obj.is_instance_of::<pyo3::types::PyBytes>() {
        return Err(want());
    }
    // A real dtype first: a list of complex numbers is refused as such, not cast with a warning.
    let expected = format!("an array of numbers with {} dimension(s)", axis + 1);
    let as_array = real_array(name, obj, &expected)?;
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = as_array.extract().map_err(|_| want())?;
    arr.shape().get(axis).copied().filter(|_| arr.ndim() > axis).ok_or_else(want)
}

/// An integer ≥ `min` that fits `T` (bools and floats refused), else an error naming `name`
/// and the value given.
pub fn count<T: TryFrom<i64>>(name: &str, obj: &Obj<'_>, min: i64) -> PyResult<T> {
    let bad = || invalid(format!("{name}: expected an integer >= {min}, got {}", describe(obj)));
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad());
    }
    let n: i64 = obj.extract().map_err(|_| bad())?;
    if n < min {
        return Err(bad());
    }
    T::try_from(n).map_err(|_| bad())
}
