//! One hot and one cold impact from 3.5 cm with the paper's parameters, through the library API.
//!
//! `cargo run --release --example single_impact [height_m]`

use leidenfrost::chain::{ImpactConfig, run_impact};

fn main() -> leidenfrost::Result<()> {
    let height: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("height in metres"))
        .unwrap_or(0.035);
    for hot in [false, true] {
        let r = run_impact(&ImpactConfig::new(height, hot))?.result;
        println!(
            "{}: rebound {:.4} m, energy change {:+.1} uJ, contact {:.2} ms, mean force {:.3} N, \
             max gap {:.0} um, gap frequency {:?} Hz, {} gap cycles, dt {:.2e} s, {:.3} s wall",
            if hot { "hot " } else { "cold" },
            r.rebound_height,
            r.energy_change * 1e6,
            r.contact_time * 1e3,
            r.mean_force,
            r.max_gap * 1e6,
            r.gap_frequency.map(|f| f.round()),
            r.gap_cycles,
            r.dt,
            r.wall_seconds
        );
    }
    Ok(())
}
