use leidenfrost::chain::{ImpactConfig, Stepper, run_impact};
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let h: f64 = a[1].parse().unwrap();
    let hot = a[2] == "hot";
    let mut c = ImpactConfig::new(h, hot);
    c.stepper = if a[3] == "explicit" {
        Stepper::Explicit
    } else {
        Stepper::Implicit
    };
    if a.len() > 4 && a[4] != "auto" {
        c.dt = Some(a[4].parse().unwrap());
    }
    if a.len() > 5 {
        c.params.masses = a[5].parse().unwrap();
    }
    if a.len() > 6 {
        c.params.build_rate = a[6].parse().unwrap();
    }
    if a.len() > 7 {
        c.params.escape_time = a[7].parse().unwrap();
    }
    match run_impact(&c) {
        Ok(r) => {
            let r = r.result;
            println!(
                "{} rebound {:.6} dE {:+.2}uJ tc {:.3}ms F {:.4} pk {:.3} max_gap {:.1}um f {:?} cycles {} traps {} dt {:.2e} steps {} wall {:.3} rested {} dur {:.2}ms",
                a[2],
                r.rebound_height,
                r.energy_change * 1e6,
                r.contact_time * 1e3,
                r.mean_force,
                r.peak_force,
                r.max_gap * 1e6,
                r.gap_frequency.map(|f| f.round()),
                r.gap_cycles,
                r.trap_openings,
                r.dt,
                r.steps,
                r.wall_seconds,
                r.rested,
                r.duration * 1e3
            );
        }
        Err(e) => println!("error: {e}"),
    }
}
