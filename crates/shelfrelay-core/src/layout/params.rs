//! The TOML file form: either the paper's parametric family (`tables`, `places`, ...) or a drawn
//! `map`, with a name and a description.
//!
//! ```toml
//! name = "paper-1"
//! description = "Configuration 1 of the paper"
//! tables = 5          # table columns of shelves; alleys = tables + 1
//! places = 10         # shelves per table column
//! destinations = 12   # drop-off destinations beside the right-most alley
//! parking = 6         # optional: parking places along the bottom corridor from the left
//!                     # (default: tables + 1, one per alley)
//! corridor_every = 0  # optional: a cross-corridor after every k places (0: top and bottom only)
//! flow = "two-way"    # optional: "one-way" gives every alley and corridor a direction
//! destination_side = "right"  # optional: "bottom" puts the destinations in a row under the
//!                     # bottom corridor, under every other table column (at most `tables` / 2)
//! ```

use super::{map, Layout};
use crate::error::{Error, Result};
use serde::Deserialize;

/// The TOML file as written (not yet checked).
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct LayoutFile {
    pub name: Option<String>,
    pub description: Option<String>,
    pub tables: Option<i64>,
    pub places: Option<i64>,
    pub destinations: Option<i64>,
    pub parking: Option<i64>,
    pub corridor_every: Option<i64>,
    pub flow: Option<String>,
    pub destination_side: Option<String>,
    pub map: Option<String>,
}

/// The parametric family of the paper: alley columns of track alternating with table columns of
/// shelves, the first and last column an alley, a cross-corridor along the top and bottom row (and
/// every `corridor_every` places), turntables where alleys meet corridors, destinations in a column
/// beside the right-most alley, parking along the bottom corridor from the left.
///
/// With `one_way` (`flow = "one-way"`, beyond the paper) the tracks are one-way: alleys alternate
/// up and down from the left (alley 1 up, alley 2 down, ...), except that the last alley runs
/// down; the bottom corridor runs left, the top one right, so that the outer ring (left alley up,
/// top corridor right, right alley down, bottom corridor left) is a cycle. The cross-corridors
/// alternate from the bottom up, the last one left: the destinations' alley's last block then
/// has a way out besides the parking corner. Every alley and corridor runs from one side of the
/// ring to the other, so every cell is reachable and can get back. Turntables, parking places and
/// (without `bottom_docks`) the alleys' last block (below the last cross-corridor, or all of
/// them without one) stay two-way: a one-way alley ending on the parking corridor would trap
/// every robot in it behind a parked robot.
///
/// With `bottom_docks` (`destination_side = "bottom"`, beyond the paper: outbound docks along a
/// long side of a wide warehouse) there is no destination column: a row under the bottom
/// corridor holds the destinations, under `destinations` of the table columns right of an alley
/// running down (every other one; centred, as the column's are), each dropped into from a
/// one-cell stub down under that alley. A lane running left under the dock row joins the stubs'
/// feet to stubs up under the alleys between, so a robot that has dropped drives on, left and
/// up, and no dock is a dead end; with one-way flow the alleys' last block runs as the alley
/// above it (docs/model.md, "Docks along the bottom").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Params {
    pub tables: u32,
    pub places: u32,
    pub destinations: u32,
    pub parking: u32,
    pub corridor_every: u32,
    pub one_way: bool,
    pub bottom_docks: bool,
}

impl Params {
    /// Width `XW` of the warehouse proper: `tables` table columns and `tables + 1` alleys.
    pub fn xw(&self) -> u32 {
        2 * self.tables + 1
    }

    /// Height `YW`: the places, the top and bottom corridors and the extra cross-corridors.
    pub fn yw(&self) -> u32 {
        // `corridor_every = 0`: no cross-corridor but the top and bottom ones.
        let extra = (self.places - 1)
            .checked_div(self.corridor_every)
            .unwrap_or(0);
        self.places + 2 + extra
    }

