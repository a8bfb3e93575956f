//! The benchmark of issue 10's H1 and H2: parsing time grows linearly with the input. Prints, for
//! leading blank lines and for parking places, the time of parsing one input 16 times as large as
//! another against parsing the small one 16 times (linear: a ratio of about 1; the quadratic
//! parsers of before: about 16), and exits with 1 when a ratio reaches 4:
//!
//! ```text
//! cargo run --release -p shelfrelay-core --example parse_time
//! ```
//!
//! It was a test until the suite ran on loaded machines: a ratio of timings still depends on the
//! machine (5.9 once, with pytest beside it), and no test may. `tests/parse_large.rs` checks what
//! such inputs parse to.

use shelfrelay_core::layout::map;

/// Parsing one input 16 times as large as another must take about as long as parsing the small
/// one 16 times: the two workloads last about as long, so load on the machine slows both alike.
/// A quadratic parser (`rows.remove(0)` per leading blank line, `parking.contains` per parking
/// place) takes about 16 times as long for the large one.
fn main() {
    const SMALL: usize = 2_000;
    const TIMES: usize = 16;
    let blank_lines = |n: usize| format!("{}+-+D\n|S|.\nP-+.\n", "\n".repeat(n));
    let parking_row = |n: usize| {
        format!(
            "+{}+.\n|{}|D\n{}.\n",
            "-".repeat(n - 2),
            ".".repeat(n - 2),
            "P".repeat(n)
        )
    };
    let kinds: [(&str, &dyn Fn(usize) -> String); 2] = [
        ("leading blank lines", &blank_lines),
        ("parking places", &parking_row),
    ];
    let time = |f: &dyn Fn()| {
        let start = std::time::Instant::now();
        f();
        start.elapsed().as_secs_f64()
    };
    for (what, make) in kinds {
        let parse = |text: &str| {
            let l = map::parse_map("m", "<test>", text).unwrap();
            assert!(l.to_map().len() >= 12);
        };
        let (small, large) = (make(SMALL), make(SMALL * TIMES));
        let many_small = || (0..TIMES).for_each(|_| parse(&small));
        let one_large = || parse(&large);
        // The fastest of five of each, taken in turn: the timings least disturbed.
        let (mut t_small, mut t_large) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..5 {
            t_small = t_small.min(time(&many_small));
            t_large = t_large.min(time(&one_large));
        }
        let ratio = t_large / t_small;
        eprintln!(
            "{what}: {SMALL} x {TIMES} -> {t_small:.5} s, {} once -> {t_large:.5} s, ratio {ratio:.2}",
            SMALL * TIMES
        );
        if ratio >= 4.0 {
            eprintln!(
                "{what}: parsing {TIMES} times the input took {ratio:.1} times as long as parsing \
                 the small input {TIMES} times; linear parsing: about 1 (run it again on an idle \
                 machine before you believe it)"
            );
            std::process::exit(1);
        }
    }
}
