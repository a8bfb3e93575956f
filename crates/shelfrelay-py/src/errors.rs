//! The Python exceptions and the one wrapper around every core call: the GIL released, a core
//! error mapped to its exception, a panic to `InternalError`, a stop (Ctrl-C, a cancel) to
//! `KeyboardInterrupt` or `ShelfrelayError`. Uses the core's `Error` and `interrupt`.

use crate::interrupt;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use shelfrelay_core as core;
use std::panic::{catch_unwind, AssertUnwindSafe};

create_exception!(
    _core,
    ShelfrelayError,
    PyException,
    "Base class of every shelfrelay error."
);
create_exception!(
    _core,
    LayoutError,
    ShelfrelayError,
    "A layout that cannot be parsed or cannot work."
);
create_exception!(
    _core,
    UnknownNameError,
    ShelfrelayError,
    "An unknown layout, strategy or parameter name."
);
create_exception!(
    _core,
    ParameterError,
    ShelfrelayError,
    "A parameter value out of its allowed range."
);
create_exception!(
    _core,
    StrategyError,
    ShelfrelayError,
    "A strategy written in Python raised or gave an answer the rules do not allow; it names the robot and the step (the Python exception is its __cause__)."
);
create_exception!(
    _core,
    InternalError,
    ShelfrelayError,
    "A bug in shelfrelay (a Rust panic), with its message."
);

pub(crate) fn to_py(e: core::Error) -> PyErr {
    let msg = e.to_string();
    match e.kind() {
        "parse" | "layout" => LayoutError::new_err(msg),
        "unknown_name" => UnknownNameError::new_err(msg),
        "parameter" | "order_file" => ParameterError::new_err(msg),
        _ => ShelfrelayError::new_err(msg),
    }
}

/// Runs `f` with the GIL released; a core error becomes its Python exception and a panic an
/// `InternalError` with the panic's message, never an abort.
pub(crate) fn enter<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> core::Result<T> + Send,
) -> PyResult<T> {
    let out = py.detach(|| catch_unwind(AssertUnwindSafe(f)));
    match out {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(to_py(e)),
        Err(panic) => {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "unknown panic".into());
            Err(InternalError::new_err(format!(
                "internal error in shelfrelay (please report it): {what}"
            )))
        }
    }
}

/// Why a stoppable core call ended without its value: a core error, or a stop (Ctrl-C, a cancel).
pub(crate) enum Halt {
    Core(core::Error),
    Stopped(interrupt::Stopped),
}

impl From<core::Error> for Halt {
    fn from(e: core::Error) -> Self {
        Halt::Core(e)
    }
}

impl From<interrupt::Stopped> for Halt {
    fn from(s: interrupt::Stopped) -> Self {
        Halt::Stopped(s)
    }
}

/// As [`enter`], for a call that may be stopped ([`interrupt`]): Ctrl-C raises
/// `KeyboardInterrupt`, a cancel a `ShelfrelayError` saying so.
pub(crate) fn enter_stoppable<T: Send>(
    py: Python<'_>,
    f: impl FnOnce() -> Result<T, Halt> + Send,
) -> PyResult<T> {
    let mut halt = None;
    let out = enter(py, || match f() {
        Ok(v) => Ok(Some(v)),
        Err(Halt::Core(e)) => Err(e),
        Err(Halt::Stopped(s)) => {
            halt = Some(s);
            Ok(None)
        }
    })?;
    match (out, halt) {
        (Some(v), _) => Ok(v),
        (None, Some(interrupt::Stopped::Interrupted(e))) => Err(e),
        (None, _) => Err(ShelfrelayError::new_err(
            "the run was cancelled (its client went away) before it ended",
        )),
    }
}
