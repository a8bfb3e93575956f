//! Warehouse layouts: the file forms (a text map, a TOML file for the parametric family) and the
//! checked [`Layout`] they both become.
//!
//! The serde/text forms are not the validated form: [`map::parse_map`] and [`params::Params`]
//! produce a `Layout` only through [`Layout::from_cells`], which checks that the layout can work.

pub mod map;
pub mod movingai;
pub mod named;
pub mod params;
mod text;

use crate::error::{Error, Result};
use serde::Serialize;
use std::io::Read;
use std::path::Path;

/// Largest layout file [`Layout::from_file`] reads, in bytes (16 MiB). A map at the cell limit
/// ([`map::MAX_CELLS`], e.g. 2000 x 2000) is about 4 MB; the cap keeps a runaway file (or
/// `/dev/zero`) from being read into memory.
pub const MAX_FILE_BYTES: u64 = 16 * 1024 * 1024;

/// A cell position in the warehouse grid: `x` grows to the right, `y` grows downwards (row 0 is
/// the top row of a map file).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct Pos {
    pub x: u32,
    pub y: u32,
}

impl Pos {
    /// A position from its coordinates.
    pub const fn new(x: u32, y: u32) -> Self {
        Pos { x, y }
    }
}

impl std::fmt::Display for Pos {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "(x={}, y={})", self.x, self.y)
    }
}

/// The axis a plain track runs along.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Axis {
    /// Along x (a corridor row).
    Horizontal,
    /// Along y (an alley column).
    Vertical,
}

/// Which way robots may drive along a plain track (one-way flow is beyond the paper: see
/// `docs/model.md`, "One-way flow").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Flow {
    /// Both ways along the axis, as in the paper (`-`, `|`).
    TwoWay,
    /// Only towards the growing coordinate: right on a horizontal track (`>`), down on a
    /// vertical one (`v`).
    Plus,
    /// Only towards the shrinking coordinate: left (`<`) or up (`^`).
    Minus,
}

impl Flow {
    /// Whether a move by `step` (-1 or +1) along the track's axis goes with this flow.
    pub fn allows(self, step: i64) -> bool {
        match self {
            Flow::TwoWay => true,
            Flow::Plus => step > 0,
            Flow::Minus => step < 0,
        }
    }
}

/// What one cell of the grid holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cell {
    /// Nothing: no robot can be there, no cargo either.
    Wall,
    /// A plain rail track `T`; a robot on it moves forward or backward along its axis only, and
    /// on a one-way track only in the direction of its [`Flow`].
    Track(Axis, Flow),
    /// A turntable: a track cell where a robot can turn 90 degrees (cost `gt`).
    Turntable,
    /// A storage shelf `S`; `stocked` says whether it holds a cargo at the start.
    Shelf { stocked: bool },
    /// A drop-off destination `D` (its index in [`Layout::destinations`]).
    Destination(u32),
}

impl Cell {
    /// Whether robots can stand on this cell.
    pub fn is_track(self) -> bool {
        matches!(self, Cell::Track(..) | Cell::Turntable)
    }

    /// Whether a robot standing here can face along y, so that its side manipulator reaches the
    /// cells at x-1 and x+1 (a vertical track, or a turntable turned vertically).
    pub fn can_face_vertical(self) -> bool {
        matches!(self, Cell::Track(Axis::Vertical, _) | Cell::Turntable)
    }
}

/// A checked warehouse `W[XW, YW]`: every shelf and destination is reachable, the tracks form one
/// network, and there is at least one parking place.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// A short name (the preset's name or the file's stem).
    pub name: String,
    /// One line saying what the layout is.
    pub description: String,
    width: u32,
    height: u32,
    cells: Vec<Cell>,
    /// The destinations `D`, numbered in reading order (top to bottom, then left to right).
    destinations: Vec<Pos>,
    /// Parking places, in the order robots use them: robot `i` starts on place `i`.
    parking: Vec<Pos>,
    /// Every shelf, in reading order.
    shelves: Vec<Pos>,
    /// Whether some track is one-way.
    one_way: bool,
}

