use shelfrelay_core::{config::Params, layout::named, simulate, world::RunConfig};
fn main() {
    let t0 = std::time::Instant::now();
    let mut steps = 0u64;
    let mut rsteps = 0u64;
    for name in ["paper-1", "paper-2"] {
        let l = named::get(name).unwrap();
        for s in ["individual", "cooperative"] {
            for n in 1..=5 {
                for seed in 1..=10 {
                    let cfg = RunConfig {
                        layout: l.clone(),
                        strategies: vec![s.into(); n],
                        seed,
                        params: Params::default(),
                        trace: false,
                        orders: Default::default(),
                    };
                    let r = simulate(&cfg).unwrap();
                    steps += r.steps;
                    rsteps += r.steps * n as u64;
                }
            }
        }
    }
    let dt = t0.elapsed().as_secs_f64();
    println!(
        "grid {:.3}s steps {} robot-steps {} => {:.2} M robot-steps/s",
        dt,
        steps,
        rsteps,
        rsteps as f64 / dt / 1e6
    );
}
