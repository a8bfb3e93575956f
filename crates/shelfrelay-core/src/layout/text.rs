//! What every layout text form shares (the text map, MovingAI maps): the line splitting (LF, CRLF
//! or a lone CR) and the size limit. Uses nothing.

/// Largest number of cells a map may have (guards memory against a runaway file).
pub const MAX_CELLS: usize = 4_000_000;

/// The lines of `text`, each without its line end: LF, CRLF or a lone CR (as `str::lines`, which
/// knows only LF and CRLF). A line end at the very end does not start another line.
pub fn lines(text: &str) -> impl Iterator<Item = &str> {
    let mut rest = (!text.is_empty()).then_some(text);
    std::iter::from_fn(move || {
        let s = rest?;
        match s.find(['\r', '\n']) {
            Some(i) => {
                let end = if s[i..].starts_with("\r\n") {
                    i + 2
                } else {
                    i + 1
                };
                rest = (end < s.len()).then(|| &s[end..]);
                Some(&s[..i])
            }
            None => {
                rest = None;
                Some(s)
            }
        }
    })
}
