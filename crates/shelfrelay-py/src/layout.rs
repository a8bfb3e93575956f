//! The Python class `Layout`: a checked warehouse layout, made from a shipped name, a file or
//! text, pickled as its map text. Uses `args` and `errors`.

use crate::args::{path_arg, text_arg};
use crate::errors::enter;
use pyo3::prelude::*;
use shelfrelay_core as core;

/// A checked warehouse layout: the grid of tracks, turntables, shelves, destinations and parking.
#[pyclass(frozen, module = "shelfrelay._core")]
#[derive(Clone)]
pub struct Layout(pub(crate) core::layout::Layout);

impl AsRef<core::layout::Layout> for Layout {
    fn as_ref(&self) -> &core::layout::Layout {
        &self.0
    }
}

#[pymethods]
impl Layout {
    /// A layout shipped with shelfrelay, by name (see `layout_names()`); `flow` ("two-way" or
    /// "one-way") sets the family's flow over the shipped one.
    #[staticmethod]
    #[pyo3(signature = (name, flow = None))]
    fn named(
        py: Python<'_>,
        name: &Bound<'_, PyAny>,
        flow: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Layout> {
        let name = text_arg(name, "layout name")?;
        let flow = flow.map(|f| text_arg(f, "flow")).transpose()?;
        enter(py, || {
            core::layout::named::get_with_flow(&name, flow.as_deref())
        })
        .map(Layout)
    }

    /// A layout from a file: a TOML file (`.toml`, any case) or a text map (any other name), at
    /// most 16 MiB; `flow` ("two-way" or "one-way") sets a TOML family's flow (refused for a map).
    #[staticmethod]
    #[pyo3(signature = (path, flow = None))]
    fn from_file(
        py: Python<'_>,
        path: &Bound<'_, PyAny>,
        flow: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Layout> {
        let path = path_arg(path)?;
        let flow = flow.map(|f| text_arg(f, "flow")).transpose()?;
        enter(py, || {
            core::layout::Layout::from_file_with_flow(&path, flow.as_deref())
        })
        .map(Layout)
    }

    /// A layout from text map (`fmt="map"`) or TOML (`fmt="toml"`) text; `flow` ("two-way" or
    /// "one-way") sets a TOML family's flow (refused for a map).
    #[staticmethod]
    #[pyo3(signature = (text, fmt = None, name = None, flow = None))]
    fn from_text(
        py: Python<'_>,
        text: &Bound<'_, PyAny>,
        fmt: Option<&Bound<'_, PyAny>>,
        name: Option<&Bound<'_, PyAny>>,
        flow: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Layout> {
        let text = text_arg(text, "layout text")?;
        let fmt = fmt.map_or(Ok("map".into()), |f| text_arg(f, "layout format"))?;
        let name = name.map_or(Ok("custom".into()), |n| text_arg(n, "layout name"))?;
        let flow = flow.map(|f| text_arg(f, "flow")).transpose()?;
        enter(py, move || match (fmt.as_str(), flow.as_deref()) {
            ("map", Some(f)) => Err(core::layout::params::flow_on_map("<string>", f)),
            ("map", None) => core::layout::map::parse_map(&name, "<string>", &text),
            ("toml", flow) => {
                core::layout::params::parse_toml_with_flow(&name, "<string>", &text, flow)
            }
            (other, _) => Err(core::Error::UnknownName {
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

    /// Whether some track of the layout is one-way (a drawn `^ v < >`, or `flow = "one-way"`).
    #[getter]
    fn one_way(&self) -> bool {
        self.0.is_one_way()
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
