//! The Python binding of shelfrelay-core (`shelfrelay._core`): argument conversion, the GIL
//! released around core calls, core errors mapped to the Python exceptions. Nothing else.

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyString;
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
    InternalError,
    ShelfrelayError,
    "A bug in shelfrelay (a Rust panic), with its message."
);

fn to_py(e: core::Error) -> PyErr {
    let msg = e.to_string();
    match e.kind() {
        "parse" | "layout" => LayoutError::new_err(msg),
        "unknown_name" => UnknownNameError::new_err(msg),
        "parameter" => ParameterError::new_err(msg),
        _ => ShelfrelayError::new_err(msg),
    }
}

/// Runs `f` with the GIL released; a core error becomes its Python exception and a panic an
/// `InternalError` with the panic's message, never an abort.
fn enter<T: Send>(py: Python<'_>, f: impl FnOnce() -> core::Result<T> + Send) -> PyResult<T> {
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

/// What an argument was, for a message: `None`, or its type (never its whole value).
fn what_it_is(obj: &Bound<'_, PyAny>) -> String {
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
fn text_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<String> {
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
fn path_arg(obj: &Bound<'_, PyAny>) -> PyResult<std::path::PathBuf> {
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

/// A checked warehouse layout: the grid of tracks, turntables, shelves, destinations and parking.
#[pyclass(frozen, module = "shelfrelay._core")]
#[derive(Clone)]
pub struct Layout(core::layout::Layout);

#[pymethods]
impl Layout {
    /// A layout shipped with shelfrelay, by name (see `layout_names()`).
    #[staticmethod]
    fn named(py: Python<'_>, name: &Bound<'_, PyAny>) -> PyResult<Layout> {
        let name = text_arg(name, "layout name")?;
        enter(py, || core::layout::named::get(&name)).map(Layout)
    }

    /// A layout from a file: a TOML file (`.toml`, any case) or a text map (any other name), at
    /// most 16 MiB.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: &Bound<'_, PyAny>) -> PyResult<Layout> {
        let path = path_arg(path)?;
        enter(py, || core::layout::Layout::from_file(&path)).map(Layout)
    }

    /// A layout from text map (`fmt="map"`) or TOML (`fmt="toml"`) text.
    #[staticmethod]
    #[pyo3(signature = (text, fmt = None, name = None))]
    fn from_text(
        py: Python<'_>,
        text: &Bound<'_, PyAny>,
        fmt: Option<&Bound<'_, PyAny>>,
        name: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Layout> {
        let text = text_arg(text, "layout text")?;
        let fmt = fmt.map_or(Ok("map".into()), |f| text_arg(f, "layout format"))?;
        let name = name.map_or(Ok("custom".into()), |n| text_arg(n, "layout name"))?;
        enter(py, move || match fmt.as_str() {
            "map" => core::layout::map::parse_map(&name, "<string>", &text),
            "toml" => core::layout::params::parse_toml(&name, "<string>", &text),
            other => Err(core::Error::UnknownName {
                kind: "layout format",
                name: other.into(),
                valid: vec!["map".into(), "toml".into()],
            }),
        })
        .map(Layout)
    }

    /// The layout's name.
    #[getter]
    fn name(&self) -> String {
        self.0.name.clone()
    }

    /// One line saying what the layout is.
    #[getter]
    fn description(&self) -> String {
        self.0.description.clone()
    }

    /// Width of the grid in cells (including the destination column).
    #[getter]
    fn width(&self) -> u32 {
        self.0.width()
    }

    /// Height of the grid in cells.
    #[getter]
    fn height(&self) -> u32 {
        self.0.height()
    }

    /// The destinations' cells `(x, y)`, in their numbering order.
    #[getter]
    fn destinations(&self) -> Vec<(u32, u32)> {
        self.0.destinations().iter().map(|p| (p.x, p.y)).collect()
    }

    /// The parking places' cells `(x, y)`, in the order robots use them.
    #[getter]
    fn parking(&self) -> Vec<(u32, u32)> {
        self.0.parking().iter().map(|p| (p.x, p.y)).collect()
    }

    /// The shelves' cells `(x, y)`.
    #[getter]
    fn shelves(&self) -> Vec<(u32, u32)> {
        self.0.shelves().iter().map(|p| (p.x, p.y)).collect()
    }

    /// Number of cargo at the start (one per stocked shelf).
    #[getter]
    fn cargo(&self) -> usize {
        self.0
            .shelves()
            .iter()
            .filter(|&&p| self.0.cell(p) == (core::layout::Cell::Shelf { stocked: true }))
            .count()
    }

    /// The layout as a text map.
    fn to_map(&self) -> String {
        self.0.to_map()
    }

    /// Pickling (`pickle`, `copy`, multiprocessing, Dask): a layout travels as its map text,
    /// name and description, and is checked again when it is rebuilt.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (String, String, String))> {
        let restore = py.get_type::<Layout>().getattr("_restore")?;
        Ok((
            restore,
            (
                self.0.to_map(),
                self.0.name.clone(),
                self.0.description.clone(),
            ),
        ))
    }

    /// Rebuilds a pickled layout (see `__reduce__`).
    #[staticmethod]
    fn _restore(
        py: Python<'_>,
        map: String,
        name: String,
        description: String,
    ) -> PyResult<Layout> {
        let mut layout = enter(py, || core::layout::map::parse_map(&name, "<pickle>", &map))?;
        layout.description = description;
        Ok(Layout(layout))
    }

    fn __repr__(&self) -> String {
        format!(
            "Layout(name={:?}, width={}, height={})",
            self.0.name,
            self.0.width(),
            self.0.height()
        )
    }
}

fn config(
    layout: &Layout,
    strategies: Vec<String>,
    seed: u64,
    params: Vec<(String, String)>,
) -> core::Result<core::world::RunConfig> {
    let mut p = core::config::Params::default();
    for (k, v) in &params {
        p.set(k, v)?;
    }
    p.check()?;
    Ok(core::world::RunConfig {
        layout: layout.0.clone(),
        strategies,
        seed,
        params: p,
        trace: false,
    })
}

/// Runs one simulation; returns `(result_json, trace_json_or_None)`.
///
/// `strategies` has one tag per robot; `params` are `(name, text value)` pairs.
#[pyfunction]
#[pyo3(signature = (layout, strategies, seed, params, trace = false))]
fn simulate(
    py: Python<'_>,
    layout: &Layout,
    strategies: Vec<String>,
    seed: u64,
    params: Vec<(String, String)>,
    trace: bool,
) -> PyResult<(String, Option<String>)> {
    let layout = layout.clone();
    enter(py, move || {
        let cfg = config(&layout, strategies, seed, params)?;
        if trace {
            let (r, t) = core::simulate_traced(&cfg)?;
            Ok((
                serde_json::to_string(&r).expect("result serializes"),
                Some(t),
            ))
        } else {
            let r = core::simulate(&cfg)?;
            Ok((serde_json::to_string(&r).expect("result serializes"), None))
        }
    })
}

/// Runs many simulations of one layout in this thread with the GIL released; returns one result
/// JSON per `(strategies, seed, params)` job, in order.
#[pyfunction]
fn simulate_many(
    py: Python<'_>,
    layout: &Layout,
    jobs: Vec<(Vec<String>, u64, Vec<(String, String)>)>,
) -> PyResult<Vec<String>> {
    let layout = layout.clone();
    enter(py, move || {
        jobs.into_iter()
            .map(|(s, seed, params)| {
                let cfg = config(&layout, s, seed, params)?;
                core::simulate(&cfg).map(|r| serde_json::to_string(&r).expect("result serializes"))
            })
            .collect()
    })
}

/// As `simulate_many`, with the time spent in path searches measured: returns one
/// `(result_json, plan_nanoseconds)` per job. For `shelfrelay bench`.
#[pyfunction]
fn simulate_many_timed(
    py: Python<'_>,
    layout: &Layout,
    jobs: Vec<(Vec<String>, u64, Vec<(String, String)>)>,
) -> PyResult<Vec<(String, u64)>> {
    let layout = layout.clone();
    enter(py, move || {
        jobs.into_iter()
            .map(|(s, seed, params)| {
                let cfg = config(&layout, s, seed, params)?;
                let mut w = core::world::World::new(&cfg)?;
                w.set_plan_timing(true);
                w.run();
                let r = core::result_of(&w, &cfg);
                Ok((
                    serde_json::to_string(&r).expect("result serializes"),
                    w.plan_time_ns(),
                ))
            })
            .collect()
    })
}

/// Checks parameters without running anything (raises on an unknown name or a bad value);
/// returns every parameter's value after applying them.
#[pyfunction]
fn check_params(py: Python<'_>, params: Vec<(String, String)>) -> PyResult<Vec<(String, String)>> {
    enter(py, move || {
        let mut p = core::config::Params::default();
        for (k, v) in &params {
            p.set(k, v)?;
        }
        p.check()?;
        Ok(core::config::PARAMS
            .iter()
            .map(|(n, _)| (n.to_string(), p.get(n).unwrap_or_default()))
            .collect())
    })
}

/// The names of the shipped layouts.
#[pyfunction]
fn layout_names() -> Vec<String> {
    core::layout::named::names()
}

/// The strategy tags.
#[pyfunction]
fn strategy_names() -> Vec<String> {
    core::strategy::NAMES
        .iter()
        .map(|s| s.to_string())
        .collect()
}

/// Every parameter: `(name, default value, what it is for)`.
#[pyfunction]
fn param_info() -> Vec<(String, String, String)> {
    let d = core::config::Params::default();
    core::config::PARAMS
        .iter()
        .map(|(n, h)| (n.to_string(), d.get(n).unwrap_or_default(), h.to_string()))
        .collect()
}

/// The trace format name and the version this build writes.
#[pyfunction]
fn trace_format() -> (String, u32) {
    (core::trace::FORMAT.to_string(), core::trace::VERSION)
}

/// Panics inside the core call wrapper, for the test that no panic crosses into Python as an
/// abort: it must arrive as `InternalError` with the message.
#[pyfunction]
fn _debug_panic(py: Python<'_>, message: String) -> PyResult<()> {
    enter(py, move || -> core::Result<()> { panic!("{message}") })
}

/// The native core of shelfrelay.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<Layout>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_many, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_many_timed, m)?)?;
    m.add_function(wrap_pyfunction!(check_params, m)?)?;
    m.add_function(wrap_pyfunction!(layout_names, m)?)?;
    m.add_function(wrap_pyfunction!(strategy_names, m)?)?;
    m.add_function(wrap_pyfunction!(param_info, m)?)?;
    m.add_function(wrap_pyfunction!(trace_format, m)?)?;
    m.add_function(wrap_pyfunction!(_debug_panic, m)?)?;
    m.add("ShelfrelayError", py.get_type::<ShelfrelayError>())?;
    m.add("LayoutError", py.get_type::<LayoutError>())?;
    m.add("UnknownNameError", py.get_type::<UnknownNameError>())?;
    m.add("ParameterError", py.get_type::<ParameterError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
