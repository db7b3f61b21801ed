//! Scene files (TOML) of the many-sphere world: the plate, the spheres and where they start, the
//! fidelity of the impacts, the chain model's parameters, and the default outputs.
//!
//! Every table and every key is optional except where a sphere has to be placed: at least one
//! `[[spheres]]` entry (each with its `position`) or a `[spawn]` table (with `count`, `region` and
//! `drop_height`). The schema, units, defaults and ranges are documented in `scenes/README.md`.
//!
//! [`load_scene`] and [`parse_scene`] read, parse and validate a scene. Every refusal is an
//! [`Error::InvalidParameter`] whose field names the source, the line and the key path, e.g.
//! `scenes/x.toml line 12: plate.radius`, with the accepted range.

pub use crate::plate::{Plate, PlateShape};
use leidenfrost_model::chain::{ChainParams, MAX_IMPACT_SPEED, Numerics, StepPolicy, Stepper};
use leidenfrost_model::error::{Error, Result};
use leidenfrost_model::material::{ContactArea, STANDARD_GRAVITY, Sphere};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// Attempts at placing one spawned sphere before the placement is given up.
const MAX_PLACEMENT_TRIES: usize = 10_000;

/// Most spheres a scene may hold (explicit plus spawned).
const MAX_SPHERES: usize = 100_000;

/// Accepted range of a run's simulated time [s]: a scene's `duration`, `--duration` and
/// [`crate::sim::World::new`] check this one range, so a scene the check accepts runs.
pub const DURATION_RANGE: [f64; 2] = [1e-6, 1e5];

/// Refuses a simulated time [s] outside [`DURATION_RANGE`], named by its key `duration`.
pub fn check_duration(duration: f64) -> Result<()> {
    leidenfrost_model::error::check_range(
        "duration",
        duration,
        DURATION_RANGE[0],
        DURATION_RANGE[1],
    )
}

/// What the README calls the schema, for messages on malformed files.
const SCHEMA: &str = "a scene as documented in scenes/README.md";

/// Reads, parses and validates the scene file at `path`; messages name the file and line.
pub fn load_scene(path: &Path) -> Result<Scene> {
    let text = leidenfrost_model::error::read_text_limited(
        path,
        leidenfrost_model::error::MAX_TEXT_INPUT,
    )?;
    parse_scene(&text, &path.display().to_string())
}

/// Parses and validates a scene from `text`; `source` (usually the file's path) starts every
/// message, followed by the line and the key path.
pub fn parse_scene(text: &str, source: &str) -> Result<Scene> {
    let tree = match DeTable::parse(text) {
        Ok(tree) => tree,
        Err(e) => {
            let loc = Locator::new(source, text, None);
            return Err(loc.toml_error(&e));
        }
    };
    let loc = Locator::new(source, text, Some(tree.into_inner()));
    let scene: Scene = toml::from_str(text).map_err(|e| loc.toml_error(&e))?;
    scene.check(&loc)?;
    Ok(scene)
}

/// How the impacts are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Fidelity {
    /// Every impact runs the chain model live.
    Chain,
    /// Impacts look up a table of chain impacts over impact speeds (`model.map_points` speeds in
    /// `model.map_speed_range`), computed once before the run.
    Map,
    /// Impacts reverse the normal speed times a constant coefficient (`model.restitution`).
    Restitution,
    /// The map for every sphere, the live chain for the spheres in `output.trace_spheres`.
    #[default]
    Auto,
}

impl Fidelity {
    /// Every fidelity's name, as in scene files and on the command line.
    pub const NAMES: [&'static str; 4] = ["chain", "map", "restitution", "auto"];

    /// Lower-case name, as in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Fidelity::Chain => "chain",
            Fidelity::Map => "map",
            Fidelity::Restitution => "restitution",
            Fidelity::Auto => "auto",
        }
    }
}

impl std::str::FromStr for Fidelity {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "chain" => Ok(Fidelity::Chain),
            "map" => Ok(Fidelity::Map),
            "restitution" => Ok(Fidelity::Restitution),
            "auto" => Ok(Fidelity::Auto),
            _ => Err(format!("one of {:?}", Self::NAMES)),
        }
    }
}

/// A whole scene: the `[table]`s of a scene file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scene {
    /// Simulated time [s], in [1e-6, 1e5] ([`DURATION_RANGE`]).
    pub duration: f64,
    /// Time step of the rigid-body world (rapier) [s], in [1e-6, 1e-2].
    pub world_step: f64,
    /// Seed of the spawn placement and of every random draw of the run [-].
    pub seed: u64,
    /// 3, or 2: the y translation is locked (a side view in the x-z plane) [-].
    pub dimensions: u8,
    /// Gravitational acceleration g [m/s^2], in (0, 1000]: the flights' and the chain's.
    pub gravity: f64,
    /// How impacts are computed.
    pub fidelity: Fidelity,
    /// The plate (`[plate]`).
    pub plate: Plate,
    /// The sphere every body is (`[sphere]`); defaults are the paper's sphere.
    pub sphere: Sphere,
    /// Explicitly placed spheres (`[[spheres]]`), ids 0.. in file order.
    pub spheres: Vec<SphereSpec>,
    /// Spheres spawned at random (`[spawn]`), ids following the explicit ones.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spawn: Option<Spawn>,
    /// The chain model's parameters and the impact levels' settings (`[model]`).
    pub model: Model,
    /// Tangential kicks of the hot plate (`[kicks]`).
    pub kicks: Kicks,
    /// Sphere-sphere contacts (`[contact]`).
    pub contact: SphereContact,
    /// Spheres that shrink as they boil off and may fracture (`[ageing]`); off when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ageing: Option<Ageing>,
    /// What is recorded and where (`[output]`).
    pub output: Output,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            duration: 10.0,
            world_step: 1e-3,
            seed: 1,
            dimensions: 3,
            gravity: STANDARD_GRAVITY,
            fidelity: Fidelity::Auto,
            plate: Plate::default(),
            sphere: Sphere::default(),
            spheres: Vec::new(),
            spawn: None,
            model: Model::default(),
            kicks: Kicks::default(),
            contact: SphereContact::default(),
            ageing: None,
            output: Output::default(),
        }
    }
}

