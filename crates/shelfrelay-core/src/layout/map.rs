//! The text-map file form: one character per cell, a person can draw it by hand.
//!
//! ```text
//! -  horizontal track          |  vertical track          +  turntable
//! ^ v < >  one-way track, driven only the way it points (up, down, left, right)
//! S  shelf holding a cargo     s  empty shelf             D  destination
//! P  parking place (a two-way track; its kind is taken from the tracks beside it)
//! .  or space: nothing (wall)
//! ```
//! Lines starting with `#` are comments; short lines are padded with walls on the right. Lines may
//! end in LF, CRLF or CR; a leading UTF-8 byte order mark is skipped.

pub use super::text::{lines, MAX_CELLS};
use super::{Axis, Cell, Flow, Layout, Pos};
use crate::error::{Error, Result};

/// The legend, as printed in error messages.
pub const LEGEND: &str = "'-' horizontal track, '|' vertical track, '^' 'v' '<' '>' one-way track (up, down, left, right), '+' turntable, 'S' shelf with cargo, 's' empty shelf, 'D' destination, 'P' parking place, '.' or ' ' nothing";

/// The map character of a cell (parking places are drawn by the caller).
pub fn cell_char(c: Cell) -> char {
    match c {
        Cell::Wall => '.',
        Cell::Track(Axis::Horizontal, Flow::TwoWay) => '-',
        Cell::Track(Axis::Horizontal, Flow::Plus) => '>',
        Cell::Track(Axis::Horizontal, Flow::Minus) => '<',
        Cell::Track(Axis::Vertical, Flow::TwoWay) => '|',
        Cell::Track(Axis::Vertical, Flow::Plus) => 'v',
        Cell::Track(Axis::Vertical, Flow::Minus) => '^',
        Cell::Turntable => '+',
        Cell::Shelf { stocked: true } => 'S',
        Cell::Shelf { stocked: false } => 's',
        Cell::Destination(_) => 'D',
    }
}

