//! numpy ⇄ nalgebra conversion at the Python boundary: argument extraction with shape and
//! type checks, the single-or-batch calling convention, and output arrays.
//!
//! The calling convention of every per-pose method: each array argument is either one row of
//! shape `(W,)` or a batch of shape `(N, W)`; all array arguments of a call must agree (all
//! single, or all batches of the same `N`). A single call runs with the GIL held (the work is
//! sub-microsecond); a batch is copied once (one `memcpy` from a C-contiguous float64 array,
//! a conversion from anything else), computed with the GIL released ([`Python::detach`]) on
//! `threads=` threads ([`split_rows`]), and, for results that are rows of numbers, written
//! straight into the numpy array returned ([`Output::WIDTH`]).
//!
//! numpy arrays are row-major and nalgebra matrices column-major: every matrix output goes
//! through [`matrix6_rows`] / [`matrix3_rows`], which lay the matrix out row by row.

use hexa_core::kinematics::parameters::{ParameterJacobian, N_PARAMETERS};
use hexa_core::kinematics::singularity::SingularityReport;
use hexa_core::{HexaError, JointModel, Matrix3, Matrix6, Vector3, Vector6};
use numpy::ndarray::aview2;
use numpy::prelude::*;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyOverflowError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyFloat, PyInt, PyList, PyTuple};

use crate::errors::{invalid_argument, to_pyerr, IntoPyResult};
use crate::results::PySingularityReport;

/// One row of `W` numbers, or a batch of rows.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Rows<const W: usize> {
    /// An argument of shape `(W,)`.
    One([f64; W]),
    /// An argument of shape `(N, W)`.
    Many(Vec<[f64; W]>),
}

impl<const W: usize> Rows<W> {
    /// `None` for a single row, `Some(N)` for a batch.
    pub(crate) fn batch_len(&self) -> Option<usize> {
        match self {
            Rows::One(_) => None,
            Rows::Many(v) => Some(v.len()),
        }
    }
}

/// Formats a shape as Python prints a tuple: `(6,)`, `(3, 5)`, `()`.
pub(crate) fn shape_str(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => {
            let parts: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
            format!("({})", parts.join(", "))
        }
    }
}

fn expected_rows<const W: usize>() -> String {
    format!("({W},) or (N, {W})")
}

fn to_row<const W: usize>(s: &[f64]) -> [f64; W] {
    let mut out = [0.0; W];
    out.copy_from_slice(s);
    out
}

static NP_ASARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static NP_ASCONTIGUOUSARRAY: PyOnceLock<Py<PyAny>> = PyOnceLock::new();
static NP_FLOAT64: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

/// Reads a C-contiguous float64 array of shape `(W,)` or `(N, W)`; `Ok(None)` when `obj` is
/// not such an array (another dtype, strided, not an ndarray), so the caller converts it.
fn rows_fast<const W: usize>(
    py: Python<'_>,
    obj: &Bound<'_, PyAny>,
    name: &str,
) -> PyResult<Option<Rows<W>>> {
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        let n = a.len();
        if n != W {
            return Err(shape_error::<W>(py, name, &[n]));
        }
        // `as_slice` accepts Fortran order too; only C order is row by row.
        if !a.is_c_contiguous() {
            return Ok(None);
        }
        if let Ok(ro) = a.try_readonly() {
            if let Ok(s) = ro.as_slice() {
                return Ok(Some(Rows::One(to_row(s))));
            }
        }
        return Ok(None);
    }
    if let Ok(a) = obj.cast::<PyArray2<f64>>() {
        let shape = a.shape();
        if shape[1] != W {
            return Err(shape_error::<W>(py, name, shape));
        }
        if !a.is_c_contiguous() {
            return Ok(None);
        }
        if let Ok(ro) = a.try_readonly() {
            if let Ok(s) = ro.as_slice() {
                return Ok(Some(Rows::Many(s.chunks_exact(W).map(to_row).collect())));
            }
        }
        return Ok(None);
    }
    // A plain list or tuple of W Python floats or ints (the common hand-typed pose).
    let seq = if let Ok(l) = obj.cast_exact::<PyList>() {
        Some(l.as_sequence().clone())
    } else if let Ok(t) = obj.cast_exact::<PyTuple>() {
        Some(t.as_sequence().clone())
    } else {
        None
    };
    if let Some(seq) = seq {
        if seq.len().ok() == Some(W) {
            let mut out = [0.0; W];
            for (k, slot) in out.iter_mut().enumerate() {
                let item = seq.get_item(k)?;
                if let Ok(f) = item.cast_exact::<PyFloat>() {
                    *slot = f.value();
                } else if item.is_exact_instance_of::<PyInt>() {
                    match item.extract::<f64>() {
                        Ok(v) => *slot = v,
                        Err(_) => return Ok(None),
                    }
                } else {
                    return Ok(None);
                }
            }
            return Ok(Some(Rows::One(out)));
        }
    }
    Ok(None)
}

