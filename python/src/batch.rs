//! numpy in, numpy out: one state or a batch with a leading axis, computed in Rust with the
//! GIL released, rows split over the machine's cores.

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{AllowTypeChange, IntoPyArray, PyArrayDyn, PyArrayLike, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rbd::{Data, InputError, Model};

/// Threads for large batches: `$KINORETIME_NUM_THREADS` if set, else the available cores (at
/// most 8).
fn worker_threads() -> usize {
    static THREADS: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *THREADS.get_or_init(|| {
        std::env::var("KINORETIME_NUM_THREADS")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| {
                std::thread::available_parallelism()
                    .map_or(1, |n| n.get())
                    .min(8)
            })
            .max(1)
    })
}

/// Workspaces kept between calls, so that a query allocates no `Data` (one per thread in use).
#[derive(Default)]
pub struct DataPool(std::sync::Mutex<Vec<Data>>);

impl DataPool {
    fn take(&self, model: &Model) -> Data {
        self.0
            .lock()
            .ok()
            .and_then(|mut v| v.pop())
            .unwrap_or_else(|| Data::new(model))
    }

    fn give_back(&self, data: Data) {
        if let Ok(mut v) = self.0.lock() {
            v.push(data);
        }
    }
}

/// A float array argument coerced from any array-like.
pub type ArrayArg<'py> = PyArrayLike<'py, f64, IxDyn, AllowTypeChange>;

/// An input copied into owned contiguous storage (never a strided view: see nalgebra #1616),
/// with its batch size (`None` for a single vector).
pub struct Input {
    pub values: Vec<f64>,
    pub batch: Option<usize>,
    pub width: usize,
}

impl Input {
    /// Reads `arg` as a vector of length `width` or an `(N, width)` batch.
    pub fn read(name: &str, arg: &ArrayArg<'_>, width: usize) -> PyResult<Input> {
        let shape = arg.shape().to_vec();
        let batch = match shape.as_slice() {
            [n] if *n == width => None,
            [b, n] if *n == width => Some(*b),
            _ => {
                return Err(PyValueError::new_err(format!(
                    "{name} has shape {shape:?}, expected ({width},) or (N, {width})"
                )))
            }
        };
        // One memcpy for a C-contiguous array; element by element (slow over `IxDyn`) otherwise.
        let view = arg.as_array();
        let values: Vec<f64> = match view.as_slice() {
            Some(contiguous) => contiguous.to_vec(),
            None => view.iter().copied().collect(),
        };
        if let Some(i) = values.iter().position(|x| !x.is_finite()) {
            let (row, col) = (i / width.max(1), i % width.max(1));
            let at = if batch.is_some() {
                format!("[{row}, {col}]")
            } else {
                format!("[{col}]")
            };
            return Err(PyValueError::new_err(format!(
                "{name}{at} is not finite ({})",
                values[i]
            )));
        }
        Ok(Input {
            values,
            batch,
            width,
        })
    }

    /// A zero input matching the batch of `like`.
    pub fn zeros(like: &Input, width: usize) -> Input {
        let rows = like.batch.unwrap_or(1);
        Input {
            values: vec![0.0; rows * width],
            batch: like.batch,
            width,
        }
    }

    pub fn row(&self, i: usize) -> &[f64] {
        &self.values[i * self.width..(i + 1) * self.width]
    }
}

/// Checks that all inputs share one batch shape and returns it.
pub fn common_batch(inputs: &[(&str, &Input)]) -> PyResult<Option<usize>> {
    let first = inputs[0].1.batch;
    for (name, input) in &inputs[1..] {
        if input.batch != first {
            return Err(PyValueError::new_err(format!(
                "{name} has batch shape {:?}, but {} has {:?}",
                input.batch, inputs[0].0, first
            )));
        }
    }
    Ok(first)
}

/// Runs `kernel(data, row, out)` for each state of the batch (GIL released; two or more threads
/// for large batches, each with its own `Data`), and returns an array of shape `out_shape`
/// (prefixed by the batch size for a batch).
pub fn run<'py, F>(
    py: Python<'py>,
    model: &Model,
    pool: &DataPool,
    batch: Option<usize>,
    out_shape: &[usize],
    kernel: F,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F: Fn(&mut Data, usize, &mut [f64]) -> Result<(), InputError> + Sync,
{
    let rows = batch.unwrap_or(1);
    let width: usize = out_shape.iter().product();
    let mut out = vec![0.0; rows * width];
    let result = py.detach(|| -> Result<(), (usize, InputError)> {
        let threads = if rows >= 256 { worker_threads() } else { 1 };
        let chunk_rows = rows.div_ceil(threads).max(1);
        let run_chunk = |first: usize, chunk: &mut [f64]| -> Result<(), (usize, InputError)> {
            let mut data = pool.take(model);
            let result = chunk
                .chunks_mut(width.max(1))
                .enumerate()
                .try_for_each(|(k, o)| kernel(&mut data, first + k, o).map_err(|e| (first + k, e)));
            pool.give_back(data);
            result
        };
        if threads == 1 || width == 0 {
            return run_chunk(0, &mut out);
        }
        std::thread::scope(|scope| {
            let handles: Vec<_> = out
                .chunks_mut(chunk_rows * width)
                .enumerate()
                .map(|(c, chunk)| scope.spawn(move || run_chunk(c * chunk_rows, chunk)))
                .collect();
            handles
                .into_iter()
                .try_for_each(|h| h.join().expect("batch worker panicked"))
        })
    });
    if let Err((row, e)) = result {
        let at = if batch.is_some() {
            format!("state {row}: ")
        } else {
            String::new()
        };
        return Err(PyValueError::new_err(format!("{at}{e}")));
    }
    let mut shape: Vec<usize> = batch.into_iter().collect();
    shape.extend_from_slice(out_shape);
    let array = ArrayD::from_shape_vec(IxDyn(&shape), out).expect("output shape matches its size");
    Ok(array.into_pyarray(py))
}
