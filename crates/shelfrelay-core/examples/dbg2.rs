use shelfrelay_core::{config::Params, layout::named, simulate_traced, world::RunConfig};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let cfg = RunConfig { layout: named::get(&a[1]).unwrap(), strategies: vec![a[2].clone(); a[3].parse().unwrap()], seed: a[4].parse().unwrap(), params: Params::default(), trace: true };
    let (_r, tr) = simulate_traced(&cfg).unwrap();
    let v: serde_json::Value = serde_json::from_str(&tr).unwrap();
    let lo: u64 = a[5].parse().unwrap(); let hi: u64 = a[6].parse().unwrap();
    for e in v["events"].as_array().unwrap() { let t = e["t"].as_u64().unwrap(); if t>=lo && t<=hi { println!("{}", e); } }
}