impl Layout {
    /// Builds and checks a layout from a grid of cells (row-major, `width * height` cells) and its
    /// parking places.
    ///
    /// Errors: [`Error::Layout`] naming the cell when a shelf, destination or parking place cannot
    /// be used, when a turntable has fewer than two tracks beside it, or when the tracks are not one
    /// connected network.
    pub fn from_cells(
        name: &str,
        description: &str,
        width: u32,
        height: u32,
        cells: Vec<Cell>,
        parking: Vec<Pos>,
    ) -> Result<Layout> {
        if width == 0 || height == 0 {
            return Err(Error::layout("the map is empty", None));
        }
        if cells.len() != (width as usize) * (height as usize) {
            return Err(Error::layout(
                format!("{} cells given for a {width} x {height} grid", cells.len()),
                None,
            ));
        }
        let mut layout = Layout {
            name: name.to_string(),
            description: description.to_string(),
            width,
            height,
            cells,
            destinations: Vec::new(),
            parking,
            shelves: Vec::new(),
            one_way: false,
        };
        // Number destinations and list shelves in reading order.
        let mut next_dest = 0u32;
        for y in 0..height {
            for x in 0..width {
                let p = Pos::new(x, y);
                match layout.cell(p) {
                    Cell::Destination(_) => {
                        layout.set(p, Cell::Destination(next_dest));
                        layout.destinations.push(p);
                        next_dest += 1;
                    }
                    Cell::Shelf { .. } => layout.shelves.push(p),
                    _ => {}
                }
            }
        }
        layout.one_way = layout
            .cells
            .iter()
            .any(|c| matches!(c, Cell::Track(_, Flow::Plus | Flow::Minus)));
        layout.check()?;
        Ok(layout)
    }

    /// Reads a layout file: a TOML file when its name ends in `.toml` (any case), else a text map.
    /// The layout is named after the file's stem unless a TOML file names it. This is the one
    /// place a layout file is read.
    ///
    /// Errors: [`Error::Io`] when the file cannot be read; an [`Error::InFile`] layout error when
    /// it has more than [`MAX_FILE_BYTES`] bytes (at most that many are read) or is not UTF-8;
    /// the errors of [`map::parse_map`] and [`params::parse_toml`], every one naming the file.
    pub fn from_file(path: &Path) -> Result<Layout> {
        Layout::from_file_with_flow(path, None)
    }

