//! Matrices and vectors out of the raw TOML, checked (shape, finiteness) with errors
//! that name the field and the entry, and their one-line printing.
//!
//! Why this exists: the swarm, the scenarios and the stress all read matrices from
//! the file; this leaf is what they share, so that `resolve.rs` can call them without
//! them calling back.

use nalgebra::{DMatrix, DVector};

use super::raw::RawMatrix;
use super::ConfigError;

type Result<T> = std::result::Result<T, ConfigError>;

/// A TOML list of rows as a matrix, with optional required row/column counts.
pub(super) fn matrix(
    field: &str,
    rows: &RawMatrix,
    nrows: Option<usize>,
    ncols: Option<usize>,
) -> Result<DMatrix<f64>> {
    if rows.is_empty() {
        return Err(ConfigError::invalid(field, "must have at least one row"));
    }
    let width = rows[0].len();
    if width == 0 {
        return Err(ConfigError::invalid(
            format!("{field}[0]"),
            "a row must not be empty",
        ));
    }
    for (i, row) in rows.iter().enumerate() {
        if row.len() != width {
            return Err(ConfigError::invalid(
                format!("{field}[{i}]"),
                format!("has {} entries but row 0 has {width}", row.len()),
            ));
        }
        for (j, x) in row.iter().enumerate() {
            if !x.is_finite() {
                return Err(ConfigError::invalid(
                    format!("{field}[{i}][{j}]"),
                    format!("{x} is not a finite number"),
                ));
            }
        }
    }
    if let Some(r) = nrows {
        if rows.len() != r {
            return Err(ConfigError::invalid(
                field,
                format!("must have {r} rows, found {}", rows.len()),
            ));
        }
    }
    if let Some(c) = ncols {
        if width != c {
            return Err(ConfigError::invalid(
                field,
                format!("must have {c} columns, found {width}"),
            ));
        }
    }
    Ok(DMatrix::from_fn(rows.len(), width, |i, j| rows[i][j]))
}

/// A TOML list as a vector of `len` finite numbers.
pub(super) fn vector(field: &str, xs: &[f64], len: usize) -> Result<DVector<f64>> {
    if xs.len() != len {
        return Err(ConfigError::invalid(
            field,
            format!("must have {len} entries, found {}", xs.len()),
        ));
    }
    for (i, x) in xs.iter().enumerate() {
        if !x.is_finite() {
            return Err(ConfigError::invalid(
                format!("{field}[{i}]"),
                format!("{x} is not a finite number"),
            ));
        }
    }
    Ok(DVector::from_column_slice(xs))
}

/// A vector printed with 4 decimals, for error messages.
pub(super) fn fmt_vec(v: &DVector<f64>) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("[{}]", parts.join(", "))
}
