//! The `file` order model's input: an order file (CSV `step,shelf,destination`), read with a
//! size limit and parsed into [`OrderFile`] with every bad line named; the cell syntax `x:y` the
//! order settings share. Uses `config` (`MAX_HORIZON`), `error` and `layout`.

use crate::config::MAX_HORIZON;
use crate::error::{Error, Result};
use crate::layout::Pos;

/// One line of an order file: at `step`, a cargo for destination `to` (0-based) onto the shelf at
/// `shelf` (`None`: any empty shelf, drawn at random).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OrderLine {
    /// The line number in the file (1-based), for error messages.
    pub line: usize,
    pub step: u64,
    pub shelf: Option<Pos>,
    pub to: u32,
}

/// An order file: its name and its orders, sorted by step (stable: lines of one step in file order).
#[derive(Debug, Clone, PartialEq)]
pub struct OrderFile {
    pub name: String,
    pub orders: Vec<OrderLine>,
}

/// `text` in double quotes as the user wrote it (accents and other scripts as they are); only
/// control characters are escaped, so a message stays one line.
pub(crate) fn quoted(text: &str) -> String {
    let mut out = String::from('"');
    for c in text.chars() {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out.push('"');
    out
}

/// A cell written `x:y`.
pub(crate) fn parse_cell(text: &str) -> Option<Pos> {
    let (x, y) = text.trim().split_once(':')?;
    Some(Pos::new(x.trim().parse().ok()?, y.trim().parse().ok()?))
}

/// Most bytes an order file may have.
const MAX_ORDER_FILE: u64 = 64 << 20;

/// Reads and parses an order file (see [`parse_order_file`]). At most [`MAX_ORDER_FILE`] + 1
/// bytes are read, whatever the file claims to be (`/dev/zero`, a FIFO, a `/proc` file).
pub fn read_order_file(path: &str) -> Result<OrderFile> {
    use std::io::Read;
    let io = |message: String| Error::Io {
        path: path.to_string(),
        message,
    };
    let file = std::fs::File::open(path).map_err(|e| {
        io(format!(
            "{e}; orders takes batch, poisson or the path of an order file (CSV)"
        ))
    })?;
    let mut bytes = Vec::new();
    file.take(MAX_ORDER_FILE + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io(e.to_string()))?;
    if bytes.len() as u64 > MAX_ORDER_FILE {
        return Err(io(format!(
            "more than {MAX_ORDER_FILE} bytes (64 MiB), the limit for an order file"
        )));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        io(format!(
            "not UTF-8 text (byte {} is not); an order file is UTF-8 CSV",
            e.utf8_error().valid_up_to()
        ))
    })?;
    parse_order_file(path, &text)
}

/// Parses an order file: CSV lines `step,shelf,destination`, where `step` is a whole number (0:
/// on the shelf when the run starts), `shelf` a cell `x:y` or `any` (an empty shelf drawn at
/// random), `destination` the destination's number as the viewer shows it (`3` or `D3`, from 1).
/// An optional header line starting with `step`, blank lines and `#` comments are skipped.
///
/// Errors: [`Error::OrderFile`] with the line number and what is wrong.
pub fn parse_order_file(name: &str, text: &str) -> Result<OrderFile> {
    // A byte order mark (as some editors and spreadsheets write) is not part of the first field.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut orders = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let bad = |message: String| Error::OrderFile {
            file: name.to_string(),
            line,
            message,
        };
        let s = raw.trim();
        if s.is_empty()
            || s.starts_with('#')
            || (orders.is_empty() && s.to_ascii_lowercase().starts_with("step"))
        {
            continue;
        }
        let fields: Vec<&str> = s.split(',').map(str::trim).collect();
        if fields.len() != 3 {
            return Err(bad(format!(
                "{} fields; allowed: 3, step,shelf,destination (e.g. 120,3:4,D2)",
                fields.len()
            )));
        }
        let step: u64 = fields[0]
            .parse()
            .ok()
            .filter(|&v| v <= MAX_HORIZON)
            .ok_or_else(|| {
                bad(format!(
                    "step {} is not a whole number from 0 to {MAX_HORIZON}",
                    quoted(fields[0])
                ))
            })?;
        let shelf = match fields[1] {
            "any" => None,
            c => Some(
                parse_cell(c)
                    .ok_or_else(|| bad(format!("shelf {} is not a cell x:y or any", quoted(c))))?,
            ),
        };
        let d = fields[2].strip_prefix(['D', 'd']).unwrap_or(fields[2]);
        let to: u32 = d.parse().ok().filter(|&v: &u32| v >= 1).ok_or_else(|| {
            bad(format!(
                "destination {} is not a destination number (1, 2, ... or D1, D2, ...)",
                quoted(fields[2])
            ))
        })?;
        orders.push(OrderLine {
            line,
            step,
            shelf,
            to: to - 1,
        });
    }
    orders.sort_by_key(|o| o.step);
    Ok(OrderFile {
        name: name.to_string(),
        orders,
    })
}
