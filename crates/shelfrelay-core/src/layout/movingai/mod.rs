//! MovingAI `.map` files (the MAPF benchmark grid format, also used by the League of Robot
//! Runners) converted into a shelfrelay text map.
//!
//! ```text
//! type octile
//! height 63
//! width 161
//! map
//! @@@@@@@@...
//! @.........
//! ```
//! `.` and `G` are free floor, `@`, `O`, `T` and `W` are blocked. The League of Robot Runners adds
//! `E` (an emitter: where a delivery ends) and `S` (a service point: where a pick-up happens), both
//! free floor; MovingAI's own `S` (swamp) is free floor too.
//!
//! A MovingAI map has free cells and blocked cells only; a shelfrelay layout has rails, turntables,
//! shelves, destinations and parking places. The conversion ([`convert`]) keeps the map's aisles
//! and shelf blocks and decides the rest by these rules (docs/layouts.md, "MovingAI maps"):
//!
//! 1. **Orientation.** A robot picks from the vertical alley on a shelf's right, so aisles must run
//!    up-down. When more blocked cells face free cells above or below than left or right (the
//!    aisles run left-right, as in the MovingAI warehouse maps), the map is transposed (row `r`
//!    becomes column `r`).
//! 2. **Shelves.** A blocked cell whose right neighbour is free becomes a stocked shelf; when the
//!    map has service points (`S`), only a blocked cell with a service point on its right does.
//!    Blocked cells joined to the map's edge (its outer wall) and every other blocked cell are
//!    walls.
//! 3. **Destinations.** The emitters (`E`) when the map has some, else `right`: one destination
//!    right of the rightmost alley in every row that reaches it.
//! 4. **Rails.** An alley column (one that serves a shelf or destination, or a one-cell-wide aisle
//!    between blocked cells) is a vertical rail `|` wherever it is free; every other free cell with
//!    free floor beside it is a horizontal rail `-`; where both meet, a turntable `+`. Open areas
//!    so become straight rows crossed by the alleys, not fields of turntables.
//! 5. **Clean-up.** Dead-end stubs that serve nothing are removed, and only the largest connected
//!    track network is kept (shelves and destinations cut off with the rest become walls).
//! 6. **Parking.** `bottom`: the track cells of the lowest row that has tracks, from the left.
//!
//! The grid gets a one-cell wall border, so coordinates of the result are those of the (oriented)
//! map plus one.

use crate::error::{Error, Result};

/// Whether `text` is a MovingAI map: its first non-blank line is `type octile` (any case).
pub fn is_movingai(text: &str) -> bool {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    super::text::lines(text)
        .map(str::trim)
        .find(|l| !l.is_empty())
        .is_some_and(|l| {
            let mut words = l.split_whitespace();
            words.next().is_some_and(|w| w.eq_ignore_ascii_case("type"))
                && words
                    .next()
                    .is_some_and(|w| w.eq_ignore_ascii_case("octile"))
                && words.next().is_none()
        })
}

mod options;
mod read;
#[cfg(test)]
mod tests;

pub use options::{Destinations, ImportOptions, Orientation, Side};

/// What a conversion kept, for the summary the command line prints.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ImportReport {
    pub transposed: bool,
    pub blocked: usize,
    pub shelves: usize,
    pub destinations: usize,
    pub parking: usize,
    pub tracks: usize,
    pub turntables: usize,
    /// Free cells of the map that became no track (stubs, cut-off areas, emitters turned into
    /// destinations).
    pub free_dropped: usize,
}

/// Cell kinds during the conversion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum K {
    Wall,
    Free,
    Shelf,
    Dest,
    H,
    V,
    Turn,
}

struct Grid {
    w: usize,
    h: usize,
    k: Vec<K>,
}

impl Grid {
    fn at(&self, x: i64, y: i64) -> K {
        if x < 0 || y < 0 || x >= self.w as i64 || y >= self.h as i64 {
            K::Wall
        } else {
            self.k[y as usize * self.w + x as usize]
        }
    }
    fn track(k: K) -> bool {
        matches!(k, K::H | K::V | K::Turn)
    }
    /// Whether the track at (x, y) connects to its neighbour by (dx, dy), as `Layout::connects`.
    fn joins(&self, x: i64, y: i64, dx: i64, dy: i64) -> bool {
        let fits = |k: K| match k {
            K::Turn => true,
            K::H => dy == 0,
            K::V => dx == 0,
            _ => false,
        };
        fits(self.at(x, y)) && fits(self.at(x + dx, y + dy))
    }
    fn links(&self, x: i64, y: i64) -> (usize, usize) {
        let v = [(0, -1), (0, 1)]
            .iter()
            .filter(|(dx, dy)| self.joins(x, y, *dx, *dy))
            .count();
        let h = [(-1, 0), (1, 0)]
            .iter()
            .filter(|(dx, dy)| self.joins(x, y, *dx, *dy))
            .count();
        (v, h)
    }
    fn vertical_ok(&self, x: i64, y: i64) -> bool {
        matches!(self.at(x, y), K::V | K::Turn)
    }
}

