//! NumPy ⇄ Rust conversions, shape checks and the rayon batch driver. No math lives here.
//!
//! Inputs: any object that `numpy.asarray` turns into an array of real numbers (bool, int,
//! unsigned or float dtype) is accepted and converted to an aligned C-contiguous float64 array
//! of the same shape (0-d stays 0-d); an aligned float64 C-contiguous `ndarray` is used in place
//! without a copy. Two common forms are read in Rust without calling NumPy (the per-call cost of
//! a single call, #20): an aligned native float64 `ndarray` in another layout (a transpose, a
//! Fortran-order or negative-stride view), and a list or tuple of Python floats, ints and bools
//! (1-D) or of equally long such lists (2-D); anything else goes through `numpy.asarray`. Other dtypes (complex, object, strings, structured, datetime) raise
//! `TypeError`; wrong shapes raise `ValueError`. A masked array with a masked entry, and an
//! array with more than [`MAX_BATCH_ROWS`] rows (checked on the shape, before any copy), raise
//! `InvalidInputError`. Outputs are fresh C-contiguous float64 arrays, row-major (a 4×4 pose is
//! `[[R, p], [0, 0, 0, 1]]`); [`check_output`] refuses a non-finite one (an input so large that
//! float64 arithmetic overflowed) and [`check_batch_size`] one above [`MAX_BATCH_BYTES`].

use crate::errors;
use nalgebra::{Matrix3, Matrix4, Vector3, Vector6};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{PyArray, PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use poe_core::{Data, Model, Pose};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyModule, PyTuple};
use rayon::prelude::*;

/// Rows per rayon task in batch calls: below this a row is too cheap to be worth a split.
const MIN_ROWS_PER_TASK: usize = 64;

/// Most rows an array argument may have (leading dimension of a 2-D or higher array, or the
/// length of a time vector): 2²² = 4 194 304. Checked on the shape before the array is copied.
pub const MAX_BATCH_ROWS: usize = 1 << 22;
/// Largest result of one batch call [bytes]: 1 GiB (8 388 608 poses of 4×4 float64). Checked
/// before anything is allocated.
pub const MAX_BATCH_BYTES: usize = 1 << 30;

static NUMPY: PyOnceLock<Py<PyModule>> = PyOnceLock::new();

fn numpy_module(py: Python<'_>) -> PyResult<&Bound<'_, PyModule>> {
    Ok(NUMPY.get_or_try_init(py, || py.import("numpy").map(Bound::unbind))?.bind(py))
}

/// A C-contiguous float64 array borrowed from (or converted for) Python: a NumPy array used in
/// place, or the values of a list, a strided array or a default, read in Rust.
pub struct In<'py> {
    src: Src<'py>,
    pub name: &'static str,
}

enum Src<'py> {
    /// An aligned C-contiguous float64 `ndarray`, borrowed (no copy).
    Array(Bound<'py, PyArrayDyn<f64>>),
    /// Values read in Rust, C order, and their shape.
    Owned(Vec<f64>, Vec<usize>),
}

