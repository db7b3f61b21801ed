//! A cost estimate before long work: accepted input can ask for days (`sweep --points 100000`,
//! `bounce --bounces 10000000`, a scene of `duration = 1e5` at `world_step = 1e-6`). Above
//! [`REFUSE_ABOVE`] the command line refuses it unless `--yes` is given; above [`TELL_ABOVE`] it
//! prints the estimate on stderr. The rates are this project's measured costs on a 2-core
//! machine (README: "Whole runs at scale", "Speed and accuracy"), rounded up: an estimate, good
//! to a factor of a few.

use crate::scene::{Fidelity, Scene};
use leidenfrost_model::chain::{Stepper, auto_dt};

/// Estimated wall time above which a command needs `--yes` [s].
pub const REFUSE_ABOVE: f64 = 3600.0;

/// Estimated wall time above which the estimate is printed [s].
pub const TELL_ABOVE: f64 = 60.0;

/// Wall time of one live chain impact at the default numerics, on one core [s].
pub const CHAIN_IMPACT_SECONDS: f64 = 0.01;

/// Wall time of one sphere through one world step at map detail (rapier included) [s].
const SPHERE_STEP_SECONDS: f64 = 0.6e-6;

/// Impacts per sphere per simulated second on a hot plate at the steady height [1/s].
const IMPACTS_PER_SPHERE_SECOND: f64 = 16.0;

/// `n` impacts of the chain model run in parallel on the machine's cores [s].
pub fn impacts(n: usize) -> f64 {
    n as f64 * CHAIN_IMPACT_SECONDS / cores()
}

/// A run of `scene` at `fidelity` for `duration` [s].
pub fn run(scene: &Scene, fidelity: Fidelity, duration: f64) -> f64 {
    let spheres = scene.sphere_count() as f64;
    let steps = duration / scene.world_step;
    let world = steps * spheres * SPHERE_STEP_SECONDS;
    let impacts = spheres * duration * IMPACTS_PER_SPHERE_SECOND;
    let live = match fidelity {
        Fidelity::Chain => impacts,
        Fidelity::Auto => impacts * scene.output.trace_spheres.len() as f64 / spheres.max(1.0),
        Fidelity::Map | Fidelity::Restitution => 0.0,
    };
    world + live * chain_impact(scene) / cores()
}

/// One live impact of `scene`'s chain [s]: its steps (the contact and the flight to the end
/// test, about two Hertz contact times and a millisecond, at the step the chain will take: the
/// scene's `model.dt` or the automatic one of these parameters) times N masses at ~10 ns per
/// mass and step (measured: 8 ns).
pub fn chain_impact(scene: &Scene) -> f64 {
    let params = scene.model.chain_params(&scene.sphere, scene.gravity);
    let num = scene.model.numerics();
    let dt = num.dt.unwrap_or_else(|| auto_dt(&params, &num, 1.0));
    let duration = 2.0 * scene.sphere.hertz_contact_time(1.0) + 1e-3;
    let per_step = match num.stepper {
        Stepper::Implicit => 10e-9,
        Stepper::Explicit => 5e-9,
    };
    (duration / dt).min(1e15) * scene.model.n as f64 * per_step
}

fn cores() -> f64 {
    std::thread::available_parallelism().map_or(1, |n| n.get()) as f64
}

/// `seconds` in words: "40 s", "17 min", "3.5 h", "2.1 days".
pub fn human(seconds: f64) -> String {
    if seconds < 120.0 {
        format!("{seconds:.0} s")
    } else if seconds < 7200.0 {
        format!("{:.0} min", seconds / 60.0)
    } else if seconds < 2.0 * 86400.0 {
        format!("{:.1} h", seconds / 3600.0)
    } else {
        format!("{:.1} days", seconds / 86400.0)
    }
}
