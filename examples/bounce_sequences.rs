//! The paper's three bounce experiments (Fig. 1d-f) through the library API, drawn together.
//!
//! `cargo run --release --example bounce_sequences [fig1def.png]`

use leidenfrost::bounce::{Experiment, run_sequence};
use leidenfrost::output::plot;

fn main() -> leidenfrost::Result<()> {
    let mut series = Vec::new();
    for experiment in Experiment::ALL {
        let cfg = experiment.config();
        let seq = run_sequence(&cfg)?;
        let label = experiment.label();
        println!(
            "{label}: {} bounces, steady height {:?} m, came to rest {}, {:.2} s wall",
            seq.bounces.len(),
            seq.steady_height,
            seq.came_to_rest,
            seq.wall_seconds,
        );
        let heights: Vec<f64> = std::iter::once(cfg.drop_height)
            .chain(seq.bounces.iter().map(|b| b.rebound_height))
            .collect();
        series.push((label, heights));
    }
    if let Some(path) = std::env::args().nth(1) {
        plot::bounce_heights(
            std::path::Path::new(&path),
            &series,
            "Fig. 1d-f: bounce height against bounce number",
        )?;
    }
    Ok(())
}