impl<'py> In<'py> {
    /// Values computed in Rust (a default), of `shape`.
    pub fn owned(data: Vec<f64>, shape: &[usize], name: &'static str) -> In<'py> {
        debug_assert_eq!(data.len(), shape.iter().product::<usize>());
        In { src: Src::Owned(data, shape.to_vec()), name }
    }
    pub fn shape(&self) -> &[usize] {
        match &self.src {
            Src::Array(a) => a.shape(),
            Src::Owned(_, s) => s,
        }
    }
    pub fn ndim(&self) -> usize {
        self.shape().len()
    }
    /// The elements in C order.
    pub fn slice(&self) -> &[f64] {
        match &self.src {
            // SAFETY: the array is C-contiguous and aligned (checked on construction), we hold
            // the GIL while the slice lives (callers copy before releasing it), and no Rust code
            // holds a mutable view of it.
            Src::Array(a) => unsafe { a.as_slice() }.unwrap_or(&[]),
            Src::Owned(v, _) => v,
        }
    }
    /// ValueError naming the argument, the expected shape and the received one.
    pub fn shape_error(&self, expected: &str) -> PyErr {
        PyValueError::new_err(format!(
            "{}: expected an array of shape {expected}, got shape {}",
            self.name,
            fmt_shape(self.shape())
        ))
    }
    /// Checks that the shape is exactly `shape`.
    pub fn expect(self, shape: &[usize]) -> PyResult<Self> {
        if self.shape() != shape { Err(self.shape_error(&fmt_shape(shape))) } else { Ok(self) }
    }
    /// Single (`tail`) or batch (`(N, *tail)`): returns `None` for single, `Some(N)` for batch.
    pub fn single_or_batch(&self, tail: &[usize]) -> PyResult<Option<usize>> {
        let s = self.shape();
        let expected = || format!("{} or (N, {})", fmt_shape(tail), fmt_dims(tail));
        if s == tail {
            Ok(None)
        } else if s.len() == tail.len() + 1 && &s[1..] == tail {
            Ok(Some(s[0]))
        } else {
            Err(self.shape_error(&expected()))
        }
    }
}

pub fn fmt_dims(s: &[usize]) -> String {
    s.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ")
}

pub fn fmt_shape(s: &[usize]) -> String {
    if s.len() == 1 { format!("({},)", s[0]) } else { format!("({})", fmt_dims(s)) }
}

/// Reads `obj` as a float64 array (see the module docs for what is accepted).
pub fn array<'py>(obj: &Bound<'py, PyAny>, name: &'static str) -> PyResult<In<'py>> {
    let is_array = match obj.cast::<PyUntypedArray>() {
        Ok(a) => {
            check_rows(a.shape(), name)?;
            true
        }
        Err(_) => false,
    };
    if is_array
        && let Ok(a) = obj.cast::<PyArrayDyn<f64>>()
        && a.get_type().is(a.py().get_type::<PyArrayDyn<f64>>())
    {
        if a.is_c_contiguous() && a.is_aligned() && unsafe { a.as_slice() }.is_ok() {
            return Ok(In { src: Src::Array(a.clone()), name });
        }
        if let Some(v) = strided_values(a) {
            return Ok(In { src: Src::Owned(v, a.shape().to_vec()), name });
        }
    }
    if !is_array && let Some((v, shape)) = list_values(obj) {
        check_rows(&shape, name)?;
        return Ok(In { src: Src::Owned(v, shape), name });
    }
    let py = obj.py();
    let np = numpy_module(py)?;
    check_mask(np, obj, name)?;
    let a = np.call_method1("asarray", (obj,)).map_err(|e| {
        PyTypeError::new_err(format!(
            "{name}: expected an array of real numbers (float64), but it cannot be read as an array: {e}"
        ))
    })?;
    let kind: String = a.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "b" | "i" | "u" | "f") {
        let dtype = a.getattr("dtype")?.str()?.to_string();
        return Err(PyTypeError::new_err(format!(
            "{name}: expected an array of real numbers (float64), got dtype {dtype}"
        )));
    }
    if let Ok(u) = a.cast::<PyUntypedArray>() {
        check_rows(u.shape(), name)?;
    }
    let kw = PyDict::new(py);
    kw.set_item("dtype", "float64")?;
    kw.set_item("order", "C")?;
    // asarray keeps the shape (ascontiguousarray would make a 0-d array 1-d) and copies only
    // when it must; an unaligned view is copied by np.array, which always allocates aligned.
    let mut a = np.call_method("asarray", (a,), Some(&kw))?;
    let usable = |a: &Bound<'py, PyAny>| {
        a.cast::<PyArrayDyn<f64>>().is_ok_and(|x| x.is_c_contiguous() && unsafe { x.as_slice() }.is_ok())
    };
    if !usable(&a) {
        a = np.call_method("array", (a,), Some(&kw))?;
    }
    let a = a.cast_into::<PyArrayDyn<f64>>().map_err(|e| PyTypeError::new_err(format!("{name}: {e}")))?;
    Ok(In { src: Src::Array(a), name })
}

/// The values, in C order, of an aligned native-endian float64 ndarray that is not C-contiguous
/// (a transpose, a Fortran-order or negative-stride view), read through its strides without
/// calling NumPy; None for an unaligned one (NumPy copies it).
fn strided_values(a: &Bound<'_, PyArrayDyn<f64>>) -> Option<Vec<f64>> {
    if !a.is_aligned() {
        return None;
    }
    // SAFETY: aligned float64 data (checked above), only read while we hold the GIL; the view
    // follows the array's own strides, negative ones included.
    let view = unsafe { a.as_array() };
    Some(view.iter().copied().collect())
}

