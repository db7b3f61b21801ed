//! Scene files: the bundled scenes load, the spawn placement is deterministic and overlap-free,
//! and every kind of bad scene is refused with the key and the line named.

use leidenfrost_model::Error;
use leidenfrost_model::chain::{ChainParams, Stepper};
use leidenfrost_model::material::Sphere;
use leidenfrost_world::scene::{
    Fidelity, Model, PlateShape, Scene, SphereSpec, load_scene, parse_scene,
};
use std::path::Path;

const BUNDLED: [&str; 6] = [
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/fig1a.toml"),
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/fig1d_cold.toml"),
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/fig1e_hot.toml"),
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/fig1f_climb.toml"),
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/crowd.toml"),
    concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/lifetime.toml"),
];

/// Ensemble plans bundled beside the scenes (`leidenfrost ensemble`).
const PLANS: [&str; 1] = [concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenes/ensemble.toml"
)];

fn load(name: &str) -> Scene {
    let path = BUNDLED
        .iter()
        .find(|p| p.ends_with(&format!("/{name}")))
        .unwrap();
    load_scene(Path::new(path)).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The message of refusing `text`, which must be an invalid-parameter error.
fn refusal(text: &str) -> String {
    match parse_scene(text, "bad.toml") {
        Ok(scene) => panic!("accepted a bad scene: {scene:?}\n{text}"),
        Err(e @ Error::InvalidParameter { .. }) => e.to_string(),
        Err(e) => panic!("wrong kind of error: {e}"),
    }
}

/// Asserts the refusal of `text` names `line` and the key path `key`.
fn assert_refused(text: &str, line: usize, key: &str) -> String {
    let message = refusal(text);
    let named = format!("bad.toml line {line}: {key}");
    assert!(
        message.contains(&named),
        "expected {named:?} in the message:\n{message}\nfor:\n{text}"
    );
    message
}

fn centre_distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

#[test]
fn every_bundled_scene_loads() {
    // Every scene in the folder is listed here.
    let mut in_folder: Vec<String> =
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes"))
            .unwrap()
            .map(|e| e.unwrap().path().to_string_lossy().into_owned())
            .filter(|p| p.ends_with(".toml"))
            .collect();
    in_folder.sort();
    let mut listed: Vec<String> = BUNDLED
        .iter()
        .chain(&PLANS)
        .map(|p| p.to_string())
        .collect();
    listed.sort();
    assert_eq!(in_folder, listed);
    for path in PLANS {
        let plan = leidenfrost_world::ensemble::load_plan(Path::new(path))
            .unwrap_or_else(|e| panic!("{path}: {e}"));
        assert_eq!(plan.members.len(), 4, "{path}");
        assert!(plan.members.iter().all(|m| m.scene.duration <= 5.0));
    }
    for path in BUNDLED {
        let scene = load_scene(Path::new(path)).unwrap_or_else(|e| panic!("{path}: {e}"));
        assert!(scene.sphere_count() >= 1, "{path}");
        assert_eq!(
            scene.initial_spheres().len(),
            scene.sphere_count(),
            "{path}"
        );
    }
}

#[test]
fn the_lifetime_scene_ages_its_spheres_as_it_says() {
    let s = load("lifetime.toml");
    let a = s.ageing.expect("[ageing]");
    assert_eq!(a.mass_loss, leidenfrost_model::bounce::PAPER_MASS_LOSS);
    assert_eq!(a.fracture_mean_impacts, Some(1000.0));
    assert_eq!((s.sphere_count(), s.duration), (30, 600.0));
    assert!(s.plate.hot && s.plate.rim_height >= 0.1);
    assert_eq!(s.map_masses().len(), 5);
    assert!(s.output.deaths.is_some() && s.output.survival_plot.is_some());
}

#[test]
fn bundled_scenes_say_what_they_describe() {
    let a = load("fig1a.toml");
    assert_eq!(a.spheres.len(), 5);
    assert_eq!(a.plate.shape, PlateShape::Flat);
    assert_eq!(a.plate.radius, 0.15);
    assert!(a.plate.hot);
    assert_eq!(a.duration, 20.0);
    assert_eq!(a.fidelity, Fidelity::Chain);
    for s in &a.spheres {
        assert!((0.02..=0.04).contains(&s.position[2]), "{s:?}");
    }
    for p in [
        &a.output.tracks,
        &a.output.impacts,
        &a.output.plot,
        &a.output.rrd,
    ] {
        assert!(p.as_deref().unwrap().starts_with("fig1a."), "{p:?}");
    }

    for (name, hot, height, duration) in [
        ("fig1d_cold.toml", false, 0.06, 6.0),
        ("fig1e_hot.toml", true, 0.06, 5.0),
        ("fig1f_climb.toml", true, 0.002, 5.0),
    ] {
        let s = load(name);
        assert_eq!(s.dimensions, 2, "{name}");
        assert_eq!(s.plate.shape, PlateShape::Dish, "{name}");
        assert_eq!(s.plate.radius_of_curvature, 0.819, "{name}");
        assert_eq!(s.plate.radius, 0.1, "{name}");
        assert_eq!(s.plate.hot, hot, "{name}");
        assert_eq!(s.duration, duration, "{name}");
        assert_eq!(s.fidelity, Fidelity::Chain, "{name}");
        assert_eq!(
            s.spheres,
            vec![SphereSpec {
                position: [0.01, 0.0, height],
                velocity: [0.0; 3],
            }]
        );
    }

    let c = load("crowd.toml");
    assert_eq!(c.fidelity, Fidelity::Map);
    assert_eq!(c.plate.radius, 0.6);
    assert_eq!(c.plate.rim_height, 0.1);
    assert_eq!(c.duration, 5.0);
    let spawn = c.spawn.unwrap();
    assert_eq!(spawn.count, 500);
    assert_eq!(spawn.drop_height, [0.01, 0.04]);
}

#[test]
fn crowd_spawns_500_separate_spheres_inside_the_plate_reproducibly() {
    let scene = load("crowd.toml");
    let spheres = scene.initial_spheres();
    assert_eq!(spheres.len(), 500);
    let r = scene.sphere.radius();
    let centres: Vec<[f64; 3]> = spheres.iter().map(|s| s.centre(&scene.plate, r)).collect();
    for (i, s) in spheres.iter().enumerate() {
        let [x, y, z] = s.position;
        assert!(x.abs() + r <= scene.plate.radius, "{i}: {s:?}");
        assert!(y.abs() + r <= scene.plate.radius, "{i}: {s:?}");
        assert!((0.01..=0.04).contains(&z), "{i}: {s:?}");
        assert_eq!(s.velocity, [0.0; 3], "{i}");
        for j in 0..i {
            let d = centre_distance(centres[i], centres[j]);
            assert!(d >= scene.sphere.diameter, "{i} and {j} overlap: {d}");
        }
    }
    // The same seed gives the same spheres; another seed others.
    assert_eq!(load("crowd.toml").initial_spheres(), spheres);
    let mut other = scene.clone();
    other.seed = 2;
    assert_ne!(other.initial_spheres(), spheres);
}

#[test]
fn spawned_spheres_follow_the_explicit_ones_and_avoid_them() {
    let text = "
seed = 7
[sphere]
diameter = 0.02
[plate]
radius = 0.1
[[spheres]]
position = [0.0, 0.0, 0.01]
velocity = [0.1, 0.0, 0.0]
[spawn]
count = 30
region = [-0.05, 0.05, -0.05, 0.05]
drop_height = [0.005, 0.03]
speed = 0.5
";
    let scene = parse_scene(text, "mixed.toml").unwrap();
    let spheres = scene.initial_spheres();
    assert_eq!(spheres.len(), 31);
    assert_eq!(spheres[0], scene.spheres[0]);
    for (i, s) in spheres.iter().enumerate().skip(1) {
        let speed = s.velocity[0].hypot(s.velocity[1]);
        assert!(speed <= 0.5 + 1e-12, "{i}: {s:?}");
        assert_eq!(s.velocity[2], 0.0);
        for t in &spheres[..i] {
            let d = centre_distance(s.centre(&scene.plate, 0.01), t.centre(&scene.plate, 0.01));
            assert!(d >= 0.02, "{i}: {d}");
        }
    }
}

#[test]
fn spawning_in_two_dimensions_keeps_y_zero_in_a_dish() {
    let text = "
dimensions = 2
[plate]
shape = \"dish\"
radius = 0.1
[spawn]
count = 5
region = [-0.05, 0.05, 0.0, 0.0]
drop_height = [0.01, 0.05]
speed = 0.2
";
    let scene = parse_scene(text, "planar.toml").unwrap();
    let spheres = scene.initial_spheres();
    assert_eq!(spheres.len(), 5);
    for s in &spheres {
        assert_eq!(s.position[1], 0.0);
        assert_eq!(s.velocity[1], 0.0);
        assert!(s.velocity[0].abs() <= 0.2);
    }
    // The centre height includes the dish's surface below the sphere.
    let x = spheres[0].position[0];
    let rc: f64 = 0.819;
    let surface = rc - (rc * rc - x * x).sqrt();
    let c = spheres[0].centre(&scene.plate, scene.sphere.radius());
    assert!((c[2] - (spheres[0].position[2] + scene.sphere.radius() + surface)).abs() < 1e-15);
}

#[test]
fn defaults_are_the_documented_ones() {
    let scene = parse_scene("[[spheres]]\nposition = [0, 0, 0.035]\n", "one.toml").unwrap();
    let d = Scene {
        spheres: scene.spheres.clone(),
        ..Scene::default()
    };
    assert_eq!(scene, d);
    assert_eq!(scene.duration, 10.0);
    assert_eq!(scene.world_step, 1e-3);
    assert_eq!(scene.seed, 1);
    assert_eq!(scene.dimensions, 3);
    assert_eq!(scene.fidelity, Fidelity::Auto);
    assert_eq!(scene.plate.radius, 0.15);
    assert_eq!(scene.plate.radius_of_curvature, 0.819);
    assert!(scene.plate.hot);
    assert_eq!(scene.sphere, Sphere::default());
    assert_eq!(scene.model.n, 201);
    assert_eq!(scene.model.stepper, Stepper::Implicit);
    assert_eq!(scene.model.dt, None);
    assert_eq!(scene.model.restitution, 0.92);
    assert_eq!(scene.model.map_points, 200);
    assert_eq!(scene.model.map_speed_range, [0.02, 3.0]);
    assert_eq!(scene.kicks.fraction, 0.2);
    assert_eq!(scene.kicks.retention, 0.8);
    assert_eq!(scene.contact.restitution, 0.5);
    assert_eq!(scene.contact.friction, 0.3);
    assert_eq!(scene.output.track_interval, 1.0 / 120.0);
    assert!(scene.output.trace_spheres.is_empty());
    assert_eq!(scene.output.tracks, None);
    assert_eq!(scene.gravity, ChainParams::default().gravity);
    assert_eq!(
        Model::default().chain_params(&Sphere::default(), scene.gravity),
        ChainParams::default()
    );
    assert_eq!(
        scene.model.numerics(),
        leidenfrost_model::chain::Numerics::default()
    );
}

#[test]
fn model_keys_reach_the_chain_parameters() {
    let text = "
[sphere]
diameter = 0.02
[model]
n = 51
kappa = 0.5
alpha = 1.6e8
tau = 4e-5
trap_height = 6e-5
ks_factor = 2e4
beta_s = 300
stepper = \"explicit\"
dt = 1e-8
contact_area = \"printed\"
[[spheres]]
position = [0, 0, 0.01]
";
    let scene = parse_scene(text, "model.toml").unwrap();
    let p = scene.model.chain_params(&scene.sphere, scene.gravity);
    assert_eq!(p.sphere.diameter, 0.02);
    assert_eq!(p.n, 51);
    assert_eq!(p.kappa, 0.5);
    assert_eq!(p.alpha, 1.6e8);
    assert_eq!(p.tau, 4e-5);
    assert_eq!(p.trap_height, 6e-5);
    assert_eq!(p.ks_factor, 2e4);
    assert_eq!(p.beta_s, 300.0);
    assert_eq!(p.gravity, ChainParams::default().gravity);
    assert_eq!(
        p.contact_area,
        leidenfrost_model::material::ContactArea::Printed
    );
    let moon = parse_scene(&format!("gravity = 1.62\n{text}"), "moon.toml").unwrap();
    assert_eq!(
        moon.model.chain_params(&moon.sphere, moon.gravity).gravity,
        1.62
    );
    assert_eq!(scene.model.stepper, Stepper::Explicit);
    assert_eq!(scene.model.dt, Some(1e-8));
}

#[test]
fn a_scene_survives_writing_and_reading_back() {
    for path in BUNDLED {
        let scene = load_scene(Path::new(path)).unwrap();
        let text = toml::to_string(&scene).unwrap();
        assert_eq!(parse_scene(&text, path).unwrap(), scene, "{text}");
    }
}

#[test]
fn unknown_keys_are_refused_with_key_and_line() {
    let m = assert_refused(
        "duration = 3\n\n[plate]\nradius = 0.1\nradus = 0.2\n[[spheres]]\nposition = [0, 0, 0.01]\n",
        5,
        "plate.radus",
    );
    assert!(m.contains("unknown field `radus`"), "{m}");
    assert_refused(
        "[[spheres]]\nposition = [0, 0, 0.01]\nspeed = 1\n",
        3,
        "spheres[0].speed",
    );
    assert_refused(
        "[[spheres]]\nposition = [0, 0, 0.01]\n[[spheres]]\nposition = [0.05, 0, 0.01]\nvel = [1, 0, 0]\n",
        5,
        "spheres[1].vel",
    );
    assert_refused(
        "[[spheres]]\nposition = [0, 0, 0.01]\n[camera]\nx = 1\n",
        3,
        "camera",
    );
    assert_refused(
        "durration = 3\n[[spheres]]\nposition = [0, 0, 0.01]\n",
        1,
        "durration",
    );
}

#[test]
fn wrong_types_are_refused_with_key_and_line() {
    let m = assert_refused(
        "[[spheres]]\nposition = [0, 0, 0.01]\n[plate]\nhot = \"yes\"\n",
        4,
        "plate.hot",
    );
    assert!(m.contains("invalid type"), "{m}");
    assert_refused("[[spheres]]\nposition = [0, 0]\n", 2, "spheres[0].position");
    assert_refused(
        "fidelity = \"best\"\n[[spheres]]\nposition = [0, 0, 0.01]\n",
        1,
        "fidelity",
    );
    assert_refused(
        "[[spheres]]\nposition = [0, 0, 0.01]\n\n[model]\nn = 20.5\n",
        5,
        "model.n",
    );
    assert_refused(
        "seed = -1\n[[spheres]]\nposition = [0, 0, 0.01]\n",
        1,
        "seed",
    );
    // A missing position names the entry's header.
    assert_refused(
        "[[spheres]]\nposition = [0, 0, 0.01]\n[[spheres]]\nvelocity = [0, 0, 0]\n",
        3,
        "spheres[1]",
    );
}

#[test]
fn syntax_errors_name_the_line() {
    let m = refusal("duration = 3\n[plate\nradius = 0.1\n");
    assert!(m.contains("bad.toml line 2"), "{m}");
}

#[test]
fn out_of_range_values_are_refused_with_key_line_and_range() {
    let sphere = "[[spheres]]\nposition = [0, 0, 0.01]\n";
    let m = assert_refused(
        &format!("{sphere}[plate]\nradius = 20\n"),
        4,
        "plate.radius",
    );
    assert!(m.contains("= 20") && m.contains("[2e-2, 1e1]"), "{m}");
    assert_refused(&format!("duration = 0\n{sphere}"), 1, "duration");
    assert_refused(&format!("world_step = 0.1\n{sphere}"), 1, "world_step");
    assert_refused(
        &format!("{sphere}[plate]\nrim_height = -1\n"),
        4,
        "plate.rim_height",
    );
    assert_refused(
        &format!("{sphere}[plate]\nshape = \"dish\"\nradius_of_curvature = 0.01\n"),
        5,
        "plate.radius_of_curvature",
    );
    assert_refused(&format!("{sphere}[sphere]\nmass = 0\n"), 4, "sphere.mass");
    // Counts are written as integers.
    let m = assert_refused(&format!("{sphere}[model]\nn = 2\n"), 4, "model.n");
    assert!(m.contains("= 2: accepted range is [3, 100000]"), "{m}");
    let m = assert_refused(&format!("gravity = -9.8\n{sphere}"), 1, "gravity");
    assert!(m.contains("(0, 1000]"), "{m}");
    assert_refused(
        &format!("{sphere}[model]\nks_factor = 0\n"),
        4,
        "model.ks_factor",
    );
    assert_refused(
        &format!("{sphere}[model]\nbeta_s = -5\n"),
        4,
        "model.beta_s",
    );
    assert_refused(&format!("{sphere}[model]\ndt = 1.0\n"), 4, "model.dt");
    // The accuracy target is a relative rebound error: the old steps per transit are refused.
    assert_refused(
        &format!("{sphere}[model]\naccuracy = 10\n"),
        4,
        "model.accuracy",
    );
    assert_refused(
        &format!("{sphere}[model]\nrestitution = 2\n"),
        4,
        "model.restitution",
    );
    let m = assert_refused(
        &format!("{sphere}[model]\nmap_points = 2\n"),
        4,
        "model.map_points",
    );
    assert!(m.contains("[4, 10000]"), "{m}");
    assert_refused(
        &format!("{sphere}[model]\nmap_speed_range = [3, 1]\n"),
        4,
        "model.map_speed_range",
    );
    assert_refused(
        &format!("{sphere}[kicks]\nretention = 1.5\n"),
        4,
        "kicks.retention",
    );
    assert_refused(
        &format!("{sphere}[contact]\nfriction = -1\n"),
        4,
        "contact.friction",
    );
    assert_refused(
        &format!("{sphere}[output]\ntrack_interval = 0\n"),
        4,
        "output.track_interval",
    );
    assert_refused(
        "[[spheres]]\nposition = [0, 0, -0.01]\n",
        2,
        "spheres[0].position",
    );
    // A dotted key is found on its own line.
    assert_refused(
        &format!("seed = 3\nkicks.fraction = -1\n{sphere}"),
        2,
        "kicks.fraction",
    );
    // So is a key of an inline table.
    assert_refused(
        &format!("contact = {{ friction = 0.2, restitution = 3 }}\n{sphere}"),
        1,
        "contact.restitution",
    );
}

#[test]
fn dimensions_other_than_two_or_three_are_refused() {
    let m = assert_refused(
        "# header\ndimensions = 4\n[[spheres]]\nposition = [0, 0, 0.01]\n",
        2,
        "dimensions",
    );
    assert!(m.contains("2 or 3"), "{m}");
    // In 2 dimensions every y is 0.
    assert_refused(
        "dimensions = 2\n[[spheres]]\nposition = [0, 0.01, 0.01]\n",
        3,
        "spheres[0].position",
    );
    assert_refused(
        "dimensions = 2\n[spawn]\ncount = 3\nregion = [-0.05, 0.05, -0.01, 0.01]\ndrop_height = [0.01, 0.02]\n",
        4,
        "spawn.region",
    );
}

#[test]
fn overlapping_spheres_are_refused_naming_both() {
    let m = assert_refused(
        "[[spheres]]\nposition = [0.05, 0, 0.01]\n\n[[spheres]]\nposition = [-0.05, 0, 0.01]\n\n\
         [[spheres]]\n# close to the first\nposition = [0.06, 0, 0.012]\n",
        9,
        "spheres[2].position",
    );
    assert!(m.contains("spheres[0]") && m.contains("line 2"), "{m}");
    // Stacked in height: the centres are d apart only if the bottoms are.
    parse_scene(
        "[[spheres]]\nposition = [0, 0, 0.0]\n[[spheres]]\nposition = [0, 0, 0.015]\n",
        "stack.toml",
    )
    .unwrap();
    assert_refused(
        "[[spheres]]\nposition = [0, 0, 0.0]\n[[spheres]]\nposition = [0, 0, 0.014]\n",
        4,
        "spheres[1].position",
    );
}

#[test]
fn spheres_outside_the_plate_are_refused() {
    // Flat: |x| + r <= radius.
    let m = assert_refused(
        "[plate]\nradius = 0.1\n[[spheres]]\nposition = [0, 0, 0.01]\n[[spheres]]\nposition = [0.095, 0, 0.01]\n",
        6,
        "spheres[1].position",
    );
    assert!(m.contains("inside the plate"), "{m}");
    // Dish: x^2 + y^2 <= (radius - r)^2; a square corner fits a flat plate but not a dish.
    let corner = "[[spheres]]\nposition = [0.08, 0.08, 0.01]\n";
    parse_scene(&format!("[plate]\nradius = 0.1\n{corner}"), "flat.toml").unwrap();
    assert_refused(
        &format!("[plate]\nshape = \"dish\"\nradius = 0.1\n{corner}"),
        5,
        "spheres[0].position",
    );
    // A spawn region reaching past the plate.
    assert_refused(
        "[plate]\nradius = 0.1\n[spawn]\ncount = 3\nregion = [-0.1, 0.1, -0.05, 0.05]\ndrop_height = [0.01, 0.02]\n",
        5,
        "spawn.region",
    );
    assert_refused(
        "[spawn]\ncount = 3\nregion = [-0.05, 0.05, -0.05, 0.05]\ndrop_height = [0, 0.02]\n",
        4,
        "spawn.drop_height",
    );
}

#[test]
fn a_crowd_that_cannot_fit_is_refused() {
    let m = assert_refused(
        "[spawn]\ncount = 1000\nregion = [-0.01, 0.01, -0.01, 0.01]\ndrop_height = [0.01, 0.02]\n",
        2,
        "spawn.count",
    );
    assert!(m.contains("could be placed"), "{m}");
}

#[test]
fn bad_trace_ids_are_refused() {
    let m = assert_refused(
        "[[spheres]]\nposition = [0, 0, 0.01]\n[[spheres]]\nposition = [0.05, 0, 0.01]\n\n\
         [output]\ntrace_spheres = [1, 2]\n",
        7,
        "output.trace_spheres[1]",
    );
    assert!(m.contains("[0, 1]"), "{m}");
}

#[test]
fn a_scene_without_spheres_is_refused() {
    let m = assert_refused("", 1, "spheres");
    assert!(m.contains("at least one [[spheres]]"), "{m}");
    assert_refused("duration = 2\n\n[plate]\nhot = false\n", 1, "spheres");
}

#[test]
fn files_are_named_in_messages() {
    let dir = std::env::temp_dir().join(format!("leidenfrost-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("x.toml");
    std::fs::write(
        &path,
        "[[spheres]]\nposition = [0, 0, 0.01]\n\n[plate]\nradius = 0.01\n",
    )
    .unwrap();
    let m = load_scene(&path).unwrap_err().to_string();
    assert!(
        m.contains(&format!("{} line 5: plate.radius", path.display())),
        "{m}"
    );
    let missing = dir.join("missing.toml");
    let m = load_scene(&missing).unwrap_err().to_string();
    assert!(m.contains("missing.toml"), "{m}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// One range of the simulated time: what the scene check accepts, the world runs; just outside
/// it, the scene check refuses with the key and line (not the world without a line).
#[test]
fn every_duration_the_scene_check_accepts_runs() {
    use leidenfrost_world::scene::DURATION_RANGE;
    use leidenfrost_world::sim::{RunOptions, run_collected};
    let sphere = "[[spheres]]\nposition = [0, 0, 0.01]\n";
    let [lo, hi] = DURATION_RANGE;
    assert_eq!(
        (lo, hi),
        (1e-6, 1e5),
        "the range docs/reference/scenes.md documents"
    );
    for d in [lo, 1e-3] {
        let text = format!("duration = {d:e}\nfidelity = \"restitution\"\n{sphere}");
        let scene =
            parse_scene(&text, "ok.toml").unwrap_or_else(|e| panic!("duration {d:e} refused: {e}"));
        let out = run_collected(&scene, &RunOptions::default())
            .unwrap_or_else(|e| panic!("duration {d:e} accepted by the check but not run: {e}"));
        // Whole world steps, at least one: within half a step of the duration asked for.
        let (t, step) = (out.summary.duration, scene.world_step);
        assert!(
            (t - d).abs() <= 0.5 * step + 1e-15 || (d < step && t == step),
            "{d:e}: ran {t:e}"
        );
    }
    // The top of the range is accepted (running it would take hours).
    assert!(parse_scene(&format!("duration = {hi:e}\n{sphere}"), "ok.toml").is_ok());
    for d in [5e-7, lo * (1.0 - 1e-12), 0.0, -1.0, hi * (1.0 + 1e-12)] {
        let m = assert_refused(&format!("duration = {d:e}\n{sphere}"), 1, "duration");
        assert!(m.contains("[1e-6, 1e5]"), "{m}");
    }
}

/// The chain's parameters have one declaration ([`ChainLaw`]): the scene's `[model]` defaults
/// and the library's are the same, and a scene's keys reach the chain unchanged.
#[test]
fn the_scene_model_and_the_chain_share_one_declaration_of_the_chain() {
    use leidenfrost_model::chain::{ChainLaw, PAPER_MASSES};
    use leidenfrost_model::material::ContactArea;
    assert_eq!(Model::default().law(), ChainLaw::default());
    assert_eq!(ChainParams::default().law(), ChainLaw::default());
    assert_eq!(ChainLaw::default().n, PAPER_MASSES);
    let s = parse_scene(
        "[[spheres]]\nposition = [0, 0, 0.01]\n[model]\nn = 51\nkappa = 0.7\nalpha = 2e8\n\
         tau = 4e-5\ntrap_height = 6e-5\nks_factor = 2e5\nbeta_s = 400\n\
         contact_area = \"printed\"\n",
        "law.toml",
    )
    .unwrap();
    let law = ChainLaw {
        n: 51,
        kappa: 0.7,
        alpha: 2e8,
        tau: 4e-5,
        trap_height: 6e-5,
        ks_factor: 2e5,
        beta_s: 400.0,
        contact_area: ContactArea::Printed,
    };
    assert_eq!(s.model.law(), law);
    let p = s.model.chain_params(&s.sphere, s.gravity);
    assert_eq!((p.law(), p.sphere, p.gravity), (law, s.sphere, s.gravity));
    // One table of ranges: the library's refusal is the scene's, at the key's line.
    assert!(ChainLaw { n: 2, ..law }.validate().is_err());
    assert_refused(
        "[[spheres]]\nposition = [0, 0, 0.01]\n[model]\nn = 2\n",
        4,
        "model.n",
    );
}