fn shape_error<const W: usize>(py: Python<'_>, name: &str, shape: &[usize]) -> PyErr {
    invalid_argument(
        py,
        name,
        format!(
            "expected shape {}, got {}",
            expected_rows::<W>(),
            shape_str(shape)
        ),
    )
}

/// Extracts an argument of shape `(W,)` or `(N, W)` as `W`-rows.
///
/// Accepts anything numpy turns into an array of real numbers (ints, floats; not bools,
/// complex numbers, strings or objects). Raises `HexapodError` (a `ValueError`) naming
/// `name` and the expected shape otherwise. Finiteness is checked by the core, which names
/// the argument and the index.
pub(crate) fn rows<const W: usize>(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Rows<W>> {
    let py = obj.py();
    if let Some(r) = rows_fast::<W>(py, obj, name)? {
        return Ok(r);
    }
    let asarray = NP_ASARRAY.import(py, "numpy", "asarray")?;
    let arr = asarray.call1((obj,)).map_err(|e| {
        // Only conversion failures are the caller's input; anything else (KeyboardInterrupt,
        // MemoryError, …) goes through untouched.
        if !(e.is_instance_of::<PyValueError>(py)
            || e.is_instance_of::<PyTypeError>(py)
            || e.is_instance_of::<PyOverflowError>(py))
        {
            return e;
        }
        invalid_argument(
            py,
            name,
            format!(
                "expected an array of real numbers of shape {}, got a {} that numpy cannot convert ({})",
                expected_rows::<W>(),
                type_name(obj),
                exception_text(py, &e)
            ),
        )
    })?;
    let arr = arr.cast::<numpy::PyUntypedArray>().map_err(|_| {
        invalid_argument(
            py,
            name,
            format!("expected an array of real numbers, got {}", type_name(obj)),
        )
    })?;
    let kind = arr.dtype().kind();
    if !matches!(kind, b'f' | b'i' | b'u') {
        let what = if obj.is_instance_of::<numpy::PyUntypedArray>() {
            format!("an array of dtype {}", dtype_name(arr))
        } else {
            format!("{} (numpy dtype {})", type_name(obj), dtype_name(arr))
        };
        return Err(invalid_argument(
            py,
            name,
            format!("expected real numbers, got {what}"),
        ));
    }
    let shape = arr.shape();
    let shape_ok = match shape {
        [n] => *n == W,
        [_, w] => *w == W,
        _ => false,
    };
    if !shape_ok {
        return Err(shape_error::<W>(py, name, shape));
    }
    let contiguous = NP_ASCONTIGUOUSARRAY.import(py, "numpy", "ascontiguousarray")?;
    let float64 = NP_FLOAT64.import(py, "numpy", "float64")?;
    let converted = contiguous.call1((arr, float64))?;
    match rows_fast::<W>(py, &converted, name)? {
        Some(r) => Ok(r),
        None => Err(invalid_argument(
            py,
            name,
            format!(
                "could not be read as a float64 array of shape {}",
                expected_rows::<W>()
            ),
        )),
    }
}

fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".to_owned())
}

fn dtype_name(arr: &Bound<'_, numpy::PyUntypedArray>) -> String {
    arr.dtype()
        .str()
        .map(|s| s.to_string())
        .unwrap_or_else(|_| "?".to_owned())
}

fn exception_text(py: Python<'_>, e: &PyErr) -> String {
    let ty = e
        .get_type(py)
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "Exception".to_owned());
    format!("{ty}: {}", e.value(py))
}

/// One argument of a per-pose call: one row, or a batch of rows one after another.
///
/// A batch is copied while the GIL is held, even from a C-contiguous float64 array (one
/// `memcpy`): computed on afterwards without the GIL, a borrowed array could be written by
/// another Python thread in the middle of the call.
enum Arg {
    One([f64; 6]),
    Many(Copied),
}

impl Arg {
    fn batch_len(&self) -> Option<usize> {
        match self {
            Arg::One(_) => None,
            Arg::Many(b) => Some(b.len() / 6),
        }
    }
}

/// Most numbers a batch's input copy keeps for the thread's next call (16 MiB: 349 525 rows of six).
const KEEP_NUMBERS: usize = 2 << 20;