/// Most entries a list is read in Rust; a longer one goes through NumPy.
const MAX_LIST_VALUES: usize = 1 << 16;

/// One entry of a list read in Rust: a float (or subclass), an int that fits in i64, or a bool,
/// the values NumPy would turn into a float64 array; None for anything else (NumPy decides).
fn scalar(x: &Bound<'_, PyAny>) -> Option<f64> {
    if let Ok(f) = x.cast::<PyFloat>() {
        return Some(f.value());
    }
    if let Ok(b) = x.cast_exact::<PyBool>() {
        return Some(if b.is_true() { 1.0 } else { 0.0 });
    }
    if x.is_exact_instance_of::<PyInt>() {
        return x.extract::<i64>().ok().map(|i| i as f64);
    }
    None
}

fn scalars<'py>(items: impl ExactSizeIterator<Item = Bound<'py, PyAny>>, out: &mut Vec<f64>) -> Option<()> {
    for x in items {
        out.push(scalar(&x)?);
    }
    Some(())
}

fn seq_items<'py>(obj: &Bound<'py, PyAny>) -> Option<Vec<Bound<'py, PyAny>>> {
    if let Ok(l) = obj.cast::<PyList>() {
        Some(l.iter().collect())
    } else if let Ok(t) = obj.cast::<PyTuple>() {
        Some(t.iter().collect())
    } else {
        None
    }
}

/// The values and shape of a non-empty list or tuple of numbers (1-D) or of equally long
/// non-empty lists or tuples of numbers (2-D), read in Rust; None for anything else (deeper or
/// ragged nesting, other element types, empty), which goes through NumPy.
fn list_values(obj: &Bound<'_, PyAny>) -> Option<(Vec<f64>, Vec<usize>)> {
    let rows = seq_items(obj)?;
    let first = rows.first()?;
    if scalar(first).is_some() {
        if rows.len() > MAX_LIST_VALUES {
            return None;
        }
        let mut v = Vec::with_capacity(rows.len());
        let len = rows.len();
        scalars(rows.into_iter(), &mut v)?;
        return Some((v, vec![len]));
    }
    let cols = seq_items(first)?.len();
    if cols == 0 || rows.len().saturating_mul(cols) > MAX_LIST_VALUES {
        return None;
    }
    let mut v = Vec::with_capacity(rows.len() * cols);
    for r in &rows {
        let items = seq_items(r)?;
        if items.len() != cols {
            return None;
        }
        scalars(items.into_iter(), &mut v)?;
    }
    Some((v, vec![rows.len(), cols]))
}

/// InvalidInputError when an array has more than [`MAX_BATCH_ROWS`] rows.
fn check_rows(shape: &[usize], name: &str) -> PyResult<()> {
    match shape.first() {
        Some(&rows) if shape.len() >= 2 && rows > MAX_BATCH_ROWS => Err(errors::invalid_input(format!(
            "{name}: a batch of {rows} rows is more than the cap of {MAX_BATCH_ROWS} rows (poe_py.MAX_BATCH_ROWS); \
             split it into smaller batches"
        ))),
        _ => Ok(()),
    }
}

/// InvalidInputError naming the first masked entry of a NumPy masked array (a masked entry has
/// no value to compute with; an unmasked masked array is read as its data).
fn check_mask(np: &Bound<'_, PyModule>, obj: &Bound<'_, PyAny>, name: &str) -> PyResult<()> {
    let ma = np.getattr("ma")?;
    if !obj.is_instance(&ma.getattr("MaskedArray")?)? {
        return Ok(());
    }
    let mask = ma.call_method1("getmaskarray", (obj,))?;
    if !mask.call_method0("any")?.is_truthy()? {
        return Ok(());
    }
    let flat: usize = np.call_method1("flatnonzero", (mask,))?.get_item(0)?.extract()?;
    Err(errors::invalid_input(format!(
        "{name}: entry {flat} (flat index) is masked; fill it (numpy.ma.filled) or drop it"
    )))
}