/// One explicitly placed sphere (`[[spheres]]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereSpec {
    /// x, y (horizontal) of the centre and z, the height of the sphere's bottom above the plate
    /// surface below its centre [m]; required; z in [0, 100].
    pub position: [f64; 3],
    /// Initial velocity [m/s], each component within +-100; default at rest.
    #[serde(default)]
    pub velocity: [f64; 3],
}

impl Default for SphereSpec {
    fn default() -> Self {
        SphereSpec {
            position: [0.0; 3],
            velocity: [0.0; 3],
        }
    }
}

impl SphereSpec {
    /// Centre of the sphere [m] (z = bottom height + radius + plate surface height).
    pub fn centre(&self, plate: &Plate, radius: f64) -> [f64; 3] {
        let [x, y, z] = self.position;
        [x, y, z + radius + plate.surface_height(x, y)]
    }

    /// The fastest this start can reach the plate in gravity `g` [m/s]: sqrt(|v|^2 + 2 g z),
    /// from the energy (the normal impact speed is at most this).
    pub fn reach(&self, g: f64) -> f64 {
        (self.velocity.iter().map(|v| v * v).sum::<f64>() + 2.0 * g * self.position[2].max(0.0))
            .sqrt()
    }
}

/// Spheres spawned at random (`[spawn]`), placed without overlap from the scene's seed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spawn {
    /// Number of spheres [-], in [1, 100000]; required.
    pub count: usize,
    /// x_min, x_max, y_min, y_max of the centres [m]; required; inside the plate (with the
    /// sphere's radius). In 2 dimensions y_min = y_max = 0.
    pub region: [f64; 4],
    /// Least and greatest height of the sphere's bottom above the plate surface [m], drawn
    /// uniformly; required; 0 < min <= max <= 10.
    pub drop_height: [f64; 2],
    /// Largest horizontal speed [m/s], in [0, 100]; direction and magnitude in [0, speed] drawn
    /// uniformly; default 0.
    #[serde(default)]
    pub speed: f64,
}

impl Default for Spawn {
    fn default() -> Self {
        Spawn {
            count: 1,
            region: [0.0; 4],
            drop_height: [0.02, 0.02],
            speed: 0.0,
        }
    }
}

/// The chain model's parameters for the live (`chain`) and tabulated (`map`) impacts, and the
/// settings of the other levels (`[model]`). Defaults are the paper's; the keys are the chain
/// parameters' names ([`ChainParams`]), which the command line's flags also use.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Model {
    /// Number of masses N [-], in [3, 100000]; default 201.
    pub n: usize,
    /// Neo-Hookean spring constant kappa [N]; default 0.6.
    pub kappa: f64,
    /// Vapour pressure build-up rate alpha [Pa/s]; default 1.5e8.
    pub alpha: f64,
    /// Vapour escape time tau [s]; default 5e-5.
    pub tau: f64,
    /// Trap height l* [m]; default 50e-6.
    pub trap_height: f64,
    /// Surface penalty stiffness as a multiple of kappa/delta [-]; default 1e5.
    pub ks_factor: f64,
    /// Surface penalty damping beta_s [N s/m]; default 500.
    pub beta_s: f64,
    /// Law of the area the vapour pushes on; default `"plane_cut"`.
    pub contact_area: ContactArea,
    /// Stepper of the chain; default implicit.
    pub stepper: Stepper,
    /// How the chain's steps are chosen when `dt` is left out; default fixed (README, "Time steps").
    pub policy: StepPolicy,
    /// Chain time step [s], in [1e-12, 1e-3]; left out: automatic.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Accuracy target of the chain's steps: the relative error of the rebound height [-], in
    /// [1e-6, 0.1].
    pub accuracy: f64,
    /// Constant coefficient of restitution for fidelity `restitution` [-], in [0, 1.5].
    pub restitution: f64,
    /// Impact speeds tabulated for fidelity `map` [-], in [4, 10000].
    pub map_points: usize,
    /// Least and greatest tabulated impact speed [m/s]; 1e-4 <= min < max <= 50.
    pub map_speed_range: [f64; 2],
}