    /// The most destinations the family can hold: a column's cells (`YW`) beside the right-most
    /// alley, or one under every other table column (those right of an alley running down)
    /// under the bottom corridor.
    pub fn max_destinations(&self) -> u32 {
        if self.bottom_docks {
            self.tables / 2
        } else {
            self.yw()
        }
    }

    /// The map text of this family member (the destination column is one column right of `XW`;
    /// with `bottom_docks`, the destination row is one row under `YW`).
    pub fn to_map(&self) -> String {
        let (xw, yw) = (self.xw(), self.yw());
        let mut corridor = vec![false; yw as usize];
        corridor[0] = true;
        corridor[yw as usize - 1] = true;
        if self.corridor_every > 0 {
            let mut y = 1;
            let mut in_block = 0;
            while y < yw - 1 {
                if in_block == self.corridor_every {
                    corridor[y as usize] = true;
                    in_block = 0;
                } else {
                    in_block += 1;
                }
                y += 1;
            }
        }
        let first_dest = (yw - self.destinations) / 2;
        // One-way directions: of alley x (its index x / 2) and of corridor row y (its index among
        // the corridors, from the top).
        let alley_track = |x: u32| match (self.one_way, x == xw - 1 || (x / 2) % 2 == 1) {
            (false, _) => '|',
            (true, true) => 'v',
            (true, false) => '^',
        };
        let mut corridor_track = vec!['-'; yw as usize];
        if self.one_way {
            // Counted from the bottom (the bottom corridor 0): the last cross-corridor (1) runs
            // left, away from the destinations' alley, and the ones above alternate; the top one
            // runs right (the ring).
            let rows: Vec<usize> = (0..yw as usize).filter(|&y| corridor[y]).collect();
            for (k, &y) in rows.iter().rev().enumerate() {
                corridor_track[y] = if k == 0 || (y != 0 && k % 2 == 1) {
                    '<'
                } else {
                    '>'
                };
            }
        }
        let last_cross = (1..yw - 1)
            .rev()
            .find(|&y| corridor[y as usize])
            .unwrap_or(0);
        // With bottom docks: the alleys from the first dock's stub up to the last dock's stub
        // down (`docks_span`); their last block runs as the alley above it.
        let first_dock = (self.tables / 2).saturating_sub(self.destinations) / 2;
        let docks_span = 4 * first_dock..=4 * (first_dock + self.destinations) - 2;
        let in_span = |x: u32| self.bottom_docks && docks_span.contains(&x);
        let mut out = String::new();
        for y in 0..yw {
            for x in 0..xw {
                let alley = x % 2 == 0;
                let ch = if y == yw - 1 && x < self.parking {
                    'P'
                } else if corridor[y as usize] {
                    if alley {
                        '+'
                    } else {
                        corridor_track[y as usize]
                    }
                } else if alley {
                    if y > last_cross && !in_span(x) {
                        '|'
                    } else {
                        alley_track(x)
                    }
                } else {
                    'S'
                };
                out.push(ch);
            }
            if !self.bottom_docks {
                let dest = y >= first_dest && y < first_dest + self.destinations;
                out.push(if dest { 'D' } else { '.' });
            }
            out.push('\n');
        }
        if self.bottom_docks {
            // A stub runs as the alley above it (down under every other alley, from alley 1).
            // The docks are the table columns right of a stub down (x = 2t + 1, t odd), the
            // centred `destinations` of them, each served from that stub. A lane running left
            // joins the stubs' feet from the stub up left of the first dock to the last dock's
            // stub down: a robot drives down its alley and stub, drops on the way, and leaves
            // left along the lane and up the next stub and alley (no dead end; docs/model.md).
            let down = |x: u32| x == xw - 1 || (x / 2) % 2 == 1;
            let (left, right) = (*docks_span.start(), *docks_span.end());
            let docks = |x: u32| x % 4 == 3 && x > left && x < right + 2;
            for x in 0..xw {
                out.push(
                    match (docks(x), x % 2 == 0 && (left..=right).contains(&x)) {
                        (true, _) => 'D',
                        (_, true) if down(x) => 'v',
                        (_, true) => '^',
                        _ => '.',
                    },
                );
            }
            out.push('\n');
            for x in 0..xw {
                out.push(match (left..=right).contains(&x) {
                    false => '.',
                    true if x % 2 == 0 => '+',
                    true => '<',
                });
            }
            out.push('\n');
        }
        out
    }
}