/// Converts a MovingAI map into shelfrelay map text (with `#` comment lines saying what was
/// done), by the rules of the module documentation.
///
/// Errors: [`Error::Parse`] naming line and column for a malformed header, a row of the wrong
/// length or an unknown character; [`Error::Layout`] when nothing usable is left (no shelf, no
/// destination, no parking place), saying which rule removed it and which option to change.
pub fn convert(source: &str, text: &str, opts: &ImportOptions) -> Result<(String, ImportReport)> {
    let (mw, mh, rows, emitters_any, service_any) = read::read(source, text)?;
    let perr = |m: String| Error::layout(format!("converting the MovingAI map: {m}"), None);
    let mut rep = ImportReport::default();
    // Rule 1: orientation. `cell(x, y)` of the oriented map.
    let raw = |x: usize, y: usize| rows[y][x];
    let blocked = |c: u8| matches!(c, b'@' | b'O' | b'T' | b'W');
    let (mut fv, mut fh) = (0usize, 0usize);
    for y in 0..mh {
        for x in 0..mw {
            if blocked(raw(x, y)) {
                let free = |x: i64, y: i64| {
                    x >= 0
                        && y >= 0
                        && (x as usize) < mw
                        && (y as usize) < mh
                        && !blocked(raw(x as usize, y as usize))
                };
                let (xi, yi) = (x as i64, y as i64);
                fv += usize::from(free(xi, yi - 1) || free(xi, yi + 1));
                fh += usize::from(free(xi - 1, yi) || free(xi + 1, yi));
            }
        }
    }
    rep.transposed = match opts.orientation {
        Orientation::Auto => fv > fh,
        Orientation::Keep => false,
        Orientation::Transpose => true,
    };
    let (ow, oh) = if rep.transposed { (mh, mw) } else { (mw, mh) };
    // The oriented map with a one-cell wall border.
    let (w, h) = (ow + 2, oh + 2);
    let mut src = vec![b'@'; w * h];
    for y in 0..oh {
        for x in 0..ow {
            let c = if rep.transposed { raw(y, x) } else { raw(x, y) };
            src[(y + 1) * w + x + 1] = c;
        }
    }
    let s = |x: usize, y: usize| src[y * w + x];
    let mut g = Grid {
        w,
        h,
        k: src
            .iter()
            .map(|&c| if blocked(c) { K::Wall } else { K::Free })
            .collect(),
    };
    rep.blocked = src.iter().filter(|&&c| blocked(c)).count() - (2 * w + 2 * h - 4);
    // Rule 2: shelves. The blocked cells joined to the map's edge are its outer wall, never
    // shelves.
    let mut outer = vec![false; w * h];
    let mut stack: Vec<usize> = (0..w * h).filter(|&i| i % w == 0 || i < w).collect();
    for &i in &stack {
        outer[i] = true;
    }
    while let Some(i) = stack.pop() {
        let (x, y) = (i % w, i / w);
        let near = [
            (x.wrapping_sub(1), y),
            (x + 1, y),
            (x, y.wrapping_sub(1)),
            (x, y + 1),
        ];
        for (a, b) in near {
            if a < w && b < h && !outer[b * w + a] && blocked(s(a, b)) {
                outer[b * w + a] = true;
                stack.push(b * w + a);
            }
        }
    }
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let right = s(x + 1, y);
            let faces = if service_any {
                right == b'S'
            } else {
                !blocked(right)
            };
            if blocked(s(x, y)) && !outer[y * w + x] && faces {
                g.k[y * w + x] = K::Shelf;
            }
        }
    }
    // Rule 3: destinations.
    let dest = opts.destinations.unwrap_or(if emitters_any {
        Destinations::Emitters
    } else {
        Destinations::Right(None)
    });
    match dest {
        Destinations::Emitters => {
            if !emitters_any {
                return Err(perr("the map has no emitter cells 'E' for --destinations emitters; use --destinations right".into()));
            }
            for (k, &c) in g.k.iter_mut().zip(&src) {
                if c == b'E' {
                    *k = K::Dest;
                }
            }
        }
        Destinations::Right(n) => {
            let rightmost = |y: usize| (1..w - 1).rev().find(|&x| g.k[y * w + x] == K::Free);
            let xmax = (1..h - 1).filter_map(rightmost).max();
            let Some(xmax) = xmax else {
                return Err(perr("the map has no free cell".into()));
            };
            let rows: Vec<usize> = (1..h - 1).filter(|&y| rightmost(y) == Some(xmax)).collect();
            for y in spread(&rows, n) {
                g.k[y * w + xmax + 1] = K::Dest;
            }
        }
    }
    // Rule 4: rails.
    let free = |g: &Grid, x: i64, y: i64| g.at(x, y) == K::Free;
    let handling =
        |g: &Grid, x: i64, y: i64| g.at(x - 1, y) == K::Shelf || g.at(x + 1, y) == K::Dest;
    let mut alley = vec![false; w];
    for (x, a) in alley.iter_mut().enumerate().skip(1).take(w - 2) {
        let xi = x as i64;
        *a = (1..h as i64 - 1).any(|y| {
            free(&g, xi, y)
                && (handling(&g, xi, y)
                    || (!free(&g, xi - 1, y)
                        && !free(&g, xi + 1, y)
                        && (free(&g, xi, y - 1) || free(&g, xi, y + 1))))
        });
    }
    let before = g.k.clone();
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            if before[y * w + x] != K::Free {
                continue;
            }
            let (xi, yi) = (x as i64, y as i64);
            let was = |dx: i64, dy: i64| {
                let (a, b) = (xi + dx, yi + dy);
                before[b as usize * w + a as usize] == K::Free
            };
            let v = (alley[x] && (was(0, -1) || was(0, 1))) || handling(&g, xi, yi);
            let hz = was(-1, 0) || was(1, 0);
            g.k[y * w + x] = match (v, hz) {
                (true, true) => K::Turn,
                (true, false) => K::V,
                (false, true) => K::H,
                (false, false) => K::Wall,
            };
        }
    }
    // Rule 5: clean-up, to a fixed point.
    loop {
        let mut changed = false;
        for y in 1..h - 1 {
            for x in 1..w - 1 {
                let (xi, yi) = (x as i64, y as i64);
                let i = y * w + x;
                let k = g.k[i];
                if !Grid::track(k) {
                    continue;
                }
                let (v, hz) = g.links(xi, yi);
                let serves = handling(&g, xi, yi);
                // A turntable stays only where rails of both axes meet it; with links along one
                // axis it is a plain rail of that axis.
                let new = match k {
                    K::Turn if v >= 1 && hz >= 1 => k,
                    K::Turn if v >= 1 => K::V,
                    K::Turn if hz >= 1 && !serves => K::H,
                    K::Turn if hz >= 1 => K::Turn,
                    K::Turn => K::Wall,
                    _ if v + hz == 0 => K::Wall,
                    // A dead-end stub that serves nothing.
                    _ if v + hz == 1 && !serves => K::Wall,
                    _ => k,
                };
                // A turntable with one link that serves a shelf cannot stay (it needs two): the
                // shelf goes (below) and the cell becomes a plain rail along its link.
                let new = if new == K::Turn && v + hz < 2 {
                    if v == 1 {
                        K::V
                    } else {
                        K::H
                    }
                } else {
                    new
                };
                if new != k {
                    g.k[i] = new;
                    changed = true;
                }
            }
        }
        // Shelves and destinations with no vertical rail to be handled from.
        for y in 1..h - 1 {
            for x in 1..w - 1 {
                let (xi, yi) = (x as i64, y as i64);
                let i = y * w + x;
                let lost = match g.k[i] {
                    K::Shelf => !g.vertical_ok(xi + 1, yi),
                    K::Dest => !g.vertical_ok(xi - 1, yi),
                    _ => false,
                };
                if lost {
                    g.k[i] = K::Wall;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    // The largest connected track network; the rest become walls.
    let mut comp = vec![usize::MAX; w * h];
    let mut sizes = Vec::new();
    for start in 0..w * h {
        if !Grid::track(g.k[start]) || comp[start] != usize::MAX {
            continue;
        }
        let id = sizes.len();
        let mut n = 0;
        let mut stack = vec![start];
        comp[start] = id;
        while let Some(i) = stack.pop() {
            n += 1;
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for (dx, dy) in [(0, -1), (1, 0), (0, 1), (-1, 0)] {
                if g.joins(x, y, dx, dy) {
                    let j = (y + dy) as usize * w + (x + dx) as usize;
                    if comp[j] == usize::MAX {
                        comp[j] = id;
                        stack.push(j);
                    }
                }
            }
        }
        sizes.push(n);
    }
    let Some(best) = (0..sizes.len()).max_by_key(|&i| (sizes[i], std::cmp::Reverse(i))) else {
        return Err(perr("no free cell can carry a rail: every free cell is a single cell with no free neighbour".into()));
    };
    for (k, &c) in g.k.iter_mut().zip(&comp) {
        if Grid::track(*k) && c != best {
            *k = K::Wall;
        }
    }
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            let (xi, yi) = (x as i64, y as i64);
            let i = y * w + x;
            let keep = match g.k[i] {
                K::Shelf => g.vertical_ok(xi + 1, yi),
                K::Dest => g.vertical_ok(xi - 1, yi),
                _ => true,
            };
            if !keep {
                g.k[i] = K::Wall;
            }
        }
    }
    rep.shelves = g.k.iter().filter(|&&k| k == K::Shelf).count();
    rep.destinations = g.k.iter().filter(|&&k| k == K::Dest).count();
    rep.tracks = g.k.iter().filter(|&&k| Grid::track(k)).count();
    rep.turntables = g.k.iter().filter(|&&k| k == K::Turn).count();
    let free_in = src.iter().filter(|&&c| !blocked(c)).count();
    rep.free_dropped = free_in - rep.tracks;
    if rep.shelves == 0 {
        let why = if service_any {
            "no blocked cell has a service point 'S' on its right"
        } else {
            "no blocked cell has a free cell on its right"
        };
        return Err(perr(format!("no shelf is left: {why} after orientation (cargo is picked from the alley on a shelf's right); try --orientation keep or transpose")));
    }
    if rep.destinations == 0 {
        return Err(perr("no destination is left: a destination needs a vertical rail on its left; try --destinations right".into()));
    }
    // Rule 6: parking.
    let (side, n) = opts.parking;
    let lines: Vec<Vec<usize>> = match side {
        Side::Bottom | Side::Top => {
            let mut ys: Vec<usize> = (0..h).collect();
            if side == Side::Bottom {
                ys.reverse();
            }
            ys.into_iter()
                .map(|y| (0..w).map(|x| y * w + x).collect())
                .collect()
        }
        Side::Left | Side::Right => {
            let mut xs: Vec<usize> = (0..w).collect();
            if side == Side::Right {
                xs.reverse();
            }
            xs.into_iter()
                .map(|x| (0..h).rev().map(|y| y * w + x).collect())
                .collect()
        }
    };
    let line = lines
        .into_iter()
        .map(|l| {
            l.into_iter()
                .filter(|&i| Grid::track(g.k[i]))
                .collect::<Vec<_>>()
        })
        .find(|l| !l.is_empty())
        .unwrap_or_default();
    let parking: Vec<usize> = line.into_iter().take(n.unwrap_or(usize::MAX)).collect();
    rep.parking = parking.len();
    // The text map.
    let mut out = String::new();
    out.push_str(&format!(
        "# converted from the MovingAI map {source} ({mw} x {mh}){}\n",
        if rep.transposed { ", transposed" } else { "" }
    ));
    out.push_str(&format!(
        "# {} shelves of {} blocked cells, {} destinations, {} parking places, {} tracks ({} turntables)\n",
        rep.shelves, rep.blocked, rep.destinations, rep.parking, rep.tracks, rep.turntables
    ));
    let mut chars: Vec<char> =
        g.k.iter()
            .map(|k| match k {
                K::Wall | K::Free => '.',
                K::Shelf => 'S',
                K::Dest => 'D',
                K::H => '-',
                K::V => '|',
                K::Turn => '+',
            })
            .collect();
    for &i in &parking {
        chars[i] = 'P';
    }
    for row in chars.chunks(w) {
        out.extend(row);
        out.push('\n');
    }
    Ok((out, rep))
}

/// At most `n` of `items`, spread evenly (all when `n` is `None` or not smaller).
fn spread(items: &[usize], n: Option<usize>) -> Vec<usize> {
    match n {
        Some(n) if n < items.len() => (0..n)
            .map(|i| items[(2 * i + 1) * items.len() / (2 * n)])
            .collect(),
        _ => items.to_vec(),
    }
}

/// The description of a layout converted with the default choices, from what the conversion
/// kept (the layout itself is parsed by [`super::map::parse_map`], which calls the conversion).
pub fn describe(r: &ImportReport) -> String {
    format!(
        "MovingAI map converted{}: {} shelves of {} blocked cells, {} destinations, {} parking places",
        if r.transposed { " (transposed)" } else { "" },
        r.shelves,
        r.blocked,
        r.destinations,
        r.parking
    )
}