impl Default for Model {
    fn default() -> Self {
        let p = ChainParams::default();
        let num = Numerics::default();
        Model {
            n: p.n,
            kappa: p.kappa,
            alpha: p.alpha,
            tau: p.tau,
            trap_height: p.trap_height,
            ks_factor: p.ks_factor,
            beta_s: p.beta_s,
            contact_area: p.contact_area,
            stepper: num.stepper,
            policy: num.policy,
            dt: num.dt,
            accuracy: num.accuracy,
            restitution: 0.92,
            map_points: 200,
            map_speed_range: [0.02, 3.0],
        }
    }
}

impl Model {
    /// The chain model's parameters for `sphere` under gravity `gravity` [m/s^2].
    pub fn chain_params(&self, sphere: &Sphere, gravity: f64) -> ChainParams {
        ChainParams {
            sphere: *sphere,
            n: self.n,
            kappa: self.kappa,
            ks_factor: self.ks_factor,
            beta_s: self.beta_s,
            trap_height: self.trap_height,
            alpha: self.alpha,
            tau: self.tau,
            gravity,
            contact_area: self.contact_area,
        }
    }

    /// The chain's stepper, step policy, time step and accuracy target.
    pub fn numerics(&self) -> Numerics {
        Numerics {
            stepper: self.stepper,
            policy: self.policy,
            dt: self.dt,
            accuracy: self.accuracy,
        }
    }
}

/// Tangential kicks of the hot plate (`[kicks]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Kicks {
    /// Per-component standard deviation of the tangential kick as a fraction of the normal
    /// release speed [-], in [0, 10]; hot plate only; default 0.2.
    pub fraction: f64,
    /// Share of the tangential velocity kept through an impact [-], in [0, 1]; default 0.8.
    pub retention: f64,
}

impl Default for Kicks {
    fn default() -> Self {
        Kicks {
            fraction: 0.2,
            retention: 0.8,
        }
    }
}

/// Sphere-sphere contacts (`[contact]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SphereContact {
    /// Coefficient of restitution between spheres [-], in [0, 1]; default 0.5.
    pub restitution: f64,
    /// Friction coefficient between spheres [-], in [0, 10]; default 0.3.
    pub friction: f64,
}

impl Default for SphereContact {
    fn default() -> Self {
        SphereContact {
            restitution: 0.5,
            friction: 0.3,
        }
    }
}

/// Ageing spheres (`[ageing]`): each impact on a hot plate boils off a fixed mass, and the
/// sphere's diameter and chain follow at constant density ([`ChainParams::with_mass`]);
/// optionally an empirical fracture hazard ends a sphere's bouncing. Off when the table is
/// absent.
///
/// [`ChainParams::with_mass`]: leidenfrost_model::chain::ChainParams::with_mass
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ageing {
    /// Mass boiled off by each impact on a hot plate [kg], in [0, 1e-2 x sphere.mass]; default
    /// the paper's 1.5e-7 (Fig. 2d: 1.0 mg/s, ~150 ug per impact).
    pub mass_loss: f64,
    /// Share of its initial mass below which a sphere has boiled away and leaves the plate [-],
    /// in [0.05, 0.99]; default 0.5. A cut-off of the model (the maps end there), not physics.
    pub min_mass_fraction: f64,
    /// Masses the response map is tabulated at, evenly from `min_mass_fraction` to 1 of the
    /// initial mass (map fidelity) [-], in [2, 64]; default 5.
    pub map_masses: usize,
    /// Mean number of impacts before a sphere fractures: each impact fractures it with
    /// probability 1 / this, so lifetimes in impacts are geometric with this mean [-], in
    /// [1, 1e12]. Not physics we model (the paper's cause of death); absent: never.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fracture_mean_impacts: Option<f64>,
}

impl Default for Ageing {
    fn default() -> Self {
        Ageing {
            mass_loss: leidenfrost_model::bounce::PAPER_MASS_LOSS,
            min_mass_fraction: 0.5,
            map_masses: 5,
            fracture_mean_impacts: None,
        }
    }
}

impl Ageing {
    /// The tabulated masses [kg] for a sphere of initial `mass` [kg], increasing.
    pub fn map_masses(&self, mass: f64) -> Vec<f64> {
        let lo = self.min_mass_fraction * mass;
        let n = self.map_masses.max(2);
        (0..n)
            .map(|k| {
                if k + 1 == n {
                    mass
                } else {
                    lo + (mass - lo) * k as f64 / (n - 1) as f64
                }
            })
            .collect()
    }
}

/// What is recorded and where (`[output]`). Paths are relative to the current directory; the
/// command line's flags override them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Interval between recorded frames of the tracks [s], in [1e-5, 1]; default 1/120 (video).
    pub track_interval: f64,
    /// Ids of the spheres whose chain gap and pressure are recorded (chain fidelity) [-];
    /// default none.
    pub trace_spheres: Vec<usize>,
    /// Tracks CSV (every sphere's position and velocity at each frame).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tracks: Option<String>,
    /// Impacts CSV (one row per impact).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub impacts: Option<String>,
    /// Rerun recording (.rrd).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rrd: Option<String>,
    /// PNG figure.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plot: Option<String>,
    /// Deaths CSV (one row per sphere that stopped bouncing: fracture, boiled away, lost).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub deaths: Option<String>,
    /// PNG figure of the spheres still bouncing against time (Fig. 1b).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub survival_plot: Option<String>,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            track_interval: 1.0 / 120.0,
            trace_spheres: Vec::new(),
            tracks: None,
            impacts: None,
            rrd: None,
            plot: None,
            deaths: None,
            survival_plot: None,
        }
    }
}

