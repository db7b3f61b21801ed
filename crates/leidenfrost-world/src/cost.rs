//! A cost estimate before long work: accepted input can ask for days (`sweep --points 100000`,
//! `bounce --bounces 10000000`, a scene of `duration = 1e5` at `world_step = 1e-6`, response
//! maps of `map_points = 10000` at `map_masses = 64`). Above [`REFUSE_ABOVE`] the command line
//! refuses it unless `--yes` is given; above [`TELL_ABOVE`] it prints the estimate on stderr.
//!
//! One model for every command: a world step costs [`WORLD_STEP_SECONDS`] plus
//! [`SPHERE_STEP_SECONDS`] per sphere; a chain impact costs its steps times N masses
//! ([`impact`]); a run adds its live impacts and the response maps it must build ([`maps`]:
//! one impact per tabulated speed and mass, skipped when the cache holds the map). The rates
//! are this project's measured costs on a 2-core machine, rounded up; `tests/hostile/writes.rs`
//! checks the estimates against measured wall time on the bundled scenes (within a factor of
//! 4): an estimate, good to a factor of a few.

use crate::response::MapSpec;
use crate::scene::{Fidelity, Scene};
use leidenfrost_model::chain::{ChainParams, Numerics, Stepper, auto_dt};
use leidenfrost_model::material::impact_speed;
use std::path::Path;

/// Estimated wall time above which a command needs `--yes` [s].
pub const REFUSE_ABOVE: f64 = 3600.0;

/// Estimated wall time above which the estimate is printed [s].
pub const TELL_ABOVE: f64 = 60.0;

/// Wall time of one live chain impact at the default numerics, on one core [s].
pub(crate) const CHAIN_IMPACT_SECONDS: f64 = 0.01;

/// Wall time of one world step whatever the number of spheres: rapier's pipeline, the
/// bookkeeping and the observers [s]. Measured with [`SPHERE_STEP_SECONDS`] (CPU time): 3.3 us
/// per step for one sphere, 10 us for fig1a.toml's five, 0.45 ms for crowd.toml's 500 (map or
/// restitution alike; one sphere for 1e5 s took about ten minutes), on the project's Intel Xeon
/// VM; crowd.toml took 0.19 ms per step on its AMD EPYC (Zen 5) VM (2026-12-25).
const WORLD_STEP_SECONDS: f64 = 2.5e-6;

/// Wall time of one sphere through one world step at map detail (rapier included) [s]: between
/// the two machines' 0.9 and 0.4 us, nearer the slower (it was 1.5 us, which the faster
/// machine beat by more than 4 times).
const SPHERE_STEP_SECONDS: f64 = 1.0e-6;

/// Impacts per sphere per simulated second on a hot plate [1/s] (measured: 6.3 on fig1a.toml
/// over 30 s, 7.5 on crowd.toml).
const IMPACTS_PER_SPHERE_SECOND: f64 = 8.0;

/// Wall time per mass and chain step [s] (implicit: the default hot 3.5 cm impact, 5 936 steps
/// at N = 201, takes 4.7 ms in the criterion benchmark on an idle machine, 0.8 us a step; a
/// map's impacts, 0.02 to 3 m/s, 2.7 ms each; explicit: 12 ns at N = 201).
fn per_mass_step(stepper: Stepper) -> f64 {
    match stepper {
        Stepper::Implicit => 3e-9,
        Stepper::Explicit => 10e-9,
    }
}

/// Wall time of a chain step whatever N [s] (with [`per_mass_step`], 0.7 us a step at
/// N = 201: the benchmark's 0.8 us, a map impact's 0.45 us).
const CHAIN_STEP_SECONDS: f64 = 0.1e-6;

/// Setting a run up, per sphere: placement, rapier bodies (measured: 0.03 to 0.08 s for
/// crowd.toml's 500) [s].
const SPHERE_SETUP_SECONDS: f64 = 5e-5;

/// `n` impacts of the chain model run in parallel on the machine's cores [s].
pub fn impacts(n: usize) -> f64 {
    n as f64 * CHAIN_IMPACT_SECONDS / cores()
}

/// One chain impact of `params` with `numerics` at `speed` [m/s] on one core [s]: its steps
/// (the contact and the flight to the end test, about a Hertz contact time and two
/// milliseconds, at the step the chain will take: the given `dt` or the automatic one) times N
/// masses at [`per_mass_step`], and [`CHAIN_STEP_SECONDS`] each. Measured at N = 201, 0.02 to
/// 3 m/s: 10.4 to 6 ms simulated, 5 500 to 8 800 steps, 2 to 5 ms of wall time on an idle core (the chain's
/// contact time and 1 to 3 ms).
pub fn impact(params: &ChainParams, numerics: &Numerics, speed: f64) -> f64 {
    let speed = speed.max(1e-3);
    let dt = numerics
        .dt
        .unwrap_or_else(|| auto_dt(params, numerics, speed));
    let duration = params.sphere.hertz_contact_time(speed) + 2e-3;
    (duration / dt).min(1e15)
        * (CHAIN_STEP_SECONDS + params.n as f64 * per_mass_step(numerics.stepper))
}

/// Impacts `(params, drop height [m], hot)` (a study's grid) run in parallel with `numerics`
/// on the machine's cores [s].
pub fn impact_runs(runs: &[(ChainParams, f64, bool)], numerics: &Numerics) -> f64 {
    runs.iter()
        .map(|(p, h, _)| impact(p, numerics, impact_speed(*h, p.gravity)))
        .sum::<f64>()
        / cores()
}