    /// As [`Layout::from_file`], with the family's `flow` set (`"two-way"` or `"one-way"`) over
    /// what a TOML file says. Errors as [`Layout::from_file`], and [`Error::Parameter`] for a
    /// `flow` given with a drawn map (a text map, or a TOML file with `map`).
    pub fn from_file_with_flow(path: &Path, flow: Option<&str>) -> Result<Layout> {
        let shown = path.display().to_string();
        let io = |e: std::io::Error| Error::Io {
            path: shown.clone(),
            message: e.to_string(),
        };
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|f| f.take(MAX_FILE_BYTES + 1).read_to_end(&mut bytes))
            .map_err(io)?;
        if bytes.len() as u64 > MAX_FILE_BYTES {
            return Err(Error::layout(
                format!(
                    "the file is larger than {MAX_FILE_BYTES} bytes (16 MiB), the limit for a layout file"
                ),
                None,
            )
            .in_file(&shown));
        }
        let text = String::from_utf8(bytes).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            Error::layout(
                format!("the file is not UTF-8 text (byte {at} is not); a layout file is UTF-8"),
                None,
            )
            .in_file(&shown)
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let toml = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("toml"));
        let parsed = if toml {
            params::parse_toml_with_flow(&stem, &shown, &text, flow)
        } else if let Some(f) = flow {
            Err(params::flow_on_map(&shown, f))
        } else {
            map::parse_map(&stem, &shown, &text)
        };
        parsed.map_err(|e| e.in_file(&shown))
    }

    fn set(&mut self, p: Pos, c: Cell) {
        let i = self.index(p);
        self.cells[i] = c;
    }

    fn check(&self) -> Result<()> {
        if self.destinations.is_empty() {
            return Err(Error::layout(
                "the layout has no destination (`D` in a map)",
                None,
            ));
        }
        if self.parking.is_empty() {
            return Err(Error::layout(
                "the layout has no parking place (`P` in a map)",
                None,
            ));
        }
        let mut taken = vec![false; self.cells.len()];
        for (i, &p) in self.parking.iter().enumerate() {
            if p.x >= self.width || p.y >= self.height {
                return Err(Error::layout(
                    format!(
                        "parking place {} at {p} is outside the {} x {} grid",
                        i + 1,
                        self.width,
                        self.height
                    ),
                    None,
                ));
            }
            if !self.cell(p).is_track() {
                return Err(Error::layout(
                    format!("parking place {} is not on a track", i + 1),
                    Some((p.x as usize, p.y as usize)),
                ));
            }
            if std::mem::replace(&mut taken[self.index(p)], true) {
                return Err(Error::layout(
                    "two parking places on one cell",
                    Some((p.x as usize, p.y as usize)),
                ));
            }
        }
        for y in 0..self.height {
            for x in 0..self.width {
                let p = Pos::new(x, y);
                let at = Some((x as usize, y as usize));
                match self.cell(p) {
                    Cell::Turntable => {
                        let n = [(0i64, -1i64), (1, 0), (0, 1), (-1, 0)]
                            .iter()
                            .filter(|(dx, dy)| {
                                self.neighbour(p, *dx, *dy)
                                    .map(|q| self.connects(p, q))
                                    .unwrap_or(false)
                            })
                            .count();
                        if n < 2 {
                            return Err(Error::layout(
                                format!("a turntable needs tracks on at least two sides, this one has {n}"),
                                at,
                            ));
                        }
                    }
                    Cell::Track(axis, _) => {
                        let (dx, dy) = match axis {
                            Axis::Horizontal => (1, 0),
                            Axis::Vertical => (0, 1),
                        };
                        let ends = [(dx, dy), (-dx, -dy)]
                            .iter()
                            .filter(|(dx, dy)| {
                                self.neighbour(p, *dx, *dy)
                                    .map(|q| self.connects(p, q))
                                    .unwrap_or(false)
                            })
                            .count();
                        if ends == 0 {
                            return Err(Error::layout(
                                "a track cell joins no other track along its direction",
                                at,
                            ));
                        }
                    }
                    // Cargo is picked only from the alley on a shelf's right, so every shelf
                    // needs one: an empty shelf reached only from its left would take cargo
                    // handed over by a cooperative robot that nobody can pick up again.
                    Cell::Shelf { stocked } if self.handling_cell(p, 1).is_none() => {
                        let what = if stocked {
                            "no track reaches this stocked shelf"
                        } else if self.handling_cell(p, -1).is_some() {
                            "this empty shelf has a track only on its left: cargo handed over onto it could never be picked up again"
                        } else {
                            "no track reaches this empty shelf"
                        };
                        return Err(Error::layout(
                            format!("{what}; cargo is picked from the alley on a shelf's right (x+1), which must be a vertical track or a turntable, so every shelf, stocked or empty, needs one there (or draw '.' instead of the shelf)"),
                            at,
                        ));
                    }
                    Cell::Shelf { .. } => {}
                    Cell::Destination(_) => {
                        if self.handling_cell(p, -1).is_none() {
                            return Err(Error::layout(
                                "no track reaches this destination: cargo is dropped from the alley on its left (x-1), which must be a vertical track or a turntable",
                                at,
                            ));
                        }
                    }
                    Cell::Wall => {}
                }
            }
        }
        self.check_connected()?;
        if self.is_one_way() {
            self.check_flow()?;
        }
        Ok(())
    }

    /// The cells reachable from `root` driving with the flow (`reverse`: the cells from which
    /// `root` is reachable). A turntable is one cell here: a robot on it can turn to any side.
    fn flow_reach(&self, root: Pos, reverse: bool) -> Vec<bool> {
        let mut seen = vec![false; self.cells.len()];
        let mut stack = vec![root];
        seen[self.index(root)] = true;
        while let Some(p) = stack.pop() {
            for (dx, dy) in [(0i64, -1i64), (1, 0), (0, 1), (-1, 0)] {
                if let Some(q) = self.neighbour(p, dx, dy) {
                    let qi = self.index(q);
                    let ok = if reverse {
                        self.allows(q, p)
                    } else {
                        self.allows(p, q)
                    };
                    if !seen[qi] && ok {
                        seen[qi] = true;
                        stack.push(q);
                    }
                }
            }
        }
        seen
    }

    /// One-way flow: every track cell must be reachable from the first parking place along the
    /// tracks' directions and able to get back to it (one strongly connected network), so that
    /// no shelf, destination or parking place is cut off and no robot can be trapped. The cell
    /// named is the first failing parking place, then the track serving a destination or a
    /// shelf, then any other track.
    fn check_flow(&self) -> Result<()> {
        let root = self.parking[0];
        let from_root = self.flow_reach(root, false);
        let to_root = self.flow_reach(root, true);
        let mut roles: Vec<(Pos, String)> = Vec::new();
        for (i, &p) in self.parking.iter().enumerate() {
            roles.push((p, format!("parking place {}", i + 1)));
        }
        for &d in &self.destinations {
            if let Some(q) = self.handling_cell(d, -1) {
                roles.push((q, format!("the track serving the destination at {d}")));
            }
        }
        for &s in &self.shelves {
            if let Some(q) = self.handling_cell(s, 1) {
                roles.push((q, format!("the track serving the shelf at {s}")));
            }
        }
        for i in 0..self.cells.len() {
            if self.cells[i].is_track() {
                roles.push((self.pos(i), "this track".to_string()));
            }
        }
        for (p, role) in roles {
            let i = self.index(p);
            let problem = if !from_root[i] {
                "cannot be reached from"
            } else if !to_root[i] {
                "cannot get back to"
            } else {
                continue;
            };
            return Err(Error::layout(
                format!("one-way flow: {role} {problem} parking place 1 along the tracks' directions; every track must be reachable from the parking places and able to get back to them: turn a one-way track ('^', 'v', '<', '>') around or make it two-way ('|', '-')"),
                Some((p.x as usize, p.y as usize)),
            ));
        }
        Ok(())
    }

    /// Every track cell must be reachable from the first parking place.
    fn check_connected(&self) -> Result<()> {
        let start = self.parking[0];
        let mut seen = vec![false; self.cells.len()];
        let mut stack = vec![start];
        seen[self.index(start)] = true;
        while let Some(p) = stack.pop() {
            for (dx, dy) in [(0i64, -1i64), (1, 0), (0, 1), (-1, 0)] {
                if let Some(q) = self.neighbour(p, dx, dy) {
                    let qi = self.index(q);
                    if !seen[qi] && self.connects(p, q) {
                        seen[qi] = true;
                        stack.push(q);
                    }
                }
            }
        }
        for y in 0..self.height {
            for x in 0..self.width {
                let p = Pos::new(x, y);
                if self.cell(p).is_track() && !seen[self.index(p)] {
                    return Err(Error::layout(
                        "this track is cut off from the parking places (a track island)",
                        Some((x as usize, y as usize)),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Whether robots can drive directly between two neighbouring cells `p` and `q`.
    pub fn connects(&self, p: Pos, q: Pos) -> bool {
        let horizontal = p.y == q.y;
        let fits = |c: Cell| match c {
            Cell::Turntable => true,
            Cell::Track(Axis::Horizontal, _) => horizontal,
            Cell::Track(Axis::Vertical, _) => !horizontal,
            _ => false,
        };
        fits(self.cell(p)) && fits(self.cell(q))
    }

    /// Whether a robot may drive from `p` to its neighbour `q`: they [connect](Layout::connects)
    /// and the move goes with the flow of both cells (turntables are two-way).
    pub fn allows(&self, p: Pos, q: Pos) -> bool {
        let step = (q.x as i64 - p.x as i64) + (q.y as i64 - p.y as i64);
        let with_flow = |c: Cell| match c {
            Cell::Track(_, flow) => flow.allows(step),
            _ => true,
        };
        self.connects(p, q) && with_flow(self.cell(p)) && with_flow(self.cell(q))
    }

    /// Whether some track of the layout is one-way.
    pub fn is_one_way(&self) -> bool {
        self.one_way
    }

    /// The track cell from which a robot handles the shelf or destination at `p` with its side
    /// manipulator: `side = 1` is the cell on the right of `p` (x+1), `side = -1` the one on its
    /// left. `None` when that cell cannot hold a robot facing along y.
    pub fn handling_cell(&self, p: Pos, side: i64) -> Option<Pos> {
        let q = self.neighbour(p, side, 0)?;
        self.cell(q).can_face_vertical().then_some(q)
    }

    /// The neighbour of `p` by (dx, dy), if it is inside the grid.
    pub fn neighbour(&self, p: Pos, dx: i64, dy: i64) -> Option<Pos> {
        let x = p.x as i64 + dx;
        let y = p.y as i64 + dy;
        (x >= 0 && y >= 0 && x < self.width as i64 && y < self.height as i64)
            .then(|| Pos::new(x as u32, y as u32))
    }

    /// Width `XW` of the grid in cells.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height `YW` of the grid in cells.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The cell at `p` (which must be inside the grid).
    pub fn cell(&self, p: Pos) -> Cell {
        self.cells[self.index(p)]
    }

    /// Row-major index of `p`.
    pub fn index(&self, p: Pos) -> usize {
        p.y as usize * self.width as usize + p.x as usize
    }

    /// The position of row-major index `i`.
    pub fn pos(&self, i: usize) -> Pos {
        Pos::new(
            (i % self.width as usize) as u32,
            (i / self.width as usize) as u32,
        )
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    /// Whether the grid has no cells (never true for a checked layout).
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The destinations, by index.
    pub fn destinations(&self) -> &[Pos] {
        &self.destinations
    }

    /// The parking places, in the order robots use them.
    pub fn parking(&self) -> &[Pos] {
        &self.parking
    }

    /// Every shelf, in reading order.
    pub fn shelves(&self) -> &[Pos] {
        &self.shelves
    }

    /// The map text of this layout (the `map` file form), parking places drawn as `P`.
    pub fn to_map(&self) -> String {
        let mut chars: Vec<char> = self.cells.iter().map(|&c| map::cell_char(c)).collect();
        for &p in &self.parking {
            chars[self.index(p)] = 'P';
        }
        let mut out = String::with_capacity(self.cells.len() + self.height as usize);
        for row in chars.chunks(self.width as usize) {
            out.extend(row);
            out.push('\n');
        }
        out
    }
}