impl Scene {
    /// Checks every value and the placement of the spheres, as [`parse_scene`] does; messages
    /// name the key path only (there is no text to find lines in).
    pub fn validate(&self) -> Result<()> {
        self.check(&Locator::new("scene", "", None))
    }

    /// What the scene's response map is built from (map fidelity).
    pub fn map_spec(&self) -> crate::response::MapSpec {
        crate::response::MapSpec {
            params: self.model.chain_params(&self.sphere, self.gravity),
            hot: self.plate.hot,
            numerics: self.model.numerics(),
            points: self.model.map_points,
            speed_range: self.model.map_speed_range,
        }
    }

    /// The sphere masses the response map is tabulated at [kg]: the sphere's own, or with
    /// spheres that shrink on a hot plate, `ageing.map_masses` of them down to
    /// `ageing.min_mass_fraction` of it.
    pub fn map_masses(&self) -> Vec<f64> {
        match self.ageing {
            Some(a) if a.mass_loss > 0.0 && self.plate.hot => a.map_masses(self.sphere.mass),
            _ => vec![self.sphere.mass],
        }
    }

    /// Number of spheres: the explicit ones plus the spawned ones.
    pub fn sphere_count(&self) -> usize {
        self.spheres.len() + self.spawn.map_or(0, |s| s.count)
    }

    /// Initial state of every sphere, by id: the explicit list followed by the spawned ones.
    ///
    /// # Panics
    ///
    /// If the spawned spheres cannot be placed, which [`load_scene`], [`parse_scene`] and
    /// [`Scene::validate`] refuse; see [`Scene::try_initial_spheres`].
    pub fn initial_spheres(&self) -> Vec<SphereSpec> {
        match self.try_initial_spheres() {
            Ok(spheres) => spheres,
            Err(e) => panic!("{e}"),
        }
    }

    /// Initial state of every sphere, by id: the explicit list followed by the spawned ones,
    /// placed by rejection sampling from [`Scene::seed`] (ChaCha8) without overlapping any
    /// sphere placed before. The same scene gives the same spheres.
    pub fn try_initial_spheres(&self) -> Result<Vec<SphereSpec>> {
        self.place(&Locator::new("scene", "", None))
    }