/// One live impact of `scene`'s chain at 1 m/s [s] (the hot plate's bounces are below).
pub fn chain_impact(scene: &Scene) -> f64 {
    let params = scene.model.chain_params(&scene.sphere, scene.gravity);
    impact(&params, &scene.model.numerics(), 1.0)
}

/// Whether a run of `scene` at `fidelity` looks impacts up in response maps.
pub(crate) fn needs_maps(scene: &Scene, fidelity: Fidelity) -> bool {
    match fidelity {
        Fidelity::Map => true,
        Fidelity::Auto => scene.sphere_count() > scene.output.trace_spheres.len(),
        Fidelity::Chain | Fidelity::Restitution => false,
    }
}

/// The response maps a run of `scene` at `fidelity` needs and the cache at `cache_dir` does
/// not hold, each with the wall time of its build on the machine's cores [s]: one chain
/// impact per tabulated speed (`model.map_points`) and mass (`ageing.map_masses`).
pub fn maps(scene: &Scene, fidelity: Fidelity, cache_dir: Option<&Path>) -> Vec<(MapSpec, f64)> {
    if !needs_maps(scene, fidelity) {
        return Vec::new();
    }
    let spec = scene.map_spec();
    scene
        .map_masses()
        .into_iter()
        .map(|m| {
            let mut at = spec;
            if m != spec.params.sphere.mass {
                at.params = spec.params.with_mass(m);
            }
            at
        })
        .filter(|at| !cache_dir.is_some_and(|d| at.cache_file(d).is_file()))
        .map(|at| (at, map_build(&at)))
        .collect()
}

/// The build of the map of `spec` on the machine's cores [s].
pub(crate) fn map_build(spec: &MapSpec) -> f64 {
    let speeds = spec.speeds().unwrap_or_default();
    speeds
        .iter()
        .map(|&v| impact(&spec.params, &spec.numerics, v))
        .sum::<f64>()
        / cores()
}

/// The stepping of a run of `scene` at `fidelity` for `duration` [s]: its world steps and its
/// live chain impacts (the maps apart: [`maps`]).
pub fn stepping(scene: &Scene, fidelity: Fidelity, duration: f64) -> f64 {
    let spheres = scene.sphere_count() as f64;
    let steps = duration / scene.world_step;
    let world = steps * (WORLD_STEP_SECONDS + spheres * SPHERE_STEP_SECONDS)
        + spheres * SPHERE_SETUP_SECONDS;
    let impacts = spheres * duration * IMPACTS_PER_SPHERE_SECOND;
    let live = match fidelity {
        Fidelity::Chain => impacts,
        Fidelity::Auto => impacts * scene.output.trace_spheres.len() as f64 / spheres.max(1.0),
        Fidelity::Map | Fidelity::Restitution => 0.0,
    };
    // A run with live chains first checks one impact (at the fastest start, ~1 m/s).
    let check = if live > 0.0 { chain_impact(scene) } else { 0.0 };
    world + live * chain_impact(scene) / cores() + check
}

/// A whole run of `scene` at `fidelity` for `duration` [s]: the stepping and the maps the cache
/// at `cache_dir` lacks.
pub fn run(scene: &Scene, fidelity: Fidelity, duration: f64, cache_dir: Option<&Path>) -> f64 {
    stepping(scene, fidelity, duration)
        + maps(scene, fidelity, cache_dir)
            .iter()
            .map(|(_, s)| s)
            .sum::<f64>()
}

/// Runs of several scenes (an ensemble's members, a calibration's evaluations), each
/// `(scene, fidelity, duration, times)`: their stepping, and each distinct map the cache lacks
/// once (the first run builds it, the others read it) [s].
pub fn runs<'a>(
    runs: impl IntoIterator<Item = (&'a Scene, Fidelity, f64, f64)>,
    cache_dir: Option<&Path>,
) -> f64 {
    let mut keys: Vec<String> = Vec::new();
    let mut total = 0.0;
    for (scene, fidelity, duration, times) in runs {
        total += times * stepping(scene, fidelity, duration);
        for (spec, s) in maps(scene, fidelity, cache_dir) {
            let key = spec.key();
            if !keys.contains(&key) {
                keys.push(key);
                total += s;
            }
        }
    }
    total
}

/// Wall time per pixel of a rendered frame: drawn, and encoded as PNG or H.264 [s] (measured:
/// 12 and 15 ns, 251 frames of 1024 x 1024).
const PIXEL_SECONDS_PNG: f64 = 12e-9;
const PIXEL_SECONDS_MP4: f64 = 15e-9;

/// `frames` images of `pixels` each drawn at `subframes` instants (motion blur) and encoded
/// (`mp4`: H.264, else PNG) [s].
pub fn frames(frames: u64, pixels: u64, subframes: u32, mp4: bool) -> f64 {
    let per_pixel = if mp4 {
        PIXEL_SECONDS_MP4
    } else {
        PIXEL_SECONDS_PNG
    };
    // A motion blur of 7 instants per frame added 10 %.
    frames as f64 * pixels as f64 * per_pixel * (1.0 + 0.02 * f64::from(subframes.max(1) - 1))
}

/// The machine's cores.
pub fn cores() -> f64 {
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