/// Most input copies kept per thread: the most six-vector arguments a call takes.
const KEEP_COPIES: usize = 3;

thread_local! {
    /// The input copies of this thread's last batch calls, for its next ones: a fresh copy
    /// is fresh memory, and first touching it costs a page fault per 4 KB (about 2 µs in a
    /// VM, as much as the inverse kinematics of 40 poses), at every call of a loop.
    static SPARE: core::cell::RefCell<Vec<Vec<f64>>> = const { core::cell::RefCell::new(Vec::new()) };
}

/// A batch argument's copy; its memory goes back to the thread's [`SPARE`] copies when
/// dropped (if small enough), for the next call.
pub(crate) struct Copied(Vec<f64>);

impl Copied {
    /// `s` copied into the smallest spare copy that holds it, or into new memory of its
    /// size when none does (the spare copies stay for the calls they fit) or when it is too
    /// large to be kept.
    fn of(s: &[f64]) -> Self {
        if s.len() > KEEP_NUMBERS {
            return Copied(s.to_vec());
        }
        let spare = SPARE.try_with(|p| {
            let mut p = p.borrow_mut();
            let fits = (0..p.len())
                .filter(|&k| p[k].capacity() >= s.len())
                .min_by_key(|&k| p[k].capacity());
            fits.map(|k| p.swap_remove(k))
        });
        let mut v = spare
            .ok()
            .flatten()
            .unwrap_or_else(|| Vec::with_capacity(s.len()));
        v.clear();
        v.extend_from_slice(s);
        Copied(v)
    }
}

impl core::ops::Deref for Copied {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.0
    }
}

impl core::fmt::Debug for Copied {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "Copied({} numbers)", self.0.len())
    }
}

impl Drop for Copied {
    fn drop(&mut self) {
        let v = core::mem::take(&mut self.0);
        if v.capacity() == 0 || v.capacity() > KEEP_NUMBERS {
            return;
        }
        // `try_with`: at thread exit the spare copies may be gone already.
        let _ = SPARE.try_with(|p| {
            let mut p = p.borrow_mut();
            if p.len() < KEEP_COPIES {
                p.push(v);
            } else if let Some(small) = p.iter_mut().min_by_key(|x| x.capacity()) {
                if small.capacity() < v.capacity() {
                    *small = v;
                }
            }
        });
    }
}

