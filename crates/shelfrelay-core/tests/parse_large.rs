//! Large inputs of the shapes that were parsed in quadratic time (issue 10, H1 and H2) parse to
//! the right map: 32,000 leading blank lines, and a row of 32,000 parking places. How long they
//! take is the benchmark `examples/parse_time.rs` (no test here depends on the machine's speed).

use shelfrelay_core::layout::map;

#[test]
fn many_leading_blank_lines_are_skipped() {
    let text = format!("{}+-+D\n|S|.\nP-+.\n", "\n".repeat(32_000));
    let l = map::parse_map("m", "<test>", &text).unwrap();
    assert_eq!((l.width(), l.height()), (4, 3));
    assert_eq!(l.to_map(), "+-+D\n|S|.\nP-+.\n");
}

#[test]
fn a_row_of_many_parking_places_is_read_whole() {
    let n = 32_000;
    let text = format!(
        "+{}+.\n|{}|D\n{}.\n",
        "-".repeat(n - 2),
        ".".repeat(n - 2),
        "P".repeat(n)
    );
    let l = map::parse_map("m", "<test>", &text).unwrap();
    assert_eq!(l.parking().len(), n);
    assert_eq!(l.to_map(), text);
}