/// Parses a text map into a checked [`Layout`].
///
/// Arguments: `source` names the file in error messages; `text` is the map. A leading UTF-8 byte
/// order mark is skipped; lines may end in LF, CRLF or CR. A MovingAI map (first line
/// `type octile`) is converted with the default choices of [`super::movingai`].
/// Errors: [`Error::Parse`] with line and column for an unknown character, an empty map or one
/// over [`MAX_CELLS`] cells (refused before the grid is allocated), and the errors of
/// [`Layout::from_cells`].
///
/// Complexity: linear in the length of `text` (two passes: the first measures the map, the
/// second fills the grid).
///
/// Example:
/// ```
/// let map = "+-+D\n|S|.\nP-+.\n";
/// let layout = shelfrelay_core::layout::map::parse_map("tiny", "<string>", map).unwrap();
/// assert_eq!(layout.width(), 4);
/// ```
pub fn parse_map(name: &str, source: &str, text: &str) -> Result<Layout> {
    if super::movingai::is_movingai(text) {
        return load_movingai(name, source, text);
    }
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    // The map's rows are the lines that are not comments; blank rows at the start and end are
    // not part of it. First pass: its size, without allocating.
    let rows = || {
        lines(text)
            .enumerate()
            .map(|(i, line)| (i + 1, line.trim_end_matches(' ')))
            .filter(|(_, line)| !line.trim_start().starts_with('#'))
    };
    let (mut first, mut last, mut width) = (None, 0, 0);
    for (row, (line_no, line)) in rows().enumerate() {
        if !line.is_empty() {
            first.get_or_insert((row, line_no));
            last = row;
            width = width.max(line.chars().count());
        }
    }
    let Some((first, first_line)) = first else {
        return Err(Error::Parse {
            file: source.to_string(),
            line: 1,
            column: 1,
            message: format!("the map has no cells; a map is drawn with {LEGEND}"),
        });
    };
    let height = last - first + 1;
    if width.saturating_mul(height) > MAX_CELLS {
        return Err(Error::Parse {
            file: source.to_string(),
            line: first_line,
            column: 1,
            message: format!(
                "the map is {width} x {height} cells, more than the limit of {MAX_CELLS} cells"
            ),
        });
    }
    // Second pass: the cells.
    let mut cells = vec![Cell::Wall; width * height];
    let mut is_parking = vec![false; width * height];
    let mut parking_cells: Vec<Pos> = Vec::new();
    for (y, (line_no, row)) in rows().skip(first).take(height).enumerate() {
        for (x, ch) in row.chars().enumerate() {
            let cell = match ch {
                '.' | ' ' => Cell::Wall,
                '-' => Cell::Track(Axis::Horizontal, Flow::TwoWay),
                '>' => Cell::Track(Axis::Horizontal, Flow::Plus),
                '<' => Cell::Track(Axis::Horizontal, Flow::Minus),
                '|' => Cell::Track(Axis::Vertical, Flow::TwoWay),
                'v' => Cell::Track(Axis::Vertical, Flow::Plus),
                '^' => Cell::Track(Axis::Vertical, Flow::Minus),
                '+' => Cell::Turntable,
                'S' => Cell::Shelf { stocked: true },
                's' => Cell::Shelf { stocked: false },
                'D' => Cell::Destination(0),
                'P' => {
                    parking_cells.push(Pos::new(x as u32, y as u32));
                    is_parking[y * width + x] = true;
                    Cell::Wall // decided below, once the neighbours are known
                }
                other => {
                    return Err(Error::Parse {
                        file: source.to_string(),
                        line: line_no,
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
    let track_at = |x: i64, y: i64, horizontal: bool| -> bool {
        if x < 0 || y < 0 || x >= width as i64 || y >= height as i64 {
            return false;
        }
        let i = y as usize * width + x as usize;
        if is_parking[i] {
            return true;
        }
        match cells[i] {
            Cell::Turntable => true,
            Cell::Track(Axis::Horizontal, _) => horizontal,
            Cell::Track(Axis::Vertical, _) => !horizontal,
            _ => false,
        }
    };
    let kinds: Vec<Cell> = parking_cells
        .iter()
        .map(|p| {
            let (x, y) = (p.x as i64, p.y as i64);
            let h = track_at(x - 1, y, true) || track_at(x + 1, y, true);
            let v = track_at(x, y - 1, false) || track_at(x, y + 1, false);
            match (h, v) {
                (true, true) => Cell::Turntable,
                (false, true) => Cell::Track(Axis::Vertical, Flow::TwoWay),
                _ => Cell::Track(Axis::Horizontal, Flow::TwoWay),
            }
        })
        .collect();
    for (p, k) in parking_cells.iter().zip(kinds) {
        cells[p.y as usize * width + p.x as usize] = k;
    }
    // Robots use parking places from the bottom-left: left to right, bottom to top.
    parking_cells.sort_by_key(|p| (p.x, std::cmp::Reverse(p.y)));
    Layout::from_cells(name, "", width as u32, height as u32, cells, parking_cells)
}

/// Loads a MovingAI map as a checked [`Layout`] with the default conversion
/// ([`super::movingai::convert`]).
///
/// Errors: those of the conversion, and any check of [`Layout::from_cells`] the converted map
/// fails (named as found in the converted map).
fn load_movingai(name: &str, source: &str, text: &str) -> Result<Layout> {
    use super::movingai::{convert, describe, ImportOptions};
    let (map, r) = convert(source, text, &ImportOptions::default())?;
    let mut layout = parse_map(name, &format!("{source} (converted)"), &map)?;
    layout.description = describe(&r);
    Ok(layout)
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
    fn lines_end_in_lf_crlf_or_cr() {
        let all = |t| lines(t).collect::<Vec<_>>();
        assert_eq!(all("a\nb\r\nc\rd"), ["a", "b", "c", "d"]);
        assert_eq!(all("a\r\rb\r"), ["a", "", "b"]);
        assert_eq!(all("a\n\n"), ["a", ""]);
        assert_eq!(all(""), Vec::<&str>::new());
    }

    #[test]
    fn a_map_with_any_line_ends_or_a_byte_order_mark_is_the_same_map() {
        let lf = "# two tables\n+-+-+D\n|S|S|D\n|S|S|.\nPP+-+.\n";
        let want = parse_map("m", "<s>", lf).unwrap().to_map();
        for text in [
            lf.replace('\n', "\r\n"),
            lf.replace('\n', "\r"),
            format!("\u{feff}{lf}"),
            format!("\u{feff}{}", lf.replace('\n', "\r")),
            format!("\r\n\r\n{lf}\n\n"),
        ] {
            let l = parse_map("m", "<s>", &text).unwrap_or_else(|e| panic!("{text:?}: {e}"));
            assert_eq!(l.to_map(), want, "{text:?}");
        }
        // Line numbers count every kind of line end.
        let e = parse_map("m", "m.txt", "+-+D\r|S|.\r\nP-+?\n").unwrap_err();
        assert!(e.to_string().starts_with("m.txt:3:4:"), "{e}");
    }

    #[test]
    fn an_empty_shelf_reached_only_from_its_left_is_refused() {
        // The shelf at (3, 2) can take a hand-over from the alley at x = 2 but has no alley on
        // its right to be picked from: cooperative robots used to jam on it ("4 of 5 delivered").
        let text = "+-+-+D\n|S|S|D\n|S|s..\n|S|S|D\nPP+-+.\n";
        let msg = parse_map("m", "<s>", text).unwrap_err().to_string();
        assert!(msg.contains("at cell (x=3, y=2)"), "{msg}");
        assert!(
            msg.contains("this empty shelf has a track only on its left"),
            "{msg}"
        );
        assert!(
            msg.contains("every shelf, stocked or empty, needs one there"),
            "{msg}"
        );
        // With an alley on its right (or a wall instead of the shelf) the map is fine.
        parse_map(
            "m",
            "<s>",
            "+-+-+-+D\n|S|S|.|D\n|S|s|.|D\n|S|S|.|D\nPP+-+-+.\n",
        )
        .unwrap();
        parse_map("m", "<s>", "+-+-+D\n|S|S|D\n|S|...\n|S|S|D\nPP+-+.\n").unwrap();
        // An empty shelf no track reaches at all.
        let msg = parse_map("m", "<s>", "+-+D\n|S|D\nP-+.\ns...\n")
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("(x=0, y=3): no track reaches this empty shelf"),
            "{msg}"
        );
    }

    /// A one-way ring: up the left alley, right along the top, down the right alley (which
    /// serves the shelves and destinations), left along the bottom between two parking places.
    const RING: &str = "+>+D\n^SvD\n^SvD\nP<P.\n";

    #[test]
    fn one_way_tracks_parse_and_round_trip() {
        let l = parse_map("ring", "<s>", RING).unwrap();
        assert!(l.is_one_way());
        assert_eq!(
            l.cell(Pos::new(1, 0)),
            Cell::Track(Axis::Horizontal, Flow::Plus)
        );
        assert_eq!(
            l.cell(Pos::new(1, 3)),
            Cell::Track(Axis::Horizontal, Flow::Minus)
        );
        assert_eq!(
            l.cell(Pos::new(0, 1)),
            Cell::Track(Axis::Vertical, Flow::Minus)
        );
        assert_eq!(
            l.cell(Pos::new(2, 1)),
            Cell::Track(Axis::Vertical, Flow::Plus)
        );
        assert_eq!(l.to_map(), RING);
        // Moves go with the arrows only; turntables and the tracks beside them follow the track.
        assert!(l.allows(Pos::new(0, 2), Pos::new(0, 1)));
        assert!(!l.allows(Pos::new(0, 1), Pos::new(0, 2)));
        assert!(
            l.allows(Pos::new(0, 1), Pos::new(0, 0)),
            "up onto the turntable"
        );
        assert!(
            !l.allows(Pos::new(0, 0), Pos::new(0, 1)),
            "down off it, against '^'"
        );
        assert!(l.allows(Pos::new(1, 3), Pos::new(0, 3)));
        assert!(!l.allows(Pos::new(0, 3), Pos::new(1, 3)));
        // Two-way maps stay two-way.
        assert!(!parse_map("m", "<s>", "+-+D\n|S|.\nP-+.\n")
            .unwrap()
            .is_one_way());
    }

    #[test]
    fn a_one_way_network_that_cuts_a_cell_off_is_refused_with_its_cell() {
        let err = |text: &str| parse_map("m", "<s>", text).unwrap_err().to_string();
        // The alley cell (2, 1) points up, but nothing below it can drive up into it and nothing
        // above can drive down: the shelf it serves is cut off.
        let msg = err("+>+>+D\n^S^Sv.\n^SvSv.\nP<+<+.\n");
        assert!(
            msg.starts_with("invalid layout at cell (x=2, y=1): one-way flow: the track serving the shelf at (x=1, y=1) cannot be reached from parking place 1"),
            "{msg}"
        );
        assert!(
            msg.contains(
                "turn a one-way track ('^', 'v', '<', '>') around or make it two-way ('|', '-')"
            ),
            "{msg}"
        );
        // The bottom corridor points right: a robot reaching parking place 2 can never leave it.
        let msg = err("+>+D\n^SvD\n^SvD\nP>P.\n");
        assert!(
            msg.starts_with("invalid layout at cell (x=2, y=3): one-way flow: parking place 2 cannot get back to parking place 1"),
            "{msg}"
        );
        // A destination served from a one-way dead end.
        let msg = err("+>+>+\n^SvS^D\n^SvS^.\nP<+<+.\n");
        assert!(
            msg.contains("the track serving the destination at (x=5, y=1)"),
            "{msg}"
        );
        // The same maps with two-way tracks are fine.
        for text in ["+-+D\n|S|.\n|S|.\nP-+.\n", "+-+D\n|S|D\n|S|D\nP-P.\n"] {
            parse_map("m", "<s>", text).unwrap();
        }
    }

    #[test]
    fn shelf_without_right_alley_is_refused_with_its_cell() {
        let text = "+-+D\n|S|D\nP-+.\nS...\n";
        let msg = parse_map("m", "<s>", text).unwrap_err().to_string();
        assert!(msg.contains("(x=0, y=3)"), "{msg}");
        assert!(msg.contains("no track reaches this stocked shelf"), "{msg}");
    }
}