/// [`rows`] for six numbers per row, read with one copy from a float64 array in C order.
fn arg(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Arg> {
    if let Ok(a) = obj.cast::<PyArray2<f64>>() {
        if a.shape()[1] == 6 && a.is_c_contiguous() {
            if let Ok(ro) = a.try_readonly() {
                if let Ok(s) = ro.as_slice() {
                    return Ok(Arg::Many(Copied::of(s)));
                }
            }
        }
    }
    Ok(match rows::<6>(obj, name)? {
        Rows::One(r) => Arg::One(r),
        Rows::Many(v) => Arg::Many(Copied(v.into_flattened())),
    })
}

/// The arguments of one call after [`collect`]: `K` six-vectors, or a batch of them.
#[derive(Debug)]
pub(crate) enum Args<const K: usize> {
    /// A single call.
    One([Vector6; K]),
    /// A batch call: `K` arguments of `N` rows each, the rows one after another.
    Many(Vec<Copied>),
}

fn layout_str(n: Option<usize>) -> String {
    match n {
        None => "(6,)".to_owned(),
        Some(n) => format!("({n}, 6)"),
    }
}

/// Extracts `K` six-vector arguments and checks that they agree: all single, or all batches
/// with the same number of rows. A mismatch raises `HexapodError` naming the argument.
pub(crate) fn collect<const K: usize>(args: [(&Bound<'_, PyAny>, &str); K]) -> PyResult<Args<K>> {
    let mut one = [Vector6::zeros(); K];
    let mut many: Vec<Copied> = Vec::new();
    let mut layout: Option<Option<usize>> = None;
    for (k, (obj, name)) in args.iter().enumerate() {
        let r = arg(obj, name)?;
        let this = r.batch_len();
        match layout {
            None => layout = Some(this),
            Some(first) if first != this => {
                return Err(invalid_argument(
                    obj.py(),
                    name,
                    format!(
                        "expected shape {} to match {}, got {}",
                        layout_str(first),
                        args[0].1,
                        layout_str(this)
                    ),
                ));
            }
            Some(_) => {}
        }
        match r {
            Arg::One(v) => one[k] = Vector6::from(v),
            Arg::Many(b) => many.push(b),
        }
    }
    if many.is_empty() {
        Ok(Args::One(one))
    } else {
        Ok(Args::Many(many))
    }
}

/// Most threads a batch call takes (`threads=`); more than the machine's cores only adds
/// switching.
pub(crate) const MAX_THREADS: usize = 256;

/// Fewest rows a thread of a batch gets: starting a thread costs about as much as computing
/// this many of the cheapest rows (ik), so smaller batches use fewer threads.
pub(crate) const MIN_ROWS_PER_THREAD: usize = 1024;

/// The same for rows of about 20 µs (the derivatives, a linearisation): a thread's start is
/// a few of them.
pub(crate) const COSTLY_ROWS_PER_THREAD: usize = 16;

/// The `threads=` of a batch call: `0` is one per core, else at most [`MAX_THREADS`].
pub(crate) fn thread_count(py: Python<'_>, threads: i64) -> PyResult<usize> {
    match usize::try_from(threads) {
        Ok(0) => Ok(std::thread::available_parallelism().map_or(1, |n| n.get())),
        Ok(t) if t <= MAX_THREADS => Ok(t),
        _ => Err(invalid_argument(
            py,
            "threads",
            format!("must be 0 (one per core) or 1 to {MAX_THREADS}, got {threads}"),
        )),
    }
}

/// A batch's outcome: success, or the first failing row and its error.
pub(crate) type RowsResult = Result<(), (usize, HexaError)>;

/// Runs `work(first_row, chunk)` over `out`, `width` items per row, split into contiguous
/// chunks of rows, one per thread (the calling thread takes the first; at most `threads`,
/// each of at least [`MIN_ROWS_PER_THREAD`] rows). When `work` computes each row from that
/// row alone, every row's result is the same on any number of threads, and so is the error:
/// each chunk stops at its first failing row, and the earliest chunk's wins, the first
/// failing row of the whole batch.
pub(crate) fn split_rows<T: Send>(
    out: &mut [T],
    width: usize,
    threads: usize,
    work: &(dyn Fn(usize, &mut [T]) -> RowsResult + Sync),
) -> RowsResult {
    split_rows_of(out, width, threads, MIN_ROWS_PER_THREAD, work)
}

/// [`split_rows`] with at least `min_rows` rows a thread (rows dearer than `ik`'s).
pub(crate) fn split_rows_of<T: Send>(
    out: &mut [T],
    width: usize,
    threads: usize,
    min_rows: usize,
    work: &(dyn Fn(usize, &mut [T]) -> RowsResult + Sync),
) -> RowsResult {
    let n = out.len().checked_div(width).unwrap_or(0);
    let threads = threads.min(n / min_rows.max(1)).max(1);
    if threads == 1 {
        return work(0, out);
    }
    let per = n.div_ceil(threads);
    std::thread::scope(|s| {
        let mut chunks = out.chunks_mut(per * width);
        let first = chunks.next();
        let others: Vec<_> = chunks
            .enumerate()
            .map(|(k, c)| s.spawn(move || work((k + 1) * per, c)))
            .collect();
        let mut result = first.map_or(Ok(()), |c| work(0, c));
        for h in others {
            let r = h.join().unwrap_or_else(|e| std::panic::resume_unwind(e));
            if result.is_ok() {
                result = r;
            }
        }
        result
    })
}

/// A value a per-pose method returns, convertible to Python alone or as a batch.
pub(crate) trait Output: Sized + Send {
    /// Numbers in one result when a batch of them is one float64 array of shape
    /// `(N, *ROW)`, written in place by [`Output::write`]; 0 when it is not.
    const WIDTH: usize = 0;
    /// The shape of one result, when [`Output::WIDTH`] is not 0.
    const ROW: &'static [usize] = &[];
    /// Fewest rows a thread of a batch gets ([`COSTLY_ROWS_PER_THREAD`] for dear results).
    const MIN_ROWS: usize = MIN_ROWS_PER_THREAD;
    /// Writes the result's [`Output::WIDTH`] numbers, in numpy's order.
    fn write(&self, _out: &mut [f64]) {}
    /// The Python value of one result.
    fn single<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>>;
    /// The Python value of a batch of results (a leading axis of length `N`).
    fn batch<'py>(items: Vec<Self>, py: Python<'py>) -> PyResult<Bound<'py, PyAny>>;
}

impl Output for Vector6 {
    const WIDTH: usize = 6;
    const ROW: &'static [usize] = &[6];
    fn write(&self, out: &mut [f64]) {
        out.copy_from_slice(self.as_slice());
    }
    /// `(6,)`, batch `(N, 6)`.
    fn single<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(PyArray1::from_slice(py, self.as_slice()).into_any())
    }
    fn batch<'py>(items: Vec<Self>, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = items.len();
        let flat: Vec<f64> = items.iter().flat_map(|v| v.iter().copied()).collect();
        Ok(PyArray1::from_vec(py, flat).reshape([n, 6])?.into_any())
    }
}

