//! The layouts shipped with shelfrelay (the files in the repository's `layouts/` folder).

use super::{params, Layout};
use crate::error::{Error, Result};

/// Name and TOML text of every shipped layout: the paper's first, then the large presets.
pub const NAMED: &[(&str, &str)] = &[
    ("paper-1", include_str!("../../../../layouts/paper-1.toml")),
    ("paper-2", include_str!("../../../../layouts/paper-2.toml")),
    (
        "figure-4",
        include_str!("../../../../layouts/figure-4.toml"),
    ),
    // Large warehouses of the same family (tables x places), for scaling runs and the benchmark.
    (
        "large-20x20",
        include_str!("../../../../layouts/large-20x20.toml"),
    ),
    (
        "large-50x50",
        include_str!("../../../../layouts/large-50x50.toml"),
    ),
    (
        "large-100x50",
        include_str!("../../../../layouts/large-100x50.toml"),
    ),
];

/// The names of the shipped layouts.
pub fn names() -> Vec<String> {
    NAMED.iter().map(|(n, _)| n.to_string()).collect()
}

/// A shipped layout by name.
///
/// Errors: [`Error::UnknownName`] listing the valid names.
pub fn get(name: &str) -> Result<Layout> {
    get_with_flow(name, None)
}

/// As [`get`], with the family's `flow` (`"two-way"` or `"one-way"`; `None`: as shipped). Every
/// shipped layout is a family layout, so each takes both flows.
pub fn get_with_flow(name: &str, flow: Option<&str>) -> Result<Layout> {
    match NAMED.iter().find(|(n, _)| *n == name) {
        Some((n, text)) => {
            params::parse_toml_with_flow(n, &format!("layouts/{n}.toml"), text, flow)
        }
        None => Err(Error::UnknownName {
            kind: "layout",
            name: name.to_string(),
            valid: names(),
        }),
    }
}
