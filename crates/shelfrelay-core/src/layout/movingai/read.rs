//! The MovingAI file form: header (`type octile`, `height`, `width`, `map`) and rows.

use crate::error::{Error, Result};
use crate::layout::text::MAX_CELLS;

/// Reads the header and rows: (width, height, rows, has emitters, has service points).
#[allow(clippy::type_complexity)]
pub(super) fn read(source: &str, text: &str) -> Result<(usize, usize, Vec<Vec<u8>>, bool, bool)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let err = |line: usize, column: usize, message: String| Error::Parse {
        file: source.to_string(),
        line,
        column,
        message,
    };
    let mut lines = crate::layout::text::lines(text)
        .enumerate()
        .map(|(i, l)| (i + 1, l));
    let (mut height, mut width) = (None, None);
    let mut map_line = None;
    for (no, line) in lines.by_ref() {
        let t = line.trim();
        if t.is_empty() || t.to_ascii_lowercase().starts_with("type") {
            continue;
        }
        let mut words = t.split_whitespace();
        let key = words.next().unwrap_or("").to_ascii_lowercase();
        match key.as_str() {
            "map" => {
                map_line = Some(no);
                break;
            }
            "height" | "width" => {
                let v = words.next().and_then(|v| v.parse::<usize>().ok()).filter(|&v| v > 0);
                let Some(v) = v else {
                    return Err(err(no, 1, format!("{key} needs a whole number above 0, as in '{key} 63'")));
                };
                if key == "height" { height = Some(v) } else { width = Some(v) }
            }
            _ => return Err(err(no, 1, format!("unknown MovingAI header line {t:?}; a MovingAI map starts with 'type octile', 'height H', 'width W', 'map'"))),
        }
    }
    let (Some(width), Some(height), Some(map_line)) = (width, height, map_line) else {
        return Err(err(
            1,
            1,
            "a MovingAI map needs 'height H', 'width W' and a 'map' line before its rows".into(),
        ));
    };
    if width.saturating_mul(height) > MAX_CELLS {
        return Err(err(
            map_line,
            1,
            format!(
                "the map is {width} x {height} cells, more than the limit of {MAX_CELLS} cells"
            ),
        ));
    }
    let mut rows = Vec::with_capacity(height);
    let (mut e, mut s) = (false, false);
    for (no, line) in lines {
        let line = line.trim_end();
        if rows.len() == height {
            if line.is_empty() {
                continue;
            }
            return Err(err(
                no,
                1,
                format!("more rows than the header's height {height}"),
            ));
        }
        if line.len() != width || !line.is_ascii() {
            return Err(err(
                no,
                1,
                format!(
                    "row {} has {} cells, the header says width {width}",
                    rows.len() + 1,
                    line.chars().count()
                ),
            ));
        }
        for (x, c) in line.bytes().enumerate() {
            match c {
                b'.' | b'G' | b'@' | b'O' | b'T' | b'W' => {}
                b'E' => e = true,
                b'S' => s = true,
                _ => return Err(err(no, x + 1, format!("unknown MovingAI map character {:?}; allowed: '.' 'G' free, '@' 'O' 'T' 'W' blocked, 'E' emitter, 'S' service point (free)", c as char))),
            }
        }
        rows.push(line.as_bytes().to_vec());
    }
    if rows.len() != height {
        return Err(err(
            map_line + rows.len() + 1,
            1,
            format!(
                "the map has {} rows, the header says height {height}",
                rows.len()
            ),
        ));
    }
    Ok((width, height, rows, e, s))
}