    /// Places the spawned spheres after the explicit ones.
    fn place(&self, loc: &Locator) -> Result<Vec<SphereSpec>> {
        let r = self.sphere.radius();
        let mut out = self.spheres.clone();
        let Some(spawn) = self.spawn else {
            return Ok(out);
        };
        let mut grid = Grid::new(self.sphere.diameter);
        for (k, s) in self.spheres.iter().enumerate() {
            grid.insert(k, s.centre(&self.plate, r));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let [x_min, x_max, y_min, y_max] = spawn.region;
        let [h_min, h_max] = spawn.drop_height;
        let planar = self.dimensions == 2;
        for placed in 0..spawn.count {
            let mut spot = None;
            for _ in 0..MAX_PLACEMENT_TRIES {
                let x = rng.random_range(x_min..=x_max);
                let y = if planar {
                    0.0
                } else {
                    rng.random_range(y_min..=y_max)
                };
                let z = rng.random_range(h_min..=h_max);
                let spec = SphereSpec {
                    position: [x, y, z],
                    velocity: [0.0; 3],
                };
                let c = spec.centre(&self.plate, r);
                if self.plate.holds(x, y, r) && grid.overlapping(c).is_none() {
                    spot = Some((spec, c));
                    break;
                }
            }
            let Some((mut spec, c)) = spot else {
                return Err(Error::invalid(
                    &loc.field("spawn.count"),
                    spawn.count,
                    &format!(
                        "at most {placed} spheres (besides the {} explicit ones) could be placed \
                         without overlap in spawn.region and spawn.drop_height: sphere {} found no \
                         room in {MAX_PLACEMENT_TRIES} tries; widen the region or the drop heights, \
                         or spawn fewer",
                        self.spheres.len(),
                        placed + 1
                    ),
                ));
            };
            if planar {
                spec.velocity[0] = rng.random_range(-spawn.speed..=spawn.speed);
            } else {
                let angle = rng.random_range(0.0..std::f64::consts::TAU);
                let speed = rng.random_range(0.0..=spawn.speed);
                spec.velocity[0] = speed * angle.cos();
                spec.velocity[1] = speed * angle.sin();
            }
            grid.insert(out.len(), c);
            out.push(spec);
        }
        Ok(out)
    }

    /// Validation: every range, then the spheres' placement.
    fn check(&self, loc: &Locator) -> Result<()> {
        // The count first: every later check is per sphere.
        let count = self.sphere_count();
        if count > MAX_SPHERES {
            // Blame what was written: the explicit spheres alone, or the spawn beside them.
            let (key, value) = match self.spawn {
                Some(s) => (
                    "spawn.count",
                    format!("{} (with {} [[spheres]])", s.count, self.spheres.len()),
                ),
                None => (
                    "spheres",
                    format!("{} [[spheres]] entries", self.spheres.len()),
                ),
            };
            return Err(Error::invalid(
                &loc.field(key),
                value,
                &format!("at most {MAX_SPHERES} spheres in all, explicit and spawned"),
            ));
        }
        // serde fills fixed-size arrays from the first elements and ignores the rest.
        let mut arrays = vec![
            ("spawn.region".to_string(), 4),
            ("spawn.drop_height".to_string(), 2),
            ("model.map_speed_range".to_string(), 2),
        ];
        for k in 0..self.spheres.len() {
            arrays.push((format!("spheres[{k}].position"), 3));
            arrays.push((format!("spheres[{k}].velocity"), 3));
        }
        for (path, len) in &arrays {
            loc.array_len(path, *len)?;
        }
        if self.seed > i64::MAX as u64 {
            return Err(Error::invalid(
                &loc.field("seed"),
                self.seed,
                &format!("[0, {}] (2^63 - 1)", i64::MAX),
            ));
        }
        check_duration(self.duration).map_err(|e| loc.locate(e, |f| f.to_string()))?;
        loc.range("world_step", self.world_step, 1e-6, 1e-2)?;
        leidenfrost_model::chain::check_gravity(self.gravity)
            .map_err(|e| loc.locate(e, |f| f.to_string()))?;
        if self.dimensions != 2 && self.dimensions != 3 {
            return Err(Error::invalid(
                &loc.field("dimensions"),
                self.dimensions,
                "2 or 3",
            ));
        }
        let planar = self.dimensions == 2;

        let plate = &self.plate;
        loc.range("plate.radius", plate.radius, 0.02, 10.0)?;
        loc.range("plate.rim_height", plate.rim_height, 0.0, 1.0)?;
        if plate.shape == PlateShape::Dish {
            loc.range(
                "plate.radius_of_curvature",
                plate.radius_of_curvature,
                0.05,
                1e3,
            )?;
            if plate.radius >= plate.radius_of_curvature {
                return Err(Error::invalid(
                    &loc.field("plate.radius"),
                    plate.radius,
                    &format!(
                        "below plate.radius_of_curvature = {} m for a dish",
                        plate.radius_of_curvature
                    ),
                ));
            }
        }

        self.sphere
            .validate()
            .map_err(|e| loc.locate(e, |f| format!("sphere.{f}")))?;

        // The chain's own checks name its parameters, which are the [model] keys.
        let model = &self.model;
        model
            .chain_params(&self.sphere, self.gravity)
            .validate()
            .map_err(|e| loc.locate(e, |f| format!("model.{f}")))?;
        model
            .numerics()
            .validate()
            .map_err(|e| loc.locate(e, |f| format!("model.{f}")))?;
        loc.range("model.restitution", model.restitution, 0.0, 1.5)?;
        loc.count("model.map_points", model.map_points as u64, 4, 10_000)?;
        let [v_min, v_max] = model.map_speed_range;
        if !(v_min.is_finite()
            && v_max.is_finite()
            && v_min >= 1e-4
            && v_min < v_max
            && v_max <= MAX_IMPACT_SPEED)
        {
            return Err(Error::invalid(
                &loc.field("model.map_speed_range"),
                format!("{:?}", model.map_speed_range),
                &format!("[min, max] with 1e-4 <= min < max <= {MAX_IMPACT_SPEED} m/s"),
            ));
        }

        loc.range("kicks.fraction", self.kicks.fraction, 0.0, 10.0)?;
        loc.range("kicks.retention", self.kicks.retention, 0.0, 1.0)?;
        loc.range("contact.restitution", self.contact.restitution, 0.0, 1.0)?;
        loc.range("contact.friction", self.contact.friction, 0.0, 10.0)?;
        if let Some(a) = &self.ageing {
            loc.range(
                "ageing.mass_loss",
                a.mass_loss,
                0.0,
                1e-2 * self.sphere.mass,
            )?;
            loc.range("ageing.min_mass_fraction", a.min_mass_fraction, 0.05, 0.99)?;
            loc.count("ageing.map_masses", a.map_masses as u64, 2, 64)?;
            if let Some(k) = a.fracture_mean_impacts {
                loc.range("ageing.fracture_mean_impacts", k, 1.0, 1e12)?;
            }
        }

        let out = &self.output;
        loc.range("output.track_interval", out.track_interval, 1e-5, 1.0)?;
        for (key, path) in [
            ("output.tracks", &out.tracks),
            ("output.impacts", &out.impacts),
            ("output.rrd", &out.rrd),
            ("output.plot", &out.plot),
            ("output.deaths", &out.deaths),
            ("output.survival_plot", &out.survival_plot),
        ] {
            if path.as_deref().is_some_and(|p| p.trim().is_empty()) {
                return Err(Error::invalid(&loc.field(key), "\"\"", "a file path"));
            }
        }

        let r = self.sphere.radius();
        for (k, s) in self.spheres.iter().enumerate() {
            let key = format!("spheres[{k}].position");
            let [x, y, z] = s.position;
            if !(s.position.iter().all(|v| v.is_finite()) && (0.0..=100.0).contains(&z)) {
                return Err(Error::invalid(
                    &loc.field(&key),
                    format!("{:?}", s.position),
                    "[x, y, z] [m], finite, with the bottom's height z in [0, 100]",
                ));
            }
            if planar && y != 0.0 {
                return Err(Error::invalid(
                    &loc.field(&key),
                    format!("{:?}", s.position),
                    "y = 0 in 2 dimensions",
                ));
            }
            if !plate.holds(x, y, r) {
                return Err(Error::invalid(
                    &loc.field(&key),
                    format!("{:?}", s.position),
                    &format!("inside the plate: {}", plate.holds_words(r)),
                ));
            }
            let vkey = format!("spheres[{k}].velocity");
            if !s.velocity.iter().all(|v| v.is_finite() && v.abs() <= 100.0) {
                return Err(Error::invalid(
                    &loc.field(&vkey),
                    format!("{:?}", s.velocity),
                    "each component within [-100, 100] m/s",
                ));
            }
            // The chain takes impacts up to MAX_IMPACT_SPEED: refuse a start that reaches the
            // plate faster (energy: |v|^2 + 2 g z), here and not at the first impact.
            let reach = s.reach(self.gravity);
            if reach > MAX_IMPACT_SPEED {
                let (key, value) = if s.velocity.iter().any(|v| *v != 0.0) {
                    (&vkey, s.velocity)
                } else {
                    (&key, s.position)
                };
                return Err(Error::invalid(
                    &loc.field(key),
                    format!("{value:?}"),
                    &format!(
                        "a start that reaches the plate at most at {MAX_IMPACT_SPEED} m/s \
                         (sqrt(|v|^2 + 2 g z) = {reach:.1} m/s; the chain model's range)"
                    ),
                ));
            }
            if planar && s.velocity[1] != 0.0 {
                return Err(Error::invalid(
                    &loc.field(&vkey),
                    format!("{:?}", s.velocity),
                    "y component 0 in 2 dimensions",
                ));
            }
        }
        let mut grid = Grid::new(self.sphere.diameter);
        for (k, s) in self.spheres.iter().enumerate() {
            let c = s.centre(plate, r);
            if let Some((j, distance)) = grid.overlapping(c) {
                return Err(Error::invalid(
                    &loc.field(&format!("spheres[{k}].position")),
                    format!(
                        "{:?} (centre distance {distance:.4e} m to spheres[{j}], {})",
                        s.position,
                        loc.field(&format!("spheres[{j}].position"))
                    ),
                    &format!(
                        "no overlap: spheres[{k}] and spheres[{j}] need a centre distance >= the \
                         diameter {} m",
                        self.sphere.diameter
                    ),
                ));
            }
            grid.insert(k, c);
        }

        if let Some(spawn) = &self.spawn {
            loc.count("spawn.count", spawn.count as u64, 1, MAX_SPHERES as u64)?;
            let [x_min, x_max, y_min, y_max] = spawn.region;
            let region_ok = spawn.region.iter().all(|v| v.is_finite())
                && x_min <= x_max
                && y_min <= y_max
                && (!planar || (y_min == 0.0 && y_max == 0.0));
            if !region_ok {
                return Err(Error::invalid(
                    &loc.field("spawn.region"),
                    format!("{:?}", spawn.region),
                    if planar {
                        "[x_min, x_max, 0, 0] [m] with x_min <= x_max (2 dimensions: y_min = y_max = 0)"
                    } else {
                        "[x_min, x_max, y_min, y_max] [m] with x_min <= x_max and y_min <= y_max"
                    },
                ));
            }
            // The farthest points of a rectangle from the centre are its corners.
            let far_x = x_min.abs().max(x_max.abs());
            let far_y = y_min.abs().max(y_max.abs());
            if !plate.holds(far_x, far_y, r) {
                return Err(Error::invalid(
                    &loc.field("spawn.region"),
                    format!("{:?}", spawn.region),
                    &format!("inside the plate at every corner: {}", plate.holds_words(r)),
                ));
            }
            let [h_min, h_max] = spawn.drop_height;
            if !(h_min.is_finite()
                && h_max.is_finite()
                && h_min > 0.0
                && h_min <= h_max
                && h_max <= 10.0)
            {
                return Err(Error::invalid(
                    &loc.field("spawn.drop_height"),
                    format!("{:?}", spawn.drop_height),
                    "[min, max] [m] with 0 < min <= max <= 10",
                ));
            }
            loc.range("spawn.speed", spawn.speed, 0.0, 100.0)?;
            let reach = (spawn.speed.powi(2) + 2.0 * self.gravity * h_max).sqrt();
            if reach > MAX_IMPACT_SPEED {
                return Err(Error::invalid(
                    &loc.field("spawn.speed"),
                    spawn.speed,
                    &format!(
                        "a spawn that reaches the plate at most at {MAX_IMPACT_SPEED} m/s \
                         (sqrt(speed^2 + 2 g drop_height) = {reach:.1} m/s)"
                    ),
                ));
            }
        }

        let count = self.sphere_count();
        if count == 0 {
            return Err(Error::invalid(
                &loc.field("spheres"),
                "no sphere",
                "at least one [[spheres]] entry or a [spawn] table",
            ));
        }
        self.place(loc)?;

        for (i, &id) in self.output.trace_spheres.iter().enumerate() {
            if id >= count {
                return Err(Error::invalid(
                    &loc.field(&format!("output.trace_spheres[{i}]")),
                    id,
                    &format!("a sphere id in [0, {}]", count - 1),
                ));
            }
        }
        Ok(())
    }
}

/// Uniform grid of sphere centres for overlap queries (cell = one diameter).
struct Grid {
    diameter: f64,
    cells: HashMap<[i64; 3], Vec<(usize, [f64; 3])>>,
}

impl Grid {
    fn new(diameter: f64) -> Self {
        Grid {
            diameter,
            cells: HashMap::new(),
        }
    }

