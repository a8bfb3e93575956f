//! The order model of a run: where the cargo of the global orders list come from. Beyond the
//! paper (docs/model.md, "Orders over time"): the paper stocks every shelf at step 0 and ends when
//! all is delivered (`batch`, the default); a warehouse that never empties gets its cargo over time,
//! either as a Poisson stream (`poisson`: `order_rate` cargo per 1000 steps, each onto an empty
//! shelf, `initial_fill` of the shelves stocked at step 0) or replayed from an order file (CSV:
//! `step,shelf,destination`). A run with arriving orders ends at its `horizon`.
//!
//! This module holds the settings ([`OrderSpec`], set by flat names like the [`Params`]), the
//! order file's parser, and the arrival process ([`Arrivals`]) the world runs at the start of each
//! step, with the counters the lifelong metrics ([`OrderStats`]) are made of. Arrivals draw from
//! their own random stream (stream 1 of the run seed's ChaCha8), so the robots' waits (stream 0)
//! are those of a run with the same seed and the same arrivals.
//!
//! The files: `spec.rs` (the settings, [`set_param`]), `file.rs` (the order file),
//! `arrivals.rs` (the arrival process and its bookkeeping), `leads.rs` (lead times and arrival
//! steps in memory that does not grow with the run), `stats.rs` (the order statistics).
//! This file only re-exports them; the parameter list [`ORDER_PARAMS`] lives in `config`.

mod arrivals;
mod file;
mod leads;
mod spec;
mod stats;

pub use crate::config::{MAX_HORIZON, ORDER_PARAMS};
pub use arrivals::Arrivals;
pub use file::{parse_order_file, read_order_file, OrderFile, OrderLine};
pub use spec::{is_order_param, set_param, OrderModel, OrderSpec};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::Pos;

    #[test]
    fn an_order_file_parses_with_header_comments_and_both_destination_forms() {
        let f = parse_order_file(
            "o.csv",
            "step,shelf,destination\n# a comment\n\n5, 3:4, D2\n0,any,1\n",
        )
        .unwrap();
        assert_eq!(
            f.orders,
            vec![
                OrderLine {
                    line: 5,
                    step: 0,
                    shelf: None,
                    to: 0
                },
                OrderLine {
                    line: 4,
                    step: 5,
                    shelf: Some(Pos::new(3, 4)),
                    to: 1
                },
            ]
        );
    }

    #[test]
    fn bad_order_lines_name_their_line_and_the_fault() {
        for (text, needle) in [
            ("1,3:4\n", "o.csv:1: 2 fields"),
            ("1,3:4,D1\n-5,3:4,D1\n", "o.csv:2: step \"-5\""),
            ("1,three,D1\n", "o.csv:1: shelf \"three\""),
            ("1,3:4,D0\n", "o.csv:1: destination \"D0\""),
        ] {
            let e = parse_order_file("o.csv", text).unwrap_err().to_string();
            assert!(e.contains(needle), "{e:?} should contain {needle:?}");
        }
    }

    #[test]
    fn bad_order_parameters_are_refused_with_the_range() {
        let mut o = OrderSpec::default();
        let e = o.set("order_rate", "-1").unwrap_err().to_string();
        assert!(
            e.contains("order_rate: -1 is out of range; allowed: 0 to"),
            "{e}"
        );
        let e = o.set("horizon", "0").unwrap_err().to_string();
        assert!(
            e.contains("horizon: 0 is out of range; allowed: 1 to"),
            "{e}"
        );
        let e = o.set("initial_fill", "1.5").unwrap_err().to_string();
        assert!(e.contains("initial_fill"), "{e}");
        let e = o.set("inbound", "3:4;x").unwrap_err().to_string();
        assert!(e.contains("\"x\" is not a cell"), "{e}");
        let e = o
            .set("orders", "/nonexistent/orders.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot read /nonexistent/orders.csv"), "{e}");
    }
}
