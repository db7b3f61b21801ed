//! Ageing spheres in the world: mass boiled off per impact, the chain of the smaller sphere,
//! the maps over mass, the fracture hazard, boiling away.

use leidenfrost_model::chain::{ImpactConfig, run_impact};
use leidenfrost_world::response::MapSet;
use leidenfrost_world::scene::{Scene, parse_scene};
use leidenfrost_world::sim::{Cause, RunOptions, RunOutput, run_collected};
use std::path::PathBuf;

fn scene(toml: &str) -> Scene {
    parse_scene(toml, "test.toml").expect("scene parses")
}

fn run(sc: &Scene, cache: Option<PathBuf>) -> RunOutput {
    run_collected(
        sc,
        &RunOptions {
            cache_dir: cache,
            ..Default::default()
        },
    )
    .expect("run succeeds")
}

/// One sphere bouncing on a hot plate, losing `mass_loss` [kg] per impact.
fn one_sphere(fidelity: &str, duration: f64, mass_loss: f64) -> Scene {
    scene(&format!(
        r#"
duration = {duration}
fidelity = "{fidelity}"
[plate]
radius = 0.15
rim_height = 0.1
hot = true
[kicks]
fraction = 0.0
[[spheres]]
position = [0.0, 0.0, 0.03]
[ageing]
mass_loss = {mass_loss:e}
"#
    ))
}

/// The live chain's release speed for a sphere of `mass` hitting at `speed`.
fn chain_release(sc: &Scene, mass: f64, speed: f64) -> f64 {
    let params = sc
        .model
        .chain_params(&sc.sphere, sc.gravity)
        .with_mass(mass);
    let cfg = ImpactConfig::from_speed(params, sc.model.numerics(), speed, sc.plate.hot);
    let r = run_impact(&cfg).expect("impact runs").result;
    (2.0 * sc.gravity * r.rebound_height).sqrt()
}

#[test]
fn mass_after_n_impacts_is_m_minus_n_dm_and_the_rebound_is_the_smaller_spheres_chain() {
    // 1e-5 kg per impact (0.57 % of the mass, 70 times the paper's) shrinks it visibly in 3 s.
    let dm = 1e-5;
    let sc = one_sphere("chain", 3.0, dm);
    let out = run(&sc, None);
    let m0 = sc.sphere.mass;
    assert!(out.impacts.len() >= 12, "{} impacts", out.impacts.len());
    for (n, row) in out.impacts.iter().enumerate() {
        // The n-th impact (from 0) is of the sphere after n impacts.
        let expected = m0 - n as f64 * dm;
        assert!(
            (row.mass - expected).abs() <= 1e-15 * m0,
            "impact {n}: mass {} kg, expected {expected} kg",
            row.mass
        );
        let chain = chain_release(&sc, row.mass, row.v_in);
        assert!(
            (row.v_out / chain - 1.0).abs() < 1e-9,
            "impact {n}: release {} m/s, the smaller sphere's chain {chain} m/s",
            row.v_out
        );
    }
    // And it is not the fresh sphere's: by the last impact the two differ.
    let last = out.impacts.last().unwrap();
    let fresh = chain_release(&sc, m0, last.v_in);
    assert!(
        (last.v_out / fresh - 1.0).abs() > 1e-4,
        "a sphere {:.1} % lighter rebounds as the fresh one: {} vs {fresh}",
        100.0 * (1.0 - last.mass / m0),
        last.v_out
    );
}

#[test]
fn at_map_detail_the_rebound_follows_the_smaller_spheres_chain_within_the_maps_error() {
    let dm = 1e-5;
    let sc = one_sphere("map", 4.0, dm);
    let cache = std::env::temp_dir().join(format!("leidenfrost-ageing-{}", std::process::id()));
    let out = run(&sc, Some(cache.clone()));
    // The maps' own error, as `map-error` states it, where their interpolation errs most.
    let spec = sc.map_spec();
    let (maps, _) = MapSet::load(Some(&cache), &spec, &sc.map_masses()).unwrap();
    assert_eq!(maps.masses.len(), 5);
    let probes = maps
        .probe(&spec, &maps.probe_points(&spec, 8).unwrap())
        .unwrap();
    let stated = probes
        .iter()
        .filter(|p| p.impact_speed >= 0.15)
        .map(|p| p.release_error)
        .fold(0.0, f64::max);
    assert!(stated > 0.0 && stated < 0.02, "stated error {stated}");
    let m0 = sc.sphere.mass;
    let mut checked = 0;
    for (n, row) in out.impacts.iter().enumerate() {
        assert!((row.mass - (m0 - n as f64 * dm)).abs() <= 1e-15 * m0);
        if row.v_in < 0.15 {
            continue;
        }
        let chain = chain_release(&sc, row.mass, row.v_in);
        let err = (row.v_out / chain - 1.0).abs();
        assert!(
            err <= 2.0 * stated,
            "impact {n} (mass {} kg, {} m/s): map {} vs chain {chain} m/s, error {err} above \
             twice the stated {stated}",
            row.mass,
            row.v_in,
            row.v_out
        );
        checked += 1;
    }
    assert!(checked >= 15, "{checked} impacts checked");
    std::fs::remove_dir_all(&cache).ok();
}

