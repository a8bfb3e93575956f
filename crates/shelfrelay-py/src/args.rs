//! Argument conversion shared by every binding function and class: text and path arguments
//! (a `ParameterError` naming the argument, never a `TypeError`), and `(name, value)` parameter
//! pairs into a checked `RunConfig` (of any layout argument: the `Layout` class gives its core
//! layout by `AsRef`). Uses `errors` and the core's config and orders.

use crate::errors::ParameterError;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyString;
use shelfrelay_core as core;

/// What an argument was, for a message: `None`, or its type (never its whole value).
pub(crate) fn what_it_is(obj: &Bound<'_, PyAny>) -> String {
    if obj.is_none() {
        return "None".into();
    }
    let name = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "object".into());
    format!("a value of type {name}")
}

/// A `str` argument as Rust text. Anything else (None, bytes, a number) or a string with a lone
/// surrogate is a `ParameterError` naming the argument, not a `TypeError` or
/// `UnicodeEncodeError`.
pub(crate) fn text_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<String> {
    let s = obj.cast::<PyString>().map_err(|_| {
        let hint = if obj.is_instance_of::<pyo3::types::PyBytes>() {
            " (decode bytes first, e.g. data.decode(\"utf-8\"))"
        } else {
            ""
        };
        ParameterError::new_err(format!(
            "invalid {what}: {}; allowed: a string{hint}",
            what_it_is(obj)
        ))
    })?;
    s.to_str().map(str::to_owned).map_err(|_| {
        ParameterError::new_err(format!(
            "invalid {what}: the string is not valid Unicode (it has a lone surrogate)"
        ))
    })
}

/// A file path argument (`str` or `os.PathLike`); anything else a `ParameterError`.
pub(crate) fn path_arg(obj: &Bound<'_, PyAny>) -> PyResult<std::path::PathBuf> {
    obj.extract::<std::path::PathBuf>().map_err(|e| {
        if e.is_instance_of::<PyTypeError>(obj.py()) {
            ParameterError::new_err(format!(
                "invalid path: {}; allowed: a file path (a string or os.PathLike)",
                what_it_is(obj)
            ))
        } else {
            ParameterError::new_err(format!("invalid path: cannot be a file name: {e}"))
        }
    })
}

/// The run configuration of a layout, one strategy tag (or label) per robot, a seed and
/// `(name, text value)` parameter pairs, checked.
pub(crate) fn config(
    layout: &impl AsRef<core::layout::Layout>,
    strategies: Vec<String>,
    seed: u64,
    params: Vec<(String, String)>,
) -> core::Result<core::world::RunConfig> {
    let (p, orders) = params_of(&params)?;
    Ok(core::world::RunConfig {
        layout: layout.as_ref().clone(),
        strategies,
        seed,
        params: p,
        trace: false,
        orders,
    })
}

/// The model parameters and the order settings of `(name, text value)` pairs, checked.
pub(crate) fn params_of(
    params: &[(String, String)],
) -> core::Result<(core::config::Params, core::orders::OrderSpec)> {
    let mut p = core::config::Params::default();
    let mut o = core::orders::OrderSpec::default();
    for (k, v) in params {
        core::orders::set_param(&mut p, &mut o, k, v)?;
    }
    p.check()?;
    Ok((p, o))
}
