//! The one error type of the crate. Every fallible call returns `Result<_, HexaError>`.
// On the per-call paths (what a servo loop calls every cycle) nothing may panic.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

use alloc::{format, string::String};
use thiserror::Error;

/// Everything that can go wrong in hexa-core, with the numbers that explain it.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum HexaError {
    /// An input value is NaN or infinite.
    #[error("{argument}[{index}] is not finite ({value})")]
    NonFinite {
        /// Name of the argument (`"q"`, `"qd"`, `"l"`, …).
        argument: &'static str,
        /// Index of the offending element.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A strut length lies outside the machine's stroke limits.
    #[error("strut {strut} length {length} m is outside the stroke [{min}, {max}] m")]
    StrutOutOfRange {
        /// Strut index, 0..5.
        strut: usize,
        /// The length, m.
        length: f64,
        /// Lower stroke limit, m.
        min: f64,
        /// Upper stroke limit, m.
        max: f64,
    },
    /// A strut has (near) zero length: its direction `n_i` is undefined.
    #[error(
        "strut {strut} has length {length} m, below {threshold} m: its direction is undefined"
    )]
    DegenerateStrut {
        /// Strut index, 0..5.
        strut: usize,
        /// The length, m.
        length: f64,
        /// The smallest length accepted, m.
        threshold: f64,
    },
    /// A matrix that must be inverted (or a quantity divided by) is singular or nearly so.
    #[error("singular {what}: measure {measure:e} is below the threshold {threshold:e}")]
    Singular {
        /// What is singular (`"inverse Jacobian"`, `"mass matrix"`, …).
        what: &'static str,
        /// The measure that was tested (reciprocal condition number, |sin theta|, …).
        measure: f64,
        /// The threshold it fell below.
        threshold: f64,
    },
    /// A strut axis has come too close to the fixed axis of its universal joint (`n_i · c_i ≈ 0`).
    #[error("strut {strut}: |n_i . c_i| = {measure:e} is below {threshold:e} (strut axis along its U-joint axis)")]
    UJointSingular {
        /// Strut index, 0..5.
        strut: usize,
        /// |n_i · c_i|, i.e. the sine of the angle between the strut and the U-joint axis.
        measure: f64,
        /// The threshold it fell below.
        threshold: f64,
    },
    /// An iteration stopped at its cap without meeting its tolerance.
    #[error("{what}: not converged after {iterations} iterations: residual {residual:e}")]
    NotConverged {
        /// The iteration, e.g. the joint-friction fixed point.
        what: &'static str,
        /// Iterations done.
        iterations: usize,
        /// Residual norm at the last iterate.
        residual: f64,
    },
    /// A result overflowed to infinity or NaN although every input was finite (inputs far
    /// outside any physical range, e.g. velocities of 1e200).
    #[error("{what} is not finite: the inputs are too large for double precision")]
    NonFiniteResult {
        /// What overflowed (`"strut length"`, `"actuator forces F"`, …).
        what: &'static str,
    },
    /// An argument is out of its allowed range (a tolerance, an iteration count, …).
    #[error("{argument}: {message}")]
    InvalidArgument {
        /// Name of the argument.
        argument: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// The machine lacks a table that the method needs (a kinematics-only machine file has
    /// no mass properties, `[actuator]` or `[friction]`).
    #[error(
        "{method} needs the machine's {table}, which its machine file does not give{}",
        table_detail(table)
    )]
    MissingTable {
        /// What is missing: `"mass properties"`, `"[actuator]"` or `"[friction]"`.
        table: &'static str,
        /// The method that needs it.
        method: &'static str,
    },
    /// An input or observer of a simulation asked it to stop (as a controller's watchdog or
    /// Ctrl-C does): the run ends after its last whole step, its record kept.
    #[error("interrupted")]
    Interrupted,
    /// A machine description is invalid; `field` is the dotted path in the machine file.
    #[error("{field}: {message}")]
    MachineFile {
        /// Dotted path of the field, e.g. `platform.mass` or `base.points[3]`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
}

/// What a machine without mass properties lacks, as [`HexaError::MissingTable`] names it.
pub const MASS_TABLES: &str = "mass properties";

/// What a missing table consists of, for the message of [`HexaError::MissingTable`].
fn table_detail(table: &str) -> &'static str {
    if table == MASS_TABLES {
        " (platform.mass, platform.com, platform.inertia, [struts.part1] and [struts.part2])"
    } else {
        ""
    }
}

/// Checks that every element of a computed `v` is finite; names `what` otherwise.
#[inline]
pub(crate) fn check_result<const N: usize>(
    what: &'static str,
    v: nalgebra::SVector<f64, N>,
) -> Result<nalgebra::SVector<f64, N>> {
    // The slice's iterator: nalgebra's generic one costs ~12 instructions an entry.
    if v.as_slice().iter().all(|x| x.is_finite()) {
        Ok(v)
    } else {
        Err(HexaError::NonFiniteResult { what })
    }
}

/// [`check_result`] for a computed matrix.
#[inline]
pub(crate) fn check_result_matrix<const R: usize, const C: usize>(
    what: &'static str,
    m: nalgebra::SMatrix<f64, R, C>,
) -> Result<nalgebra::SMatrix<f64, R, C>> {
    if m.as_slice().iter().all(|x| x.is_finite()) {
        Ok(m)
    } else {
        Err(HexaError::NonFiniteResult { what })
    }
}

/// Shorthand for `Result<T, HexaError>`.
pub type Result<T> = core::result::Result<T, HexaError>;

/// Checks that every element of `v` is finite; names `argument` otherwise.
#[inline]
pub(crate) fn check_finite<const N: usize>(
    argument: &'static str,
    v: &nalgebra::SVector<f64, N>,
) -> Result<()> {
    // One branch for the common case: every servo-loop call checks its inputs first.
    if v.iter().fold(true, |ok, x| ok & x.is_finite()) {
        return Ok(());
    }
    for (index, &value) in v.as_slice().iter().enumerate() {
        if !value.is_finite() {
            return Err(HexaError::NonFinite {
                argument,
                index,
                value,
            });
        }
    }
    Ok(())
}

/// Checks that `x` is a positive finite number (a step, a tolerance, a horizon); names
/// `argument` otherwise.
#[inline]
pub(crate) fn check_positive(argument: &'static str, x: f64) -> Result<()> {
    if x > 0.0 && x.is_finite() {
        Ok(())
    } else {
        Err(HexaError::InvalidArgument {
            argument,
            message: format!("must be a positive finite number, got {x}"),
        })
    }
}
