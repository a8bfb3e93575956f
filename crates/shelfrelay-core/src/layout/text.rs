//! The line splitting every layout text form shares (the text map, MovingAI maps): LF, CRLF or a
//! lone CR. Uses nothing.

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