impl Output for Matrix6 {
    const WIDTH: usize = 36;
    const ROW: &'static [usize] = &[6, 6];
    fn write(&self, out: &mut [f64]) {
        out.copy_from_slice(matrix6_rows(self).as_flattened());
    }
    /// `(6, 6)`, batch `(N, 6, 6)`, row-major.
    fn single<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(matrix6_out(py, &self).into_any())
    }
    fn batch<'py>(items: Vec<Self>, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = items.len();
        let mut flat: Vec<f64> = Vec::with_capacity(36 * n);
        for m in &items {
            flat.extend(matrix6_rows(m).iter().flatten());
        }
        Ok(PyArray1::from_vec(py, flat).reshape([n, 6, 6])?.into_any())
    }
}

/// Three 6×6 derivatives of one state as a tuple of three `(6, 6)` arrays; of a batch, a
/// tuple of three `(N, 6, 6)` arrays.
fn three_matrices<'py>(py: Python<'py>, items: Vec<[Matrix6; 3]>) -> PyResult<Bound<'py, PyAny>> {
    let column = |k: usize| -> PyResult<Bound<'py, PyAny>> {
        Matrix6::batch(items.iter().map(|m| m[k]).collect(), py)
    };
    Ok(PyTuple::new(py, [column(0)?, column(1)?, column(2)?])?.into_any())
}

/// `(dF_dq, dF_dqd, dF_dqdd)`.
impl Output for hexa_core::dynamics::InverseDynamicsDerivatives {
    const MIN_ROWS: usize = COSTLY_ROWS_PER_THREAD;
    fn single<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let [a, b, c] = [self.d_q, self.d_qd, self.d_qdd].map(|m| matrix6_out(py, &m));
        Ok(PyTuple::new(py, [a, b, c])?.into_any())
    }
    fn batch<'py>(items: Vec<Self>, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        three_matrices(
            py,
            items
                .into_iter()
                .map(|d| [d.d_q, d.d_qd, d.d_qdd])
                .collect(),
        )
    }
}

/// `(dqdd_dq, dqdd_dqd, dqdd_dF)`.
impl Output for hexa_core::dynamics::ForwardDynamicsDerivatives {
    const MIN_ROWS: usize = COSTLY_ROWS_PER_THREAD;
    fn single<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let [a, b, c] = [self.d_q, self.d_qd, self.d_f].map(|m| matrix6_out(py, &m));
        Ok(PyTuple::new(py, [a, b, c])?.into_any())
    }
    fn batch<'py>(items: Vec<Self>, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        three_matrices(
            py,
            items.into_iter().map(|d| [d.d_q, d.d_qd, d.d_f]).collect(),
        )
    }
}

impl Output for ParameterJacobian {
    const WIDTH: usize = 6 * N_PARAMETERS;
    const ROW: &'static [usize] = &[6, N_PARAMETERS];
    fn write(&self, out: &mut [f64]) {
        // Row-major: nalgebra stores columns, so the transpose's storage is the rows.
        out.copy_from_slice(self.transpose().as_slice());
    }
    /// `(6, 42)`, batch `(N, 6, 42)`, row-major.
    fn single<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut flat = vec![0.0; Self::WIDTH];
        self.write(&mut flat);
        Ok(PyArray1::from_vec(py, flat)
            .reshape([6, N_PARAMETERS])?
            .into_any())
    }
    fn batch<'py>(items: Vec<Self>, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = items.len();
        let mut flat = vec![0.0; Self::WIDTH * n];
        for (m, out) in items.iter().zip(flat.chunks_exact_mut(Self::WIDTH)) {
            m.write(out);
        }
        Ok(PyArray1::from_vec(py, flat)
            .reshape([n, 6, N_PARAMETERS])?
            .into_any())
    }
}

impl Output for Matrix3 {
    const WIDTH: usize = 9;
    const ROW: &'static [usize] = &[3, 3];
    fn write(&self, out: &mut [f64]) {
        out.copy_from_slice(matrix3_rows(self).as_flattened());
    }
    /// `(3, 3)`, batch `(N, 3, 3)`, row-major.
    fn single<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(matrix3_out(py, &self).into_any())
    }
    fn batch<'py>(items: Vec<Self>, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrices3_out(py, &items)
    }
}