    fn cell(&self, c: [f64; 3]) -> [i64; 3] {
        c.map(|v| (v / self.diameter).floor() as i64)
    }

    fn insert(&mut self, id: usize, c: [f64; 3]) {
        self.cells.entry(self.cell(c)).or_default().push((id, c));
    }

    /// The lowest id among spheres whose centre is closer than a diameter to `c`, with the
    /// distance [m].
    fn overlapping(&self, c: [f64; 3]) -> Option<(usize, f64)> {
        let [i, j, k] = self.cell(c);
        let mut found: Option<(usize, f64)> = None;
        for di in -1..=1 {
            for dj in -1..=1 {
                for dk in -1..=1 {
                    let Some(list) = self.cells.get(&[i + di, j + dj, k + dk]) else {
                        continue;
                    };
                    for &(id, o) in list {
                        let d =
                            ((c[0] - o[0]).powi(2) + (c[1] - o[1]).powi(2) + (c[2] - o[2]).powi(2))
                                .sqrt();
                        if d < self.diameter && found.is_none_or(|(f, _)| id < f) {
                            found = Some((id, d));
                        }
                    }
                }
            }
        }
        found
    }
}

/// Finds the line of a key path in the scene's text and builds the messages' field names.
struct Locator<'a> {
    source: &'a str,
    text: &'a str,
    /// The parsed document with spans; `None` when the text did not parse (or there is none).
    tree: Option<DeTable<'a>>,
}

