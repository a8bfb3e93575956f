use shelfrelay_core::{config::Params, layout::named, simulate, world::RunConfig};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let cfg = RunConfig { layout: named::get(&a[1]).unwrap(), strategies: vec![a[2].clone(); a[3].parse().unwrap()], seed: a[4].parse().unwrap(), params: Params::default(), trace: false };
    let r = simulate(&cfg).unwrap();
    println!("T={:?} ", r.metrics.t_total);
    for s in &r.robot_stats { println!("{:?}", s); }
}