/// `N` 3×3 matrices as an `(N, 3, 3)` array, row-major.
pub(crate) fn matrices3_out<'py>(
    py: Python<'py>,
    items: &[Matrix3],
) -> PyResult<Bound<'py, PyAny>> {
    let n = items.len();
    let mut flat: Vec<f64> = Vec::with_capacity(9 * n);
    for m in items {
        flat.extend(matrix3_rows(m).iter().flatten());
    }
    Ok(PyArray1::from_vec(py, flat).reshape([n, 3, 3])?.into_any())
}

/// Reads rotation matrices: shape `(3, 3)` (one) or `(N, 3, 3)` (a batch), as rows of nine
/// numbers in row-major order. Other shapes and non-real dtypes raise `HexapodError` naming
/// `name`.
pub(crate) fn rotations(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Rows<9>> {
    let py = obj.py();
    let asarray = NP_ASARRAY.import(py, "numpy", "asarray")?;
    let arr = asarray.call1((obj,)).map_err(|e| {
        invalid_argument(
            py,
            name,
            format!(
                "expected real numbers of shape (3, 3) or (N, 3, 3), got a {} that numpy cannot convert ({})",
                type_name(obj),
                exception_text(py, &e)
            ),
        )
    })?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        return Err(invalid_argument(
            py,
            name,
            format!(
                "expected real numbers, got {} of numpy dtype kind {kind:?}",
                type_name(obj)
            ),
        ));
    }
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    let flat = match shape.as_slice() {
        [3, 3] => arr.call_method1("reshape", (9,))?,
        [_, 3, 3] => arr.call_method1("reshape", (shape[0], 9))?,
        _ => {
            return Err(invalid_argument(
                py,
                name,
                format!(
                    "expected shape (3, 3) or (N, 3, 3), got {}",
                    shape_str(&shape)
                ),
            ))
        }
    };
    rows::<9>(&flat, name)
}

/// The 3×3 matrix of nine row-major numbers.
pub(crate) fn matrix3_from_rows(r: &[f64; 9]) -> Matrix3 {
    Matrix3::new(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8])
}

impl Output for SingularityReport {
    /// A `SingularityReport` of floats and bools; for a batch, of arrays of shape `(N,)`.
    fn single<'py>(self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = |x: f64| PyFloat::new(py, x).into_any().unbind();
        let b = |x: bool| PyBool::new(py, x).to_owned().into_any().unbind();
        let r = PySingularityReport {
            det_j1inv: v(self.det_j1inv),
            cond_j1inv: v(self.cond_j1inv),
            formulation_margin: v(self.formulation_margin),
            det_jinv: v(self.det_jinv),
            near_configuration_singularity: b(self.near_configuration_singularity()),
            near_formulation_singularity: b(self.near_formulation_singularity()),
        };
        Ok(Bound::new(py, r)?.into_any())
    }
    fn batch<'py>(items: Vec<Self>, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let col = |f: fn(&SingularityReport) -> f64| {
            let v: Vec<f64> = items.iter().map(f).collect();
            PyArray1::from_vec(py, v).into_any().unbind()
        };
        let flag = |f: fn(&SingularityReport) -> bool| {
            let v: Vec<bool> = items.iter().map(f).collect();
            PyArray1::from_vec(py, v).into_any().unbind()
        };
        let r = PySingularityReport {
            det_j1inv: col(|r| r.det_j1inv),
            cond_j1inv: col(|r| r.cond_j1inv),
            formulation_margin: col(|r| r.formulation_margin),
            det_jinv: col(|r| r.det_jinv),
            near_configuration_singularity: flag(|r| r.near_configuration_singularity()),
            near_formulation_singularity: flag(|r| r.near_formulation_singularity()),
        };
        Ok(Bound::new(py, r)?.into_any())
    }
}