/// One segment of a key path: a key and an optional array index (`spheres[2]`).
fn segment(seg: &str) -> (&str, Option<usize>) {
    if let Some(open) = seg.find('[')
        && let Some(index) = seg[open + 1..]
            .strip_suffix(']')
            .and_then(|i| i.parse().ok())
    {
        return (&seg[..open], Some(index));
    }
    (seg, None)
}

impl<'a> Locator<'a> {
    fn new(source: &'a str, text: &'a str, tree: Option<DeTable<'a>>) -> Self {
        Locator { source, text, tree }
    }

    /// 1-based line of byte `offset`.
    fn line(&self, offset: usize) -> usize {
        let end = offset.min(self.text.len());
        self.text.as_bytes()[..end]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    /// Where `path` (`plate.radius`, `spheres[2].position`, `output.trace_spheres[1]`) is
    /// written: the offset of its key (an array element's own offset), and whether the whole
    /// path was found (if not, the offset of its deepest written ancestor).
    fn find(&self, path: &str) -> Option<(usize, bool)> {
        let tree = self.tree.as_ref()?;
        let mut table = tree;
        let mut best = None;
        let segs: Vec<&str> = path.split('.').collect();
        for (n, seg) in segs.iter().enumerate() {
            let (name, index) = segment(seg);
            let Some((key, mut value)) = table.get_key_value(name) else {
                return best.map(|b| (b, false));
            };
            best = Some(key.span().start);
            if let Some(i) = index {
                let Some(element) = value.get_ref().as_array().and_then(|a| a.get(i)) else {
                    return best.map(|b| (b, false));
                };
                best = Some(element_start(self.text, name, i, element));
                value = element;
            }
            if n + 1 == segs.len() {
                return best.map(|b| (b, true));
            }
            let Some(t) = value.get_ref().as_table() else {
                return best.map(|b| (b, false));
            };
            table = t;
        }
        best.map(|b| (b, true))
    }

    /// The field name for messages: `source line L: path`; a key left out is named at its
    /// deepest written table (or line 1) with "(not given)".
    fn field(&self, path: &str) -> String {
        if self.tree.is_none() {
            return format!("{}: {path}", self.source);
        }
        match self.find(path) {
            Some((offset, true)) => format!("{} line {}: {path}", self.source, self.line(offset)),
            Some((offset, false)) => format!(
                "{} line {}: {path} (not given)",
                self.source,
                self.line(offset)
            ),
            None => format!("{} line 1: {path} (not given)", self.source),
        }
    }

    /// The array written at `path`, if any, has `len` elements; else an error naming `path`.
    fn array_len(&self, path: &str, len: usize) -> Result<()> {
        let Some(tree) = self.tree.as_ref() else {
            return Ok(());
        };
        let mut value: Option<&Spanned<DeValue>> = None;
        let mut table = tree;
        for seg in path.split('.') {
            let (name, index) = segment(seg);
            let Some(v) = table.get(name) else {
                return Ok(());
            };
            let v = match index {
                Some(i) => match v.get_ref().as_array().and_then(|a| a.get(i)) {
                    Some(e) => e,
                    None => return Ok(()),
                },
                None => v,
            };
            value = Some(v);
            if let Some(t) = v.get_ref().as_table() {
                table = t;
            }
        }
        match value.and_then(|v| v.get_ref().as_array()) {
            Some(a) if a.len() != len => Err(Error::invalid(
                &self.field(path),
                format!("an array of {}", a.len()),
                &format!("an array of exactly {len} numbers"),
            )),
            _ => Ok(()),
        }
    }

    /// `value` in [lo, hi], else an error naming `path` and its line.
    fn range(&self, path: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
        if value.is_finite() && value >= lo && value <= hi {
            Ok(())
        } else {
            Err(Error::invalid(
                &self.field(path),
                value,
                &format!("[{lo:e}, {hi:e}]"),
            ))
        }
    }

    /// `value` in [lo, hi] (a count), else an error naming `path` and its line.
    fn count(&self, path: &str, value: u64, lo: u64, hi: u64) -> Result<()> {
        leidenfrost_model::error::check_count(path, value, lo, hi)
            .map_err(|e| self.locate(e, |f| f.to_string()))
    }

    /// Places the error of a library check of a parameter at its scene key: the key path
    /// `key(field)` (the library names the parameter as the scene does) with its line.
    fn locate(&self, e: Error, key: impl Fn(&str) -> String) -> Error {
        match e {
            Error::InvalidParameter {
                field,
                value,
                range,
            }
            | Error::InvalidKey {
                key: field,
                value,
                range,
            } => Error::InvalidParameter {
                field: self.field(&key(&field)),
                value,
                range,
            },
            other => other,
        }
    }

    /// A TOML syntax or type error as an [`Error::InvalidParameter`] naming the line and, where
    /// the error's position is inside a key or its value, the key path.
    fn toml_error(&self, e: &toml::de::Error) -> Error {
        let message = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
        let field = match e.span() {
            Some(span) => {
                let line = self.line(span.start);
                let path = match &self.tree {
                    Some(t) => path_at(t, &span),
                    // The text did not parse (a duplicate key, a syntax error): the key is
                    // read from the line the error is on.
                    None => key_on_line(self.text, span.start),
                };
                match path {
                    Some(path) => format!("{} line {line}: {path}", self.source),
                    None => format!("{} line {line}", self.source),
                }
            }
            None => self.source.to_string(),
        };
        Error::invalid(&field, message, SCHEMA)
    }
}

/// Start of element `i` of the array `name`. An array of tables' element starts at its `[[name]]`
/// header: the `i`-th such header in the text when the element's own span does not say.
fn element_start(text: &str, name: &str, i: usize, element: &Spanned<DeValue>) -> usize {
    let span = element.span();
    if element.get_ref().is_table() && span.is_empty() {
        let mut seen = 0;
        let mut offset = 0;
        for line in text.split_inclusive('\n') {
            let t = line.trim_start();
            if let Some(rest) = t.strip_prefix("[[")
                && rest.split("]]").next().map(str::trim) == Some(name)
            {
                if seen == i {
                    return offset + (line.len() - t.len());
                }
                seen += 1;
            }
            offset += line.len();
        }
    }
    span.start
}

/// The key path written on the line holding byte `at` of `text`, read from the text itself
/// (for text that did not parse): a table header's name, or the key before `=` prefixed by
/// the header above it. `None` on a line with neither.
fn key_on_line(text: &str, at: usize) -> Option<String> {
    let at = at.min(text.len());
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let end = text[at..].find('\n').map_or(text.len(), |i| at + i);
    let header = |line: &str| -> Option<String> {
        let t = line.trim();
        let inner = t.strip_prefix("[[").and_then(|r| r.split("]]").next());
        let inner = inner.or_else(|| t.strip_prefix('[').and_then(|r| r.split(']').next()))?;
        Some(inner.trim().to_string()).filter(|n| !n.is_empty())
    };
    let line = &text[start..end];
    if line.trim_start().starts_with('[') {
        return header(line);
    }
    let key = line.split('=').next()?.trim();
    let bare = |k: &str| {
        !k.is_empty()
            && k.chars().all(|c| {
                c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '"' | '\'' | ' ')
            })
    };
    if !line.contains('=') || !bare(key) {
        return None;
    }
    let key: String = key
        .split('.')
        .map(|p| p.trim().trim_matches(|c| c == '"' || c == '\''))
        .collect::<Vec<_>>()
        .join(".");
    let table = text[..start]
        .lines()
        .rev()
        .find(|l| l.trim_start().starts_with('['))
        .and_then(header);
    Some(match table {
        Some(t) => format!("{t}.{key}"),
        None => key,
    })
}

/// The deepest key path whose key or value span holds `span.start`.
fn path_at(table: &DeTable, span: &Range<usize>) -> Option<String> {
    let at = span.start;
    let holds = |r: Range<usize>| r.start <= at && (at < r.end || (r.is_empty() && at == r.start));
    for (key, value) in table.iter() {
        let name = key.get_ref().to_string();
        if holds(key.span()) {
            return Some(name);
        }
        match value.get_ref() {
            DeValue::Table(t) => {
                if let Some(inner) = path_at(t, span) {
                    return Some(format!("{name}.{inner}"));
                }
            }
            DeValue::Array(a) => {
                for (i, element) in a.iter().enumerate() {
                    if let DeValue::Table(t) = element.get_ref()
                        && let Some(inner) = path_at(t, span)
                    {
                        return Some(format!("{name}[{i}].{inner}"));
                    }
                    if holds(element.span()) {
                        return Some(format!("{name}[{i}]"));
                    }
                }
                if holds(value.span()) {
                    return Some(name);
                }
            }
            _ => {
                if holds(value.span()) {
                    return Some(name);
                }
            }
        }
    }
    None
}