#[test]
fn a_sphere_below_the_mass_floor_boils_away_after_the_predicted_impact() {
    // 1 % per impact, floor 0.905: after 9 impacts 0.91 M stays, after 10 (0.90 M) it is gone.
    let mut sc = one_sphere("restitution", 10.0, 1.75e-5);
    sc.model.restitution = 1.0;
    sc.ageing.as_mut().unwrap().min_mass_fraction = 0.905;
    let out = run(&sc, None);
    assert_eq!(out.impacts.len(), 10, "impacts before boiling away");
    assert_eq!(out.deaths.len(), 1);
    let d = out.deaths[0];
    assert_eq!((d.cause, d.impacts), (Cause::BoiledAway, 10));
    assert!((d.mass - 0.9 * sc.sphere.mass).abs() < 1e-15);
    assert_eq!(out.summary.boiled_away, 1);
    // It left the plate: no track samples after it went.
    assert!(out.tracks.iter().all(|r| r.t <= d.t + 1e-9));
}

#[test]
fn fracture_lifetimes_are_geometric_with_the_chosen_mean_and_broken_spheres_stay_put() {
    let mean = 20.0;
    let sc = scene(&format!(
        r#"
duration = 12.0
fidelity = "restitution"
[model]
restitution = 1.0
[plate]
radius = 0.5
rim_height = 0.2
hot = true
[spawn]
count = 300
region = [-0.45, 0.45, -0.45, 0.45]
drop_height = [0.01, 0.04]
[ageing]
mass_loss = 0.0
fracture_mean_impacts = {mean}
"#
    ));
    let out = run(&sc, None);
    let fractures: Vec<_> = out
        .deaths
        .iter()
        .filter(|d| d.cause == Cause::Fracture)
        .collect();
    assert_eq!(out.summary.fractured, fractures.len());
    // Spheres still bouncing at the end are censored; with 12 s at ~0.15 s per bounce nearly all
    // (P(K > 80) = 0.95^80 = 1.7 %) fracture within the run.
    assert!(fractures.len() >= 280, "{} fractured", fractures.len());
    // K impacts to fracture, K geometric on 1, 2, ... with mean 20 and sd sqrt(1-p)/p = 19.5.
    let k: Vec<f64> = fractures.iter().map(|d| d.impacts as f64).collect();
    let m = k.iter().sum::<f64>() / k.len() as f64;
    // Censoring at ~80 impacts pulls the mean down by < 1.4 impacts; 4 standard errors.
    let se = 19.5 / (k.len() as f64).sqrt();
    assert!(
        (m - mean).abs() < 4.0 * se + 1.4,
        "mean impacts to fracture {m}, expected {mean} +- {se}"
    );
    assert!(k.iter().all(|k| *k >= 1.0));
    // A broken sphere lies where it broke.
    for d in fractures.iter().take(20) {
        let rows: Vec<_> = out
            .tracks
            .iter()
            .filter(|r| r.id == d.id && r.t > d.t + 0.02)
            .collect();
        if let (Some(a), Some(b)) = (rows.first(), rows.last()) {
            assert!(
                ((a.x - b.x).powi(2) + (a.y - b.y).powi(2) + (a.z - b.z).powi(2)).sqrt() < 1e-9,
                "sphere {} moved after breaking",
                d.id
            );
            assert!(a.vx == 0.0 && a.vy == 0.0 && a.vz == 0.0);
        }
    }
}

#[test]
fn without_ageing_nothing_ages() {
    let sc = scene(
        r#"
duration = 2.0
fidelity = "restitution"
[plate]
rim_height = 0.1
[[spheres]]
position = [0.0, 0.0, 0.03]
"#,
    );
    let out = run(&sc, None);
    assert!(out.impacts.len() > 5);
    assert!(out.impacts.iter().all(|r| r.mass == sc.sphere.mass));
    assert!(out.deaths.is_empty());
}

#[test]
fn ageing_keys_out_of_range_are_refused_by_name() {
    for (key, text) in [
        ("ageing.mass_loss", "mass_loss = 1.0"),
        ("ageing.min_mass_fraction", "min_mass_fraction = 0.0"),
        ("ageing.map_masses", "map_masses = 1"),
        (
            "ageing.fracture_mean_impacts",
            "fracture_mean_impacts = 0.5",
        ),
        ("ageing.mass_los", "mass_los = 1e-7"),
    ] {
        let toml = format!("[[spheres]]\nposition = [0.0, 0.0, 0.03]\n[ageing]\n{text}\n");
        let err = parse_scene(&toml, "test.toml").unwrap_err().to_string();
        assert!(err.contains(key), "{text}: {err}");
    }
}
