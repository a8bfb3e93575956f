use shelfrelay_core::{config::Params, layout::named, simulate, world::RunConfig};
fn main() {
    for name in ["paper-1", "paper-2"] {
        for s in ["individual", "cooperative"] {
            for n in 1..=5 {
                let cfg = RunConfig {
                    layout: named::get(name).unwrap(),
                    strategies: vec![s.into(); n],
                    seed: 1,
                    params: Params::default(),
                    trace: false,
                    orders: Default::default(),
                };
                let r = simulate(&cfg).unwrap();
                println!("{name} {s} {n}: fin={} T={:?} Tp={:?} TR={:.0} EU={:.1} waits={} repl={} wd={} ho={}", r.finished, r.metrics.t_total, r.metrics.t_parked, r.metrics.tr, r.metrics.eu, r.metrics.waits, r.metrics.replans, r.metrics.withdrawals, r.metrics.handovers);
            }
        }
    }
}
