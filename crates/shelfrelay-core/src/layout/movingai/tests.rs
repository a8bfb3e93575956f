//! Unit tests of the MovingAI conversion.
use super::*;

const TINY: &str = "type octile\nheight 7\nwidth 9\nmap\n.........\n.@@@.@@@.\n.........\n.@@@.@@@.\n.........\n.........\n.........\n";

#[test]
fn recognises_the_header() {
    assert!(is_movingai("type octile\nheight 1\n"));
    assert!(is_movingai("\u{feff}\n  TYPE   Octile \n"));
    assert!(!is_movingai("+-+D\n"));
    assert!(!is_movingai("type octile map\n"));
}

#[test]
fn transposes_left_right_aisles_and_loads() {
    let (map, rep) = convert("tiny.map", TINY, &ImportOptions::default()).unwrap();
    assert!(rep.transposed, "{map}");
    assert_eq!(rep.shelves, 12, "{map}");
    let l = crate::layout::map::parse_map("tiny", "tiny.map", TINY).unwrap();
    assert_eq!(l.shelves().len(), 12);
    assert!(!l.destinations().is_empty());
    assert!(!l.parking().is_empty());
}

#[test]
fn bad_input_is_named() {
    let e = convert(
        "m.map",
        "type octile\nheight 2\nwidth 3\nmap\n...\n.x.\n",
        &ImportOptions::default(),
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .starts_with("m.map:6:2: unknown MovingAI map character 'x'"),
        "{e}"
    );
    let e = convert(
        "m.map",
        "type octile\nheight 2\nwidth 3\nmap\n...\n",
        &ImportOptions::default(),
    )
    .unwrap_err();
    assert!(
        e.to_string()
            .contains("the map has 1 rows, the header says height 2"),
        "{e}"
    );
    let e = convert(
        "m.map",
        "type octile\nwidth 3\nmap\n...\n",
        &ImportOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("needs 'height H'"), "{e}");
    let e = convert(
        "m.map",
        "type octile\nheight 2\nwidth 3\nmap\n...\n...\n",
        &ImportOptions::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("no shelf is left"), "{e}");
    let e = ImportOptions::parse(None, Some("left"), None).unwrap_err();
    assert!(e.to_string().contains("allowed: emitters, right"), "{e}");
}

#[test]
fn options_parse() {
    let o = ImportOptions::parse(Some("keep"), Some("right:4"), Some("left:3")).unwrap();
    assert_eq!(o.orientation, Orientation::Keep);
    assert_eq!(o.destinations, Some(Destinations::Right(Some(4))));
    assert_eq!(o.parking, (Side::Left, Some(3)));
}
