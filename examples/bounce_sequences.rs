//! The paper's three bounce experiments (Fig. 1d-f) through the library API.
//!
//! `cargo run --release --example bounce_sequences`

use leidenfrost::bounce::{BounceConfig, run_sequence};

fn main() -> leidenfrost::Result<()> {
    for (label, h, hot) in [
        ("cold from 6 cm", 0.06, false),
        ("hot from 6 cm", 0.06, true),
        ("hot from 2 mm", 0.002, true),
    ] {
        let seq = run_sequence(&BounceConfig::new(h, hot))?;
        let heights: Vec<String> = seq
            .bounces
            .iter()
            .map(|b| format!("{:.2}", b.rebound_height * 100.0))
            .collect();
        println!(
            "{label}: {} bounces, steady height {:?} m, came to rest {}, {:.2} s wall\n  rebound heights [cm]: {}",
            seq.bounces.len(),
            seq.steady_height,
            seq.came_to_rest,
            seq.wall_seconds,
            heights.join(" ")
        );
    }
    Ok(())
}
