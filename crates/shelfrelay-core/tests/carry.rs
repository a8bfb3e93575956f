//! A run made with what an earlier run left (`World::with_carry`) is the run made from scratch:
//! the same result, counters included, over a sequence of runs that changes strategy, fleet,
//! seed, parameters and layout (so a carry is reused, and refused, both ways).

use shelfrelay_core::config::Params;
use shelfrelay_core::layout::named;
use shelfrelay_core::world::{RunConfig, World};
use shelfrelay_core::{result_of, simulate};

fn config(
    layout: &str,
    one_way: bool,
    strategies: &[&str],
    seed: u64,
    params: Params,
) -> RunConfig {
    let layout = if one_way {
        named::get_with_flow(layout, Some("one-way")).unwrap()
    } else {
        named::get(layout).unwrap()
    };
    RunConfig {
        layout,
        strategies: strategies.iter().map(|s| s.to_string()).collect(),
        seed,
        params,
        trace: false,
        orders: Default::default(),
    }
}

#[test]
fn a_carried_run_is_the_run_from_scratch() {
    let mut slow = Params::default();
    slow.set("gt", "30").unwrap();
    let mut blocked = Params::default();
    blocked.set("replan_avoid", "blocked").unwrap();
    let d = Params::default();
    let mut runs = Vec::new();
    for seed in 1..=3 {
        for n in 1..=5 {
            runs.push(config("paper-1", false, &vec!["individual"; n], seed, d));
            runs.push(config("paper-1", false, &vec!["cooperative"; n], seed, d));
        }
    }
    runs.push(config(
        "paper-1",
        false,
        &["individual", "cooperative", "adaptive"],
        4,
        slow,
    ));
    runs.push(config("paper-1", false, &["relay"; 3], 5, slow));
    runs.push(config("paper-2", false, &["individual"; 4], 1, d));
    runs.push(config("paper-1", false, &["individual"; 4], 1, d));
    runs.push(config("paper-2", false, &["cooperative"; 5], 2, d));
    runs.push(config("large-20x20", true, &["individual"; 20], 1, d));
    runs.push(config("large-20x20", true, &["cooperative"; 20], 2, d));
    runs.push(config("large-20x20", true, &["individual"; 10], 3, blocked));
    runs.push(config(
        "large-20x20",
        false,
        &["individual"; 10],
        3,
        blocked,
    ));
    let mut carry = None;
    let mut reused = 0;
    for (k, cfg) in runs.iter().enumerate() {
        let mut w0 = World::new(cfg).unwrap();
        w0.run();
        let fresh = serde_json::to_string(&result_of(&w0, cfg)).unwrap();
        assert_eq!(
            fresh,
            serde_json::to_string(&simulate(cfg).unwrap()).unwrap()
        );
        let mut w = World::with_carry(cfg, carry.take()).unwrap();
        w.run();
        let carried = serde_json::to_string(&result_of(&w, cfg)).unwrap();
        let what = format!(
            "run {k}: {} {:?} seed {}",
            cfg.layout.name, cfg.strategies, cfg.seed
        );
        assert_eq!(carried, fresh, "{what}");
        // The earlier runs' paths answer some of this run's questions.
        assert!(w.path_cache_hits() >= w0.path_cache_hits(), "{what}");
        reused += usize::from(w.path_cache_hits() > w0.path_cache_hits());
        carry = Some(w.into_carry());
    }
    // Every run reuses the carry but the 8 whose layout or parameters differ from the run
    // before (the first, and each switch).
    assert_eq!(reused, runs.len() - 8, "runs that reused a carry");
}
