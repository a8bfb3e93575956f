//! The readings of the paper added as parameters in fidelity rounds 3 and 4: `withdrawal`,
//! `withdraw_away`, `return_to` and `eu_count` (docs/model.md quotes the text behind each). Their
//! defaults keep the model's behaviour; these tests pin what each alternative does.

use shelfrelay_core::{
    config::Params,
    layout::named,
    simulate,
    world::{RunConfig, World},
};

fn config(layout: &str, strategy: &str, robots: usize, seed: u64, params: Params) -> RunConfig {
    RunConfig {
        layout: named::get(layout).unwrap(),
        strategies: vec![strategy.to_string(); robots],
        seed,
        params,
        trace: false,
        orders: Default::default(),
    }
}

fn with(pairs: &[(&str, &str)]) -> Params {
    let mut p = Params::default();
    for (k, v) in pairs {
        p.set(k, v).unwrap();
    }
    p
}

#[test]
fn the_new_readings_are_words_with_clear_errors() {
    let d = Params::default();
    assert_eq!(d.get("withdrawal").as_deref(), Some("conflict"));
    assert_eq!(d.get("return_to").as_deref(), Some("first"));
    assert_eq!(d.get("eu_count").as_deref(), Some("tr"));
    let p = with(&[
        ("withdrawal", "deadlock"),
        ("return_to", "own"),
        ("eu_count", "steps"),
    ]);
    assert_eq!(p.get("withdrawal").as_deref(), Some("deadlock"));
    assert_eq!(p.get("return_to").as_deref(), Some("own"));
    assert_eq!(p.get("eu_count").as_deref(), Some("steps"));
    let err = Params::default()
        .set("withdrawal", "both")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("withdrawal") && err.contains("conflict, deadlock"),
        "{err}"
    );
    let err = Params::default()
        .set("return_to", "home")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("return_to") && err.contains("first, own"),
        "{err}"
    );
}

#[test]
fn eu_as_a_share_of_steps_is_the_busy_steps_without_cargo() {
    let cfg = config(
        "paper-2",
        "cooperative",
        3,
        4,
        with(&[("eu_count", "steps")]),
    );
    let r = simulate(&cfg).unwrap();
    let busy: u64 = r.robot_stats.iter().map(|s| s.busy_steps).sum();
    let empty: u64 = r.robot_stats.iter().map(|s| s.busy_empty).sum();
    assert!(r.finished && busy > 0);
    assert!((r.metrics.eu - 100.0 * empty as f64 / busy as f64).abs() < 1e-9);
    // Only %EU changes: the run and TR are the default's.
    let d = simulate(&config("paper-2", "cooperative", 3, 4, Params::default())).unwrap();
    assert_eq!(
        (d.metrics.t_total, d.metrics.tr_total),
        (r.metrics.t_total, r.metrics.tr_total)
    );
    assert!((d.metrics.eu - r.metrics.eu).abs() > 0.1);
}

#[test]
fn with_return_to_own_every_robot_ends_on_its_own_parking_place() {
    for (layout, strategy, seed) in [("paper-1", "individual", 3), ("paper-2", "cooperative", 5)] {
        let cfg = config(layout, strategy, 4, seed, with(&[("return_to", "own")]));
        let mut w = World::new(&cfg).unwrap();
        w.run();
        assert!(w.is_done(), "{layout} {strategy} seed {seed} finished");
        let places = w.env.layout.parking().to_vec();
        for (i, r) in w.robots.iter().enumerate() {
            assert_eq!(
                w.env.graph.cell_of(r.node),
                places[i],
                "{layout}: robot {i}"
            );
        }
        // `first` fills the places from the left, whoever comes first: some robot of these runs
        // ends on another's place.
        let first = with(&[("return_to", "first")]);
        let mut d = World::new(&config(layout, strategy, 4, seed, first)).unwrap();
        d.run();
        let swapped = d
            .robots
            .iter()
            .enumerate()
            .any(|(i, r)| d.env.graph.cell_of(r.node) != places[i]);
        assert!(swapped, "{layout}: `first` parks robots in arrival order");
    }
}

#[test]
fn the_texts_withdrawal_answers_deadlocks_not_the_count_of_replans() {
    for seed in 1..=3 {
        let p = |after: &str| with(&[("withdrawal", "deadlock"), ("withdraw_after", after)]);
        let r = simulate(&config("paper-2", "individual", 5, seed, p("0"))).unwrap();
        assert!(r.finished, "seed {seed}: {}", r.reason);
        // Five robots in paper-2 meet in deadlocks, and withdraw from them.
        assert!(
            r.metrics.deadlocks > 0 && r.metrics.withdrawals > 0,
            "seed {seed}"
        );
        // The trigger is a deadlock, not a number of replans: `withdraw_after` changes nothing.
        let other = simulate(&config("paper-2", "individual", 5, seed, p("5"))).unwrap();
        assert_eq!(r.metrics, other.metrics, "seed {seed}");
        // With the default reading it does.
        let d0 = simulate(&config(
            "paper-2",
            "individual",
            5,
            seed,
            with(&[("withdraw_after", "0")]),
        ))
        .unwrap();
        let d5 = simulate(&config(
            "paper-2",
            "individual",
            5,
            seed,
            with(&[("withdraw_after", "5")]),
        ))
        .unwrap();
        assert_ne!(d0.metrics, d5.metrics, "seed {seed}");
    }
}

#[test]
fn withdraw_away_destination_changes_where_a_withdrawal_goes_not_when() {
    let d = Params::default();
    assert_eq!(d.get("withdraw_away").as_deref(), Some("blocked"));
    let err = Params::default()
        .set("withdraw_away", "home")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("withdraw_away") && err.contains("blocked, destination"),
        "{err}"
    );
    let mut moved = 0;
    for seed in 1..=3 {
        let away = with(&[("withdraw_away", "destination")]);
        let r = simulate(&config("paper-2", "individual", 5, seed, away)).unwrap();
        assert!(r.finished, "seed {seed}: {}", r.reason);
        assert!(r.metrics.withdrawals > 0, "seed {seed}");
        let b = simulate(&config("paper-2", "individual", 5, seed, Params::default())).unwrap();
        moved += usize::from(r.metrics != b.metrics);
    }
    assert!(moved > 0, "the direction changes some run");
    // With one robot nothing is ever blocked: the same run.
    let one = |p: Params| {
        simulate(&config("paper-2", "cooperative", 1, 2, p))
            .unwrap()
            .metrics
    };
    assert_eq!(
        one(with(&[("withdraw_away", "destination")])),
        one(Params::default())
    );
}