/// The single-or-batch calling convention for a function of `K` six-vectors: extracts and
/// checks the arguments ([`collect`]), calls `f` once (GIL held) or per row (GIL released,
/// on up to `threads` threads: [`split_rows`]), and converts the result ([`Output`]).
/// Errors of a batch row say the row.
pub(crate) fn apply<'py, const K: usize, O, F>(
    py: Python<'py>,
    args: [(&Bound<'py, PyAny>, &str); K],
    threads: usize,
    f: F,
) -> PyResult<Bound<'py, PyAny>>
where
    O: Output,
    F: Fn(&[Vector6; K]) -> hexa_core::Result<O> + Sync,
{
    let batch = match collect(args)? {
        Args::One(a) => return f(&a).py_err(py)?.single(py),
        Args::Many(batch) => batch,
    };
    let n = batch.first().map_or(0, |b| b.len() / 6);
    let inputs = &batch;
    let row = |i: usize| -> [Vector6; K] {
        core::array::from_fn(|k| Vector6::from_column_slice(&inputs[k][6 * i..6 * i + 6]))
    };
    if O::WIDTH > 0 {
        let out = PyArray1::<f64>::zeros(py, n * O::WIDTH, false);
        {
            let mut rw = out.try_readwrite()?;
            let flat = rw.as_slice_mut()?;
            py.detach(|| {
                split_rows_of(flat, O::WIDTH, threads, O::MIN_ROWS, &|first, chunk| {
                    for (j, slot) in chunk.chunks_exact_mut(O::WIDTH).enumerate() {
                        let i = first + j;
                        f(&row(i)).map_err(|e| (i, e))?.write(slot);
                    }
                    Ok(())
                })
            })
            .map_err(|(i, e)| to_pyerr(py, e, Some(i)))?;
        }
        let shape: Vec<usize> = core::iter::once(n).chain(O::ROW.iter().copied()).collect();
        Ok(out.reshape(shape)?.into_any())
    } else {
        let mut out: Vec<Option<O>> = (0..n).map(|_| None).collect();
        py.detach(|| {
            split_rows_of(&mut out, 1, threads, O::MIN_ROWS, &|first, chunk| {
                for (j, slot) in chunk.iter_mut().enumerate() {
                    let i = first + j;
                    *slot = Some(f(&row(i)).map_err(|e| (i, e))?);
                }
                Ok(())
            })
        })
        .map_err(|(i, e)| to_pyerr(py, e, Some(i)))?;
        O::batch(out.into_iter().flatten().collect(), py)
    }
}

/// The rows of a 6×6 matrix (numpy order).
pub(crate) fn matrix6_rows(m: &Matrix6) -> [[f64; 6]; 6] {
    core::array::from_fn(|r| core::array::from_fn(|c| m[(r, c)]))
}

/// The rows of a 3×3 matrix (numpy order).
pub(crate) fn matrix3_rows(m: &Matrix3) -> [[f64; 3]; 3] {
    core::array::from_fn(|r| core::array::from_fn(|c| m[(r, c)]))
}

/// A 6×6 matrix as a `(6, 6)` array.
pub(crate) fn matrix6_out<'py>(py: Python<'py>, m: &Matrix6) -> Bound<'py, PyArray2<f64>> {
    PyArray2::from_array(py, &aview2(&matrix6_rows(m)))
}

/// A 3×3 matrix as a `(3, 3)` array.
pub(crate) fn matrix3_out<'py>(py: Python<'py>, m: &Matrix3) -> Bound<'py, PyArray2<f64>> {
    PyArray2::from_array(py, &aview2(&matrix3_rows(m)))
}

/// A 3-vector as a `(3,)` array.
pub(crate) fn vector3_out<'py>(py: Python<'py>, v: &Vector3) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v.as_slice())
}

/// Six 3-vectors (one per strut) as a `(6, 3)` array, one row per strut.
pub(crate) fn points_out<'py>(py: Python<'py>, p: &[Vector3; 6]) -> Bound<'py, PyArray2<f64>> {
    let rows: [[f64; 3]; 6] = core::array::from_fn(|i| [p[i].x, p[i].y, p[i].z]);
    PyArray2::from_array(py, &aview2(&rows))
}

/// One row of N numbers (shape (N,)): a batch is refused naming `name` and, in `hint`, the
/// call that takes one (e.g. "workspace_report takes one pose (in_workspace takes a batch)").
pub(crate) fn one_row<const N: usize>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    hint: &str,
) -> PyResult<[f64; N]> {
    match rows::<N>(obj, name)? {
        Rows::One(v) => Ok(v),
        Rows::Many(_) => Err(invalid_argument(
            obj.py(),
            name,
            if hint.is_empty() {
                format!("expected shape ({N},)")
            } else {
                format!("expected shape ({N},): {hint}")
            },
        )),
    }
}

/// The error of two arguments whose shapes do not pair up: `argument` of shape `got` (e.g.
/// `"(6,)"`, `"(4, 6)"`) against `other` of shape `theirs`.
pub(crate) fn shape_mismatch(
    py: Python<'_>,
    argument: &str,
    got: &str,
    other: &str,
    theirs: &str,
) -> PyErr {
    invalid_argument(
        py,
        argument,
        format!("shape {got} does not match {other} of shape {theirs}"),
    )
}

