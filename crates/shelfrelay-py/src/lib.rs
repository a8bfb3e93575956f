//! The Python binding of shelfrelay-core (`shelfrelay._core`): argument conversion, the GIL
//! released around core calls, core errors mapped to the Python exceptions. Nothing else.
//! One module per Python class (`layout`, `world`, `view`, `rl`'s `Dispatch`), the run functions
//! (`simulate`), the small functions (`info`), the shared argument conversion (`args`) and the
//! exceptions with the call wrapper (`errors`); this file only registers them.

use pyo3::prelude::*;

mod args;
mod errors;
mod info;
mod interrupt;
mod layout;
mod pystrategy;
mod rl;
mod simulate;
mod view;
mod world;

// The names `rl.rs` reaches as `crate::...` (it is being edited elsewhere; it may use the modules
// directly instead, and then this line goes).
pub(crate) use args::config;
pub(crate) use errors::{enter, InternalError, ParameterError, ShelfrelayError};
pub(crate) use layout::Layout;

use errors::{LayoutError, StrategyError, UnknownNameError};
use world::World;

/// The native core of shelfrelay.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<Layout>()?;
    m.add_class::<World>()?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate_to_file, m)?)?;
    m.add_function(wrap_pyfunction!(info::trace_stream_format, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate_many, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate_many_timed, m)?)?;
    m.add_function(wrap_pyfunction!(info::check_params, m)?)?;
    m.add_function(wrap_pyfunction!(info::layout_names, m)?)?;
    m.add_function(wrap_pyfunction!(info::import_movingai, m)?)?;
    m.add_function(wrap_pyfunction!(info::strategy_names, m)?)?;
    m.add_function(wrap_pyfunction!(info::param_info, m)?)?;
    m.add_function(wrap_pyfunction!(info::trace_format, m)?)?;
    m.add_function(wrap_pyfunction!(info::_debug_panic, m)?)?;
    m.add_function(wrap_pyfunction!(interrupt::interrupt_all, m)?)?;
    m.add_function(wrap_pyfunction!(interrupt::interrupt_epoch, m)?)?;
    m.add_class::<interrupt::Cancel>()?;
    m.add("ShelfrelayError", py.get_type::<ShelfrelayError>())?;
    m.add("LayoutError", py.get_type::<LayoutError>())?;
    m.add("UnknownNameError", py.get_type::<UnknownNameError>())?;
    m.add("ParameterError", py.get_type::<ParameterError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    m.add("StrategyError", py.get_type::<StrategyError>())?;
    m.add_class::<view::View>()?;
    m.add_class::<rl::Dispatch>()?;
    m.add_function(wrap_pyfunction!(rl::dispatch_observation_size, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