/// InvalidInputError when a batch of `rows` results of `tail` float64 each would exceed
/// [`MAX_BATCH_BYTES`]; called before anything is allocated.
pub fn check_batch_size(rows: usize, tail: &[usize], name: &str) -> PyResult<()> {
    let per_row: usize = tail.iter().product::<usize>().max(1) * std::mem::size_of::<f64>();
    let bytes = rows.saturating_mul(per_row);
    if rows > MAX_BATCH_ROWS || bytes > MAX_BATCH_BYTES {
        return Err(errors::invalid_input(format!(
            "{name}: a batch of {rows} rows would return {rows} × {} float64 ({:.2} GiB), more than the cap of \
             {MAX_BATCH_ROWS} rows and 1 GiB (poe_py.MAX_BATCH_ROWS, poe_py.MAX_BATCH_BYTES); split it into smaller batches",
            fmt_shape(tail),
            bytes as f64 / (1u64 << 30) as f64
        )));
    }
    Ok(())
}

/// InvalidInputError when a result has a NaN or infinite entry: the inputs were so large that
/// float64 arithmetic overflowed (the library computes finite inputs without checking the
/// magnitude of its results). `stride` is the size of one row of a batch (0: a single result);
/// `what` names the quantity.
pub fn check_output(out: &[f64], stride: usize, what: &str) -> PyResult<()> {
    let Some(i) = poe_core::first_non_finite(out) else { return Ok(()) };
    let row = (stride > 0).then(|| i / stride);
    let entry = if stride > 0 { i % stride } else { i };
    Err(not_finite(what, row, entry, &format!(", is {}", out[i])))
}

/// The InvalidInputError of a result that overflowed float64: `what` (the Python name of the
/// result), its row in a batch and its (flat) entry.
fn not_finite(what: &str, row: Option<usize>, entry: usize, value: &str) -> PyErr {
    let at = row.map_or(String::new(), |r| format!("row {r}: "));
    errors::invalid_input(format!(
        "{at}the result {what} is not finite (entry {entry}, flat index{value}): an input is too large for float64 \
         arithmetic (overflow); scale the inputs down"
    ))
}

/// The exception of a poe-core error while computing the result `what` (of batch row `row`):
/// a result poe-core found non-finite is reported like [`check_output`] does, by its Python
/// name; every other error as `errors::core` maps it.
pub fn result_error(e: &poe_core::Error, what: &str, row: Option<usize>) -> PyErr {
    match (e, row) {
        (poe_core::Error::NonFiniteResult { index, .. }, _) => not_finite(what, row, *index, ""),
        (_, Some(r)) => errors::core_with_context(e, &format!("row {r}")),
        (_, None) => errors::core(e),
    }
}

/// An optional array argument.
pub fn opt_array<'py>(obj: Option<&Bound<'py, PyAny>>, name: &'static str) -> PyResult<Option<In<'py>>> {
    match obj {
        None => Ok(None),
        Some(o) if o.is_none() => Ok(None),
        Some(o) => array(o, name).map(Some),
    }
}

/// A fresh C-contiguous float64 array of `shape`, filled by `fill` (which must write every
/// element).
pub fn new_array<'py>(py: Python<'py>, shape: &[usize], fill: impl FnOnce(&mut [f64])) -> Bound<'py, PyAny> {
    // SAFETY: f64 is plain data, so the uninitialised array is safe to drop; it is zeroed below
    // before anything reads it (cheaper than PyArray::zeros, which goes through NumPy's calloc).
    let arr = unsafe { PyArray::<f64, _>::new(py, IxDyn(shape), false) };
    // SAFETY: the array was just created and is not shared with Python or other Rust code yet.
    if let Ok(s) = unsafe { arr.as_slice_mut() } {
        s.fill(0.0);
        fill(s);
    }
    arr.into_any()
}

/// `a` (a float64 array this module made) if every entry is finite, else [`check_output`]'s
/// error naming `what`.
pub fn checked<'py>(a: Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyAny>> {
    {
        let arr = a.cast::<PyArrayDyn<f64>>()?.readonly();
        check_output(arr.as_slice().map_err(|e| errors::internal(e.to_string()))?, 0, what)?;
    }
    Ok(a)
}

/// Wraps a Vec (C order) as an array of `shape` without copying.
pub fn from_vec<'py>(py: Python<'py>, v: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    let a = ArrayD::from_shape_vec(IxDyn(shape), v).map_err(|e| errors::internal(format!("array shape: {e}")))?;
    Ok(PyArray::from_owned_array(py, a).into_any())
}

