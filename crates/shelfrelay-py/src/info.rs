//! The module's small functions: the names and parameters it knows (`layout_names`,
//! `strategy_names`, `param_info`, `check_params`), the trace formats, `import_movingai`, and the
//! panic test hook. Uses `args` and `errors`.

use crate::args::params_of;
use crate::errors::enter;
use pyo3::prelude::*;
use shelfrelay_core as core;

/// Checks parameters without running anything (raises on an unknown name or a bad value);
/// returns every parameter's value after applying them.
#[pyfunction]
pub(crate) fn check_params(
    py: Python<'_>,
    params: Vec<(String, String)>,
) -> PyResult<Vec<(String, String)>> {
    enter(py, move || {
        let (p, o) = params_of(&params)?;
        Ok(core::config::PARAMS
            .iter()
            .map(|(n, _)| (n.to_string(), p.get(n).unwrap_or_default()))
            .chain(
                core::orders::ORDER_PARAMS
                    .iter()
                    .map(|(n, _)| (n.to_string(), o.get(n).unwrap_or_default())),
            )
            .collect())
    })
}

/// Converts MovingAI map text (`type octile`) into shelfrelay map text with the given choices
/// (`orientation`: auto | keep | transpose; `destinations`: emitters | right | right:N;
/// `parking`: bottom | top | left | right, optionally :N; `None` keeps the default). Returns the
/// map text and a dict of what was kept.
#[pyfunction]
#[pyo3(signature = (text, source = "<string>".to_string(), orientation = None, destinations = None, parking = None))]
pub(crate) fn import_movingai(
    py: Python<'_>,
    text: String,
    source: String,
    orientation: Option<String>,
    destinations: Option<String>,
    parking: Option<String>,
) -> PyResult<(String, Vec<(String, usize)>)> {
    use core::layout::movingai;
    enter(py, move || {
        let opts = movingai::ImportOptions::parse(
            orientation.as_deref(),
            destinations.as_deref(),
            parking.as_deref(),
        )?;
        let (map, r) = movingai::convert(&source, &text, &opts)?;
        // The converted map must load: its checks are the layout's.
        core::layout::map::parse_map("import", &format!("{source} (converted)"), &map)?;
        let report = vec![
            ("transposed".to_string(), usize::from(r.transposed)),
            ("blocked".to_string(), r.blocked),
            ("shelves".to_string(), r.shelves),
            ("destinations".to_string(), r.destinations),
            ("parking".to_string(), r.parking),
            ("tracks".to_string(), r.tracks),
            ("turntables".to_string(), r.turntables),
            ("free_dropped".to_string(), r.free_dropped),
        ];
        Ok((map, report))
    })
}

/// The names of the shipped layouts.
#[pyfunction]
pub(crate) fn layout_names() -> Vec<String> {
    core::layout::named::names()
}

/// The strategy tags.
#[pyfunction]
pub(crate) fn strategy_names() -> Vec<String> {
    core::strategy::NAMES
        .iter()
        .map(|s| s.to_string())
        .collect()
}

/// Every parameter: `(name, default value, what it is for)`.
#[pyfunction]
pub(crate) fn param_info() -> Vec<(String, String, String)> {
    let d = core::config::Params::default();
    let o = core::orders::OrderSpec::default();
    core::config::PARAMS
        .iter()
        .map(|(n, h)| (n.to_string(), d.get(n).unwrap_or_default(), h.to_string()))
        .chain(
            core::orders::ORDER_PARAMS
                .iter()
                .map(|(n, h)| (n.to_string(), o.get(n).unwrap_or_default(), h.to_string())),
        )
        .collect()
}

/// The trace format name and the version of the in-memory JSON trace (`trace_json`).
#[pyfunction]
pub(crate) fn trace_format() -> (String, u32) {
    (core::trace::FORMAT.to_string(), core::trace::VERSION)
}

/// The version of the streamed trace (`simulate_to_file`) and its event kinds: `(name, fields
/// after t and r)` in the order of their numbers.
#[pyfunction]
pub(crate) fn trace_stream_format() -> (u32, Vec<(String, Vec<String>)>) {
    (
        core::trace::STREAM_VERSION,
        core::trace::KINDS
            .iter()
            .map(|(n, f)| (n.to_string(), f.iter().map(|x| x.to_string()).collect()))
            .collect(),
    )
}

/// Panics inside the core call wrapper, for the test that no panic crosses into Python as an
/// abort: it must arrive as `InternalError` with the message.
#[pyfunction]
pub(crate) fn _debug_panic(py: Python<'_>, message: String) -> PyResult<()> {
    enter(py, move || -> core::Result<()> { panic!("{message}") })
}