fn count(name: &str, v: Option<i64>, default: Option<i64>, min: i64, max: i64) -> Result<u32> {
    let v = match v.or(default) {
        Some(v) => v,
        None => {
            return Err(Error::param(
                name,
                "is missing (a whole number is required)",
            ))
        }
    };
    if v < min || v > max {
        return Err(Error::param(
            name,
            format!("{v} is out of range; allowed: {min} to {max}"),
        ));
    }
    Ok(v as u32)
}

/// Parses a TOML layout file into a checked [`Layout`].
///
/// Arguments: `default_name` is used when the file has no `name`; `source` names the file in
/// error messages; a leading UTF-8 byte order mark is skipped. Errors: [`Error::Parse`] for TOML
/// syntax or unknown keys, [`Error::Parameter`] for out-of-range numbers, and the errors of
/// [`Layout::from_cells`].
pub fn parse_toml(default_name: &str, source: &str, text: &str) -> Result<Layout> {
    parse_toml_with_flow(default_name, source, text, None)
}

/// The error for a `flow` given with a drawn map (`source` names it).
pub fn flow_on_map(source: &str, flow: &str) -> Error {
    Error::param(
        "flow",
        format!(
            "{flow:?} given for {source}, a drawn map; flow applies to the family layouts (tables, places, destinations: every shipped preset); in a map, draw one-way tracks with '^', 'v', '<', '>'"
        ),
    )
}

/// As [`parse_toml`], with the family's `flow` (`"two-way"` or `"one-way"`) set over what the
/// file says (`None`: as the file says). Errors as [`parse_toml`]; a `flow` for a file with a
/// `map` is an [`Error::Parameter`] ([`flow_on_map`]).
pub fn parse_toml_with_flow(
    default_name: &str,
    source: &str,
    text: &str,
    flow: Option<&str>,
) -> Result<Layout> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut file: LayoutFile = toml::from_str(text).map_err(|e| {
        let (line, column) = e
            .span()
            .map(|s| line_col(text, s.start))
            .unwrap_or((1, 1));
        Error::Parse {
            file: source.to_string(),
            line,
            column,
            message: e.message().to_string()
                + "; allowed keys: name, description, tables, places, destinations, parking, corridor_every, flow, destination_side, map",
        }
    })?;
    if let Some(f) = flow {
        if file.map.is_some() {
            return Err(flow_on_map(source, f));
        }
        file.flow = Some(f.to_string());
    }
    let name = file
        .name
        .clone()
        .unwrap_or_else(|| default_name.to_string());
    let description = file.description.clone().unwrap_or_default();
    let family_keys = file.tables.is_some() || file.places.is_some() || file.destinations.is_some();
    let mut layout =
        match (&file.map, family_keys) {
            (Some(_), true) => return Err(Error::Parse {
                file: source.to_string(),
                line: 1,
                column: 1,
                message:
                    "give either `map` or the family keys (tables, places, destinations), not both"
                        .into(),
            }),
            (Some(_), false) if file.destination_side.is_some() => return Err(Error::Parse {
                file: source.to_string(),
                line: 1,
                column: 1,
                message:
                    "`destination_side` applies to the family keys (tables, places, destinations); in a `map`, draw the destinations ('D') where they are"
                        .into(),
            }),
            (Some(_), false) if file.flow.is_some() => return Err(Error::Parse {
                file: source.to_string(),
                line: 1,
                column: 1,
                message:
                    "`flow` applies to the family keys (tables, places, destinations); in a `map`, draw one-way tracks with '^', 'v', '<', '>'"
                        .into(),
            }),
            (Some(m), false) => map::parse_map(&name, source, m)?,
            (None, _) => {
                let params = family(&file)?;
                map::parse_map(&name, source, &params.to_map())?
            }
        };
    layout.name = name;
    layout.description = description;
    Ok(layout)
}