/// The shape of a single row (`(w)`) or of a batch of `n` (`(n, w)`), `w` the row's shape
/// without its parentheses (`"6,"`, `"3, 3"`).
pub(crate) fn shape_of(n: Option<usize>, w: &str) -> String {
    match n {
        None => format!("({w})"),
        Some(n) => format!("({n}, {})", w.trim_end_matches(',')),
    }
}

/// The joint model of a `friction=` keyword.
pub(crate) fn joint_model(friction: bool) -> JointModel {
    if friction {
        JointModel::Coulomb
    } else {
        JointModel::Frictionless
    }
}

/// Methods of `hexapod.Machine` over states of shape (6,) or (N, 6) each (batches with the GIL
/// released, see [`apply`]), each a call of the core: `name(q, qd) => core` calls
/// `core(machine, q, qd)`; with `; friction` the method takes `friction=False` too and the
/// core call its joint model. Most of the binding's methods are this one shape.
macro_rules! state_method {
    ($(#[doc = $doc:literal])* $name:ident($($arg:ident),+) => $core:path) => {
        #[pymethods]
        impl PyMachine {
            $(#[doc = $doc])*
            #[pyo3(signature = ($($arg),+, *, threads = 1))]
            #[allow(non_snake_case)]
            fn $name<'py>(
                &self,
                py: Python<'py>,
                $($arg: &Bound<'py, PyAny>,)+
                threads: i64,
            ) -> PyResult<Bound<'py, PyAny>> {
                let m = &self.inner;
                let threads = $crate::convert::thread_count(py, threads)?;
                $crate::convert::apply(py, [$(($arg, stringify!($arg))),+], threads, |[$($arg),+]| {
                    $core(m, $($arg),+)
                })
            }
        }
    };
    ($(#[doc = $doc:literal])* $name:ident($($arg:ident),+; friction) => $core:path) => {
        #[pymethods]
        impl PyMachine {
            $(#[doc = $doc])*
            #[pyo3(signature = ($($arg),+, friction = false, *, threads = 1))]
            #[allow(non_snake_case)]
            fn $name<'py>(
                &self,
                py: Python<'py>,
                $($arg: &Bound<'py, PyAny>,)+
                friction: bool,
                threads: i64,
            ) -> PyResult<Bound<'py, PyAny>> {
                let m = &self.inner;
                let joints = $crate::convert::joint_model(friction);
                let threads = $crate::convert::thread_count(py, threads)?;
                $crate::convert::apply(py, [$(($arg, stringify!($arg))),+], threads, |[$($arg),+]| {
                    $core(m, $($arg,)+ joints)
                })
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spare() -> Vec<usize> {
        let mut c: Vec<usize> = SPARE.with(|p| p.borrow().iter().map(Vec::capacity).collect());
        c.sort_unstable();
        c
    }

    #[test]
    fn copies_are_kept_and_reused_and_a_too_large_one_displaces_none() {
        let small: Vec<f64> = (0..600).map(f64::from).collect();
        let big = vec![1.0; KEEP_NUMBERS + 6];
        drop(Copied::of(&small));
        assert_eq!(spare(), [600]);
        // Reused: the same memory, the new rows only.
        let again = Copied::of(&small[..60]);
        assert_eq!((again.len(), again[59]), (60, 59.0));
        assert_eq!(spare(), [] as [usize; 0]);
        drop(again);
        // Too large to keep: new memory, and the kept copy stays for the next small call.
        let b = Copied::of(&big);
        assert_eq!(spare(), [600]);
        drop(b);
        assert_eq!(spare(), [600]);
        // None fits: new memory of the input's size, the kept copies untouched.
        let (a, b, c) = (
            Copied::of(&small),
            Copied::of(&big[..1200]),
            Copied::of(&big[..60]),
        );
        assert_eq!(spare(), [] as [usize; 0]);
        assert_eq!((a.len(), b.len(), c.len()), (600, 1200, 60));
        drop((a, b, c));
        assert_eq!(spare(), [60, 600, 1200]);
        // Full: a larger copy displaces the smallest, a smaller one is dropped.
        drop(Copied(Vec::with_capacity(3000)));
        assert_eq!(spare(), [600, 1200, 3000]);
        drop(Copied(Vec::with_capacity(10)));
        assert_eq!(spare(), [600, 1200, 3000]);
    }
}