pub fn vec1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyAny> {
    PyArray::from_slice(py, v).into_any()
}

/// Writes T as a row-major 4×4 homogeneous matrix.
#[inline]
pub fn write_pose(out: &mut [f64], t: &Pose) {
    for i in 0..3 {
        for j in 0..3 {
            out[4 * i + j] = t.rotation[(i, j)];
        }
        out[4 * i + 3] = t.translation[i];
    }
    out[12] = 0.0;
    out[13] = 0.0;
    out[14] = 0.0;
    out[15] = 1.0;
}

pub fn pose_to_py<'py>(py: Python<'py>, t: &Pose) -> Bound<'py, PyAny> {
    new_array(py, &[4, 4], |o| write_pose(o, t))
}

pub fn poses_to_py<'py>(py: Python<'py>, ts: &[Pose]) -> PyResult<Bound<'py, PyAny>> {
    let mut v = vec![0.0; 16 * ts.len()];
    for (o, t) in v.chunks_mut(16).zip(ts) {
        write_pose(o, t);
    }
    from_vec(py, v, &[ts.len(), 4, 4])
}

/// A row-major 4×4 slice as a matrix.
pub fn matrix4(s: &[f64]) -> Matrix4<f64> {
    Matrix4::from_row_slice(&s[..16])
}

/// A row-major 3×3 slice as a matrix.
pub fn matrix3(s: &[f64]) -> Matrix3<f64> {
    Matrix3::from_row_slice(&s[..9])
}

/// Reads a 4×4 pose, checking it is in SE(3) to `poe_core::tolerance::ROTATION`
/// (InvalidInputError otherwise).
pub fn pose_from_slice(s: &[f64], name: &str) -> PyResult<Pose> {
    if let Some(i) = poe_core::first_non_finite(s) {
        return Err(errors::invalid_input(format!("{name}[{}, {}] is not a finite number", i / 4, i % 4)));
    }
    Pose::try_from_matrix(&matrix4(s), poe_core::tolerance::ROTATION).map_err(|dev| {
        errors::invalid_input(format!(
            "{name} is not a rigid transform in SE(3): its rotation deviates from orthonormal (or its last row from [0, 0, 0, 1]) by {dev:.3e}"
        ))
    })
}

/// A 4×4 pose argument.
pub fn pose_arg(obj: &Bound<'_, PyAny>, name: &'static str) -> PyResult<Pose> {
    let a = array(obj, name)?.expect(&[4, 4])?;
    pose_from_slice(a.slice(), name)
}

/// A 3-vector argument (`default` when None).
pub fn vec3_arg(obj: Option<&Bound<'_, PyAny>>, name: &'static str, default: Vector3<f64>) -> PyResult<Vector3<f64>> {
    match opt_array(obj, name)? {
        None => Ok(default),
        Some(a) => Ok(Vector3::from_row_slice(a.expect(&[3])?.slice())),
    }
}

/// A 6-vector argument (`default` when None).
pub fn vec6_arg(obj: Option<&Bound<'_, PyAny>>, name: &'static str, default: Vector6<f64>) -> PyResult<Vector6<f64>> {
    match opt_array(obj, name)? {
        None => Ok(default),
        Some(a) => Ok(Vector6::from_row_slice(a.expect(&[6])?.slice())),
    }
}

/// Runs `f(model, data, row, out_row)` for every row of a batch on the rayon pool with the GIL
/// released, one [`Data`] per worker. `out` has `rows · stride` entries. Returns the first
/// failing row and its error.
pub fn batch<F>(
    py: Python<'_>,
    model: &Model,
    rows: usize,
    stride: usize,
    f: F,
) -> Result<Vec<f64>, (usize, poe_core::Error)>
where
    F: Fn(&Model, &mut Data, usize, &mut [f64]) -> Result<(), poe_core::Error> + Sync + Send,
{
    let mut out = vec![0.0; rows * stride];
    if rows == 0 || stride == 0 {
        return Ok(out);
    }
    py.detach(|| {
        out.par_chunks_mut(stride)
            .enumerate()
            .with_min_len(MIN_ROWS_PER_TASK)
            .try_for_each_init(|| Data::new(model), |data, (k, o)| f(model, data, k, o).map_err(|e| (k, e)))
    })?;
    Ok(out)
}