/// The parametric family values of a file, checked.
pub fn family(file: &LayoutFile) -> Result<Params> {
    const BIG: i64 = 2000;
    let tables = count("tables", file.tables, None, 1, BIG)?;
    let places = count("places", file.places, None, 1, BIG)?;
    let corridor_every = count("corridor_every", file.corridor_every, Some(0), 0, BIG)?;
    let one_way = match file.flow.as_deref() {
        None | Some("two-way") => false,
        Some("one-way") => true,
        Some(other) => {
            return Err(Error::param(
                "flow",
                format!(
                    "{other:?} is not a flow; allowed: \"two-way\" (the default) or \"one-way\""
                ),
            ))
        }
    };
    let bottom_docks = match file.destination_side.as_deref() {
        None | Some("right") => false,
        Some("bottom") => true,
        Some(other) => {
            return Err(Error::param(
                "destination_side",
                format!(
                    "{other:?} is not a side; allowed: \"right\" (the default: a column beside the right-most alley) or \"bottom\" (a row under the bottom corridor, at most `tables` / 2 destinations)"
                ),
            ))
        }
    };
    if bottom_docks && tables < 2 {
        return Err(Error::param(
            "destination_side",
            "\"bottom\" needs at least 2 tables (a dock sits under every other table column, right of an alley running down)",
        ));
    }
    let mut p = Params {
        tables,
        places,
        destinations: 1,
        parking: 1,
        corridor_every,
        one_way,
        bottom_docks,
    };
    p.destinations = count(
        "destinations",
        file.destinations,
        None,
        1,
        p.max_destinations() as i64,
    )?;
    // Default: one place per alley, from the bottom-left (the most robots the cooperative
    // strategy can give an alley each, plus the one it sends back to parking).
    p.parking = count(
        "parking",
        file.parking,
        Some(tables as i64 + 1),
        1,
        p.xw() as i64,
    )?;
    // The destination column, or the dock row and its lane under the bottom corridor.
    let cells = match p.bottom_docks {
        false => (p.xw() as usize + 1) * (p.yw() as usize + 1),
        true => p.xw() as usize * (p.yw() as usize + 2),
    };
    if cells > map::MAX_CELLS {
        return Err(Error::param(
            "tables",
            format!(
                "a {tables} x {places} warehouse has {cells} cells, more than the limit of {}",
                map::MAX_CELLS
            ),
        ));
    }
    Ok(p)
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before
        .rsplit('\n')
        .next()
        .map(|s| s.chars().count())
        .unwrap_or(0)
        + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_sizes() {
        let l = parse_toml("x", "<s>", "tables = 5\nplaces = 10\ndestinations = 12\n").unwrap();
        // W = (11, 12) plus the destination column.
        assert_eq!((l.width(), l.height()), (12, 12));
        assert_eq!(l.destinations().len(), 12);
        assert_eq!(l.shelves().len(), 50);
        let l = parse_toml("x", "<s>", "tables = 10\nplaces = 5\ndestinations = 6\n").unwrap();
        assert_eq!((l.width(), l.height()), (22, 7));
        assert_eq!(l.shelves().len(), 50);
    }

    #[test]
    fn bad_keys_and_values() {
        let e = parse_toml("x", "f.toml", "tables = 5\nplace = 10\n")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("f.toml:2:1"), "{e}");
        let e = parse_toml("x", "f.toml", "tables = 0\nplaces = 10\ndestinations = 1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("tables: 0 is out of range"), "{e}");
    }

    #[test]
    fn flow_given_over_the_file_turns_any_family_one_way_and_is_refused_for_a_map() {
        for name in crate::layout::named::names() {
            let shipped = crate::layout::named::get(&name).unwrap();
            assert!(!shipped.is_one_way(), "{name}");
            let one = crate::layout::named::get_with_flow(&name, Some("one-way")).unwrap();
            assert!(one.is_one_way(), "{name}");
            assert_eq!(one.shelves(), shipped.shelves(), "{name}");
            let two = crate::layout::named::get_with_flow(&name, Some("two-way")).unwrap();
            assert_eq!(two.to_map(), shipped.to_map(), "{name}");
        }
        let base = "tables = 3\nplaces = 4\ndestinations = 2\nflow = \"one-way\"\n";
        let two = parse_toml_with_flow("x", "<s>", base, Some("two-way")).unwrap();
        assert!(!two.is_one_way());
        let e = parse_toml_with_flow("x", "f.toml", base, Some("sideways"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("\"sideways\" is not a flow; allowed: \"two-way\""),
            "{e}"
        );
        let e = parse_toml_with_flow(
            "x",
            "m.toml",
            "map = \"+-+D\\n|S|.\\nP-+.\\n\"\n",
            Some("one-way"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("m.toml, a drawn map"), "{e}");
    }

    #[test]
    fn a_byte_order_mark_is_skipped() {
        let text = "tables = 2\r\nplaces = 3\r\ndestinations = 1\r\n";
        let want = parse_toml("x", "<s>", text).unwrap().to_map();
        let l = parse_toml("x", "<s>", &format!("\u{feff}{text}")).unwrap();
        assert_eq!(l.to_map(), want);
    }

    #[test]
    fn one_way_flow_alternates_alleys_and_corridors_and_every_size_checks() {
        let text = "tables = 3\nplaces = 4\ndestinations = 2\nparking = 2\ncorridor_every = 2\nflow = \"one-way\"\n";
        let l = parse_toml("x", "<s>", text).unwrap();
        // Alleys: up, down, up, and the last one down, but two-way below the last
        // cross-corridor; corridors from the top: right, left, and the bottom one left (two-way
        // under the parking places).
        assert_eq!(
            l.to_map(),
            "+>+>+>+.\n^SvS^Sv.\n^SvS^SvD\n+<+<+<+D\n|S|S|S|.\n|S|S|S|.\nPP+<+<+.\n"
        );
        // The family is one strongly connected network at every size (the checker proves it).
        for tables in 1..=6 {
            for places in 1..=7 {
                for every in 0..=3 {
                    for parking in [1, tables + 1, 2 * tables + 1] {
                        let text = format!("tables = {tables}\nplaces = {places}\ndestinations = 1\nparking = {parking}\ncorridor_every = {every}\nflow = \"one-way\"\n");
                        let l =
                            parse_toml("x", "<s>", &text).unwrap_or_else(|e| panic!("{text}: {e}"));
                        assert!(l.is_one_way(), "{text}");
                    }
                }
            }
        }
    }

    #[test]
    fn flow_defaults_to_two_way_and_other_values_are_refused() {
        let base = "tables = 2\nplaces = 3\ndestinations = 1\n";
        let plain = parse_toml("x", "<s>", base).unwrap();
        assert!(!plain.is_one_way());
        let two = parse_toml("x", "<s>", &format!("{base}flow = \"two-way\"\n")).unwrap();
        assert_eq!(two.to_map(), plain.to_map());
        let e = parse_toml("x", "f.toml", &format!("{base}flow = \"sideways\"\n"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "invalid parameter flow: \"sideways\" is not a flow; allowed: \"two-way\" (the default) or \"one-way\""
        );
        let e = parse_toml(
            "x",
            "f.toml",
            "map = \"+-+D\\n|S|.\\nP-+.\\n\"\nflow = \"one-way\"\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("`flow` applies to the family keys"), "{e}");
    }

    #[test]
    fn bottom_docks_put_the_destinations_under_the_bottom_corridor() {
        let base = "tables = 4\nplaces = 3\nparking = 9\n";
        let l = parse_toml(
            "x",
            "<s>",
            &format!("{base}destinations = 2\ndestination_side = \"bottom\"\n"),
        )
        .unwrap();
        // No destination column; a row of docks under the table columns right of an alley
        // running down (here table column 1 only: at most tables / 2 = 2 docks, centred), each
        // served from a stub down under that alley, the lane running left under them to the stub
        // up on its left; the parking corridor above them.
        assert_eq!(
            l.to_map(),
            "+-+-+-+-+\n|S|S|S|S|\n|S|S|S|S|\n|S|S|S|S|\nPPPPPPPPP\n^.vD^.vD.\n+<+<+<+..\n"
        );
        assert_eq!(l.destinations().len(), 2);
        // One-way: over the docks the alleys' last block runs as the alley above it, into the
        // stub below it; elsewhere it stays two-way.
        let one = parse_toml(
            "x",
            "<s>",
            "tables = 4\nplaces = 2\ncorridor_every = 1\ndestinations = 1\nparking = 9\nflow = \"one-way\"\ndestination_side = \"bottom\"\n",
        )
        .unwrap();
        assert_eq!(
            one.to_map(),
            "+>+>+>+>+\n^SvS^SvSv\n+<+<+<+<+\n^SvS|S|S|\nPPPPPPPPP\n^.vD.....\n+<+......\n"
        );
        // "right" is the default, the paper's layouts unchanged.
        let right = parse_toml(
            "x",
            "<s>",
            &format!("{base}destinations = 2\ndestination_side = \"right\"\n"),
        )
        .unwrap();
        let plain = parse_toml("x", "<s>", &format!("{base}destinations = 2\n")).unwrap();
        assert_eq!(right.to_map(), plain.to_map());
        // As many docks as the family holds, one-way too: the checker accepts every size.
        for tables in 2..=7 {
            for every in 0..=2 {
                let text = format!("tables = {tables}\nplaces = 4\ncorridor_every = {every}\ndestinations = {}\nparking = {}\nflow = \"one-way\"\ndestination_side = \"bottom\"\n", tables / 2, 2 * tables + 1);
                let l = parse_toml("x", "<s>", &text).unwrap_or_else(|e| panic!("{text}: {e}"));
                assert_eq!(l.destinations().len(), (tables / 2) as usize, "{text}");
            }
        }
        let e = parse_toml(
            "x",
            "f.toml",
            &format!("{base}destinations = 5\ndestination_side = \"bottom\"\n"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("destinations: 5 is out of range; allowed: 1 to 2"),
            "{e}"
        );
        let e = parse_toml(
            "x",
            "f.toml",
            "tables = 1\nplaces = 3\ndestinations = 1\ndestination_side = \"bottom\"\n",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("needs at least 2 tables"), "{e}");
        let e = parse_toml(
            "x",
            "f.toml",
            &format!("{base}destinations = 1\ndestination_side = \"left\"\n"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("destination_side: \"left\" is not a side; allowed: \"right\""),
            "{e}"
        );
        let e = parse_toml(
            "x",
            "f.toml",
            "map = \"+-+D\\n|S|.\\nP-+.\\n\"\ndestination_side = \"bottom\"\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("`destination_side` applies to the family keys"),
            "{e}"
        );
    }

    #[test]
    fn cross_corridors() {
        let p = Params {
            tables: 2,
            places: 6,
            destinations: 2,
            parking: 2,
            corridor_every: 3,
            one_way: false,
            bottom_docks: false,
        };
        assert_eq!(p.yw(), 9);
        let l = map::parse_map("c", "<s>", &p.to_map()).unwrap();
        assert_eq!(l.shelves().len(), 12);
    }
}
