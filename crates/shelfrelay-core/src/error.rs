//! One error enum for the whole core: a variant per kind of failure.

use thiserror::Error;

/// Every failure the core reports. Messages say what was wrong, where, and what is allowed.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
pub enum Error {
    /// A layout file or text that cannot be parsed (`source` names the file or "<string>").
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// A layout that parses but cannot work (a shelf no track reaches, no parking, ...).
    #[error("invalid layout{}: {message}", cell.map(|(x, y)| format!(" at cell (x={x}, y={y})")).unwrap_or_default())]
    Layout {
        message: String,
        cell: Option<(usize, usize)>,
    },
    /// A name that is not one of the known ones (layout, strategy, parameter).
    #[error("unknown {kind} {name:?}; valid {} are: {}", plural(kind), valid.join(", "))]
    UnknownName {
        kind: &'static str,
        name: String,
        valid: Vec<String>,
    },
    /// A parameter value out of its allowed range.
    #[error("invalid parameter {name}: {message}")]
    Parameter { name: String, message: String },
    /// A file that cannot be read.
    #[error("cannot read {path}: {message}")]
    Io { path: String, message: String },
    /// A bad line of an order file.
    #[error("{file}:{line}: {message}")]
    OrderFile {
        file: String,
        line: usize,
        message: String,
    },
    /// A file that cannot be written (a trace: a missing folder, a full disk).
    #[error("cannot write {path}: {message}")]
    Write { path: String, message: String },
    /// An error found in the file at `path` (a layout or parameter error, which does not name the
    /// file itself); its kind is the inner error's.
    #[error("{path}: {error}")]
    InFile { path: String, error: Box<Error> },
}

fn plural(kind: &str) -> String {
    match kind.strip_suffix('y') {
        Some(stem) => format!("{stem}ies"),
        None => format!("{kind}s"),
    }
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// A short machine-readable tag of the variant, used by the Python binding to pick an exception.
    pub fn kind(&self) -> &'static str {
        match self {
            Error::Parse { .. } => "parse",
            Error::Layout { .. } => "layout",
            Error::UnknownName { .. } => "unknown_name",
            Error::Parameter { .. } => "parameter",
            Error::Io { .. } | Error::Write { .. } => "io",
            Error::OrderFile { .. } => "order_file",
            Error::InFile { error, .. } => error.kind(),
        }
    }

    /// This error as found in the file at `path`: parse and read errors already name their file
    /// and are returned as they are, any other is wrapped in [`Error::InFile`].
    pub fn in_file(self, path: &str) -> Self {
        match self {
            Error::Parse { .. }
            | Error::Io { .. }
            | Error::Write { .. }
            | Error::OrderFile { .. }
            | Error::InFile { .. } => self,
            error => Error::InFile {
                path: path.to_string(),
                error: Box::new(error),
            },
        }
    }

    pub(crate) fn param(name: &str, message: impl Into<String>) -> Self {
        Error::Parameter {
            name: name.to_string(),
            message: message.into(),
        }
    }

    pub(crate) fn layout(message: impl Into<String>, cell: Option<(usize, usize)>) -> Self {
        Error::Layout {
            message: message.into(),
            cell,
        }
    }
}
