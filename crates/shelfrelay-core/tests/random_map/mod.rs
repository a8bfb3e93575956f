//! Random plausible warehouse maps for the jam sweep (`examples/jams/main.rs`) and the fuzz test
//! (`tests/fuzz_layouts.rs`): a member of the paper's family drawn as text (1-5 tables of 1-7
//! places, alleys with a turntable at each corridor, a destination column on the right, parking on
//! the bottom corridor; sometimes a middle cross-corridor), then 0-4 random edits: a track cell
//! walled off, the top corridor removed (dead-end alleys), a turntable made a plain track, a cell
//! made a shelf, an empty shelf, a destination or a wall, a track made a parking place. At most
//! 12 x 9 cells. About half the maps drawn pass the layout checker.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A random plausible warehouse map (see the opening comment), as map text.
pub fn random_map(rng: &mut ChaCha8Rng) -> String {
    let tables = rng.random_range(1..=5usize);
    let places = rng.random_range(1..=7usize);
    let (w, h) = (2 * tables + 2, places + 2);
    let mut g = vec![vec!['.'; w]; h];
    let middle = (places >= 3 && rng.random_bool(0.25)).then(|| rng.random_range(2..h - 2));
    for (y, row) in g.iter_mut().enumerate() {
        let corridor = y == 0 || y == h - 1 || Some(y) == middle;
        for (x, c) in row.iter_mut().enumerate().take(w - 1) {
            *c = match (corridor, x % 2 == 0) {
                (true, true) => '+',
                (true, false) => '-',
                (false, true) => '|',
                (false, false) => {
                    if rng.random_bool(0.75) {
                        'S'
                    } else {
                        's'
                    }
                }
            };
        }
        if rng.random_bool(0.5) {
            row[w - 1] = 'D';
        }
    }
    if !g.iter().any(|r| r[w - 1] == 'D') {
        let y = rng.random_range(0..h);
        g[y][w - 1] = 'D';
    }
    // Parking: the left of the bottom corridor, now and then the top one.
    let k = rng.random_range(1..=w - 1);
    let row = if rng.random_bool(0.1) { 0 } else { h - 1 };
    for c in g[row].iter_mut().take(k) {
        *c = 'P';
    }
    for _ in 0..rng.random_range(0..=4) {
        let (x, y) = (rng.random_range(0..w), rng.random_range(0..h));
        match rng.random_range(0..8) {
            0 | 1 => g[y][x] = '.',
            2 => {
                if let Some(r) = g.first_mut() {
                    for c in r.iter_mut() {
                        if *c != 'P' {
                            *c = '.';
                        }
                    }
                }
            }
            3 => {
                if g[y][x] == '+' {
                    g[y][x] = if rng.random_bool(0.5) { '-' } else { '|' };
                }
            }
            4 => g[y][x] = 'S',
            5 => g[y][x] = 's',
            6 => g[y][x] = 'D',
            _ => {
                if "-|+".contains(g[y][x]) {
                    g[y][x] = 'P';
                }
            }
        }
    }
    let mut text = String::new();
    for r in g {
        text.extend(r);
        text.push('\n');
    }
    text
}

/// `text` (a map of [`random_map`]) with some plain tracks made one-way: each `|` and `-` cell,
/// with probability `p`, becomes `^`/`v` or `<`/`>` at random (issue 19's WR-1 fuzzes one-way maps
/// as two-way ones are). The checker refuses the drawings that cut a cell off.
#[allow(dead_code)] // the fuzz test's, not the jam sweep's
pub fn one_way(rng: &mut ChaCha8Rng, text: &str, p: f64) -> String {
    text.chars()
        .map(|c| match c {
            '|' if rng.random_bool(p) => ['^', 'v'][rng.random_range(0..2)],
            '-' if rng.random_bool(p) => ['<', '>'][rng.random_range(0..2)],
            c => c,
        })
        .collect()
}
