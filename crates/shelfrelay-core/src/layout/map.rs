//! The text-map file form: one character per cell, a person can draw it by hand.
//!
//! ```text
//! -  horizontal track          |  vertical track          +  turntable
//! S  shelf holding a cargo     s  empty shelf             D  destination
//! P  parking place (a track; its kind is taken from the tracks beside it)
//! .  or space: nothing (wall)
//! ```
//! Lines starting with `#` are comments; short lines are padded with walls on the right.

use super::{Axis, Cell, Layout, Pos};
use crate::error::{Error, Result};

/// The legend, as printed in error messages.
pub const LEGEND: &str = "'-' horizontal track, '|' vertical track, '+' turntable, 'S' shelf with cargo, 's' empty shelf, 'D' destination, 'P' parking place, '.' or ' ' nothing";

/// Largest number of cells a map may have (guards memory against a runaway file).
pub const MAX_CELLS: usize = 4_000_000;

/// The map character of a cell (parking places are drawn by the caller).
pub fn cell_char(c: Cell) -> char {
    match c {
        Cell::Wall => '.',
        Cell::Track(Axis::Horizontal) => '-',
        Cell::Track(Axis::Vertical) => '|',
        Cell::Turntable => '+',
        Cell::Shelf { stocked: true } => 'S',
        Cell::Shelf { stocked: false } => 's',
        Cell::Destination(_) => 'D',
    }
}

/// Parses a text map into a checked [`Layout`].
///
/// Arguments: `source` names the file in error messages; `text` is the map.
/// Errors: [`Error::Parse`] with line and column for an unknown character or an empty map, and
/// the errors of [`Layout::from_cells`].
///
/// Example:
/// ```
/// let map = "+-+D\n|S|.\nP-+.\n";
/// let layout = shelfrelay_core::layout::map::parse_map("tiny", "<string>", map).unwrap();
/// assert_eq!(layout.width(), 4);
/// ```
pub fn parse_map(name: &str, source: &str, text: &str) -> Result<Layout> {
    let mut rows: Vec<(usize, Vec<char>)> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim_end_matches(['\r', ' ']);
        if line.trim_start().starts_with('#') {
            continue;
        }
        rows.push((i + 1, line.chars().collect()));
    }
    // Blank lines at the start and end are not part of the map.
    while rows.first().is_some_and(|(_, r)| r.is_empty()) {
        rows.remove(0);
    }
    while rows.last().is_some_and(|(_, r)| r.is_empty()) {
        rows.pop();
    }
    if rows.is_empty() {
        return Err(Error::Parse {
            file: source.to_string(),
            line: 1,
            column: 1,
            message: format!("the map has no cells; a map is drawn with {LEGEND}"),
        });
    }
    let width = rows.iter().map(|(_, r)| r.len()).max().unwrap_or(0);
    let height = rows.len();
    if width.saturating_mul(height) > MAX_CELLS {
        return Err(Error::Parse {
            file: source.to_string(),
            line: rows[0].0,
            column: 1,
            message: format!(
                "the map is {width} x {height} cells, more than the limit of {MAX_CELLS} cells"
            ),
        });
    }
    let mut cells = vec![Cell::Wall; width * height];
    let mut parking_cells: Vec<Pos> = Vec::new();
    for (y, (line_no, row)) in rows.iter().enumerate() {
        for (x, &ch) in row.iter().enumerate() {
            let cell = match ch {
                '.' | ' ' => Cell::Wall,
                '-' => Cell::Track(Axis::Horizontal),
                '|' => Cell::Track(Axis::Vertical),
                '+' => Cell::Turntable,
                'S' => Cell::Shelf { stocked: true },
                's' => Cell::Shelf { stocked: false },
                'D' => Cell::Destination(0),
                'P' => {
                    parking_cells.push(Pos::new(x as u32, y as u32));
                    Cell::Wall // decided below, once the neighbours are known
                }
                other => {
                    return Err(Error::Parse {
                        file: source.to_string(),
                        line: *line_no,
                        column: x + 1,
                        message: format!("unknown map character {other:?}; allowed: {LEGEND}"),
                    })
                }
            };
            cells[y * width + x] = cell;
        }
    }
    // A parking place is a track whose kind follows the tracks beside it: tracks on both axes make
    // it a turntable, otherwise it runs along the axis its track neighbours are on.
    let is_parking = |x: i64, y: i64| parking_cells.contains(&Pos::new(x as u32, y as u32));
    let track_at = |x: i64, y: i64, horizontal: bool| -> bool {
        if x < 0 || y < 0 || x >= width as i64 || y >= height as i64 {
            return false;
        }
        if is_parking(x, y) {
            return true;
        }
        match cells[y as usize * width + x as usize] {
            Cell::Turntable => true,
            Cell::Track(Axis::Horizontal) => horizontal,
            Cell::Track(Axis::Vertical) => !horizontal,
            _ => false,
        }
    };
    let mut kinds = Vec::new();
    for p in &parking_cells {
        let (x, y) = (p.x as i64, p.y as i64);
        let h = track_at(x - 1, y, true) || track_at(x + 1, y, true);
        let v = track_at(x, y - 1, false) || track_at(x, y + 1, false);
        kinds.push(match (h, v) {
            (true, true) => Cell::Turntable,
            (false, true) => Cell::Track(Axis::Vertical),
            _ => Cell::Track(Axis::Horizontal),
        });
    }
    for (p, k) in parking_cells.iter().zip(kinds) {
        cells[p.y as usize * width + p.x as usize] = k;
    }
    // Robots use parking places from the bottom-left: left to right, bottom to top.
    parking_cells.sort_by_key(|p| (p.x, std::cmp::Reverse(p.y)));
    Layout::from_cells(name, "", width as u32, height as u32, cells, parking_cells)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_character_names_line_and_column() {
        let err = parse_map("m", "m.txt", "+-+D\n| X.\nP-+.\n").unwrap_err();
        assert_eq!(err.kind(), "parse");
        let msg = err.to_string();
        assert!(
            msg.starts_with("m.txt:2:3: unknown map character 'X'"),
            "{msg}"
        );
    }

    #[test]
    fn round_trip_through_map_text() {
        let text = "+-+-+D\n|S|s|D\nP-P-+D\n";
        let l = parse_map("m", "<s>", text).unwrap();
        let again = parse_map("m", "<s>", &l.to_map()).unwrap();
        assert_eq!(l.to_map(), again.to_map());
        assert_eq!(l.parking(), &[Pos::new(0, 2), Pos::new(2, 2)]);
        assert_eq!(l.destinations().len(), 3);
    }

    #[test]
    fn shelf_without_right_alley_is_refused_with_its_cell() {
        let text = "+-+D\n|S|D\nP-+.\nS...\n";
        let msg = parse_map("m", "<s>", text).unwrap_err().to_string();
        assert!(msg.contains("(x=0, y=3)"), "{msg}");
        assert!(msg.contains("no track reaches this stocked shelf"), "{msg}");
    }
}
