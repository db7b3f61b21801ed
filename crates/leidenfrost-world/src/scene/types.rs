//! What a scene holds: its tables and keys, with their defaults and units.

use crate::plate::Plate;
use leidenfrost_model::chain::{ChainLaw, ChainParams, Numerics, StepPolicy, Stepper};
use leidenfrost_model::material::{ContactArea, STANDARD_GRAVITY, Sphere};
use serde::{Deserialize, Serialize};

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
/// settings of the other levels (`[model]`). The chain's keys are [`ChainLaw`]'s fields, with
/// its defaults (the paper's) and ranges, which the command line's flags also are. They are
/// written out here rather than `#[serde(flatten)]`ed: serde does not support `flatten` with
/// `deny_unknown_fields` (a misspelt key must be refused) and deserialises a flattened table
/// from a buffer, without the spans that name a wrong value's line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Model {
    /// Number of masses N [-] ([`ChainLaw::n`]).
    pub n: usize,
    /// Neo-Hookean spring constant kappa [N].
    pub kappa: f64,
    /// Vapour pressure build-up rate alpha [Pa/s].
    pub alpha: f64,
    /// Vapour escape time tau [s].
    pub tau: f64,
    /// Trap height l* [m].
    pub trap_height: f64,
    /// Surface penalty stiffness as a multiple of kappa/delta [-].
    pub ks_factor: f64,
    /// Surface penalty damping beta_s [N s/m].
    pub beta_s: f64,
    /// Law of the area the vapour pushes on.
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
        let p = ChainLaw::default();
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
        self.law().params(sphere, gravity)
    }

    /// The chain's own parameters: the `[model]` keys of [`ChainLaw`].
    pub fn law(&self) -> ChainLaw {
        ChainLaw {
            n: self.n,
            kappa: self.kappa,
            alpha: self.alpha,
            tau: self.tau,
            trap_height: self.trap_height,
            ks_factor: self.ks_factor,
            beta_s: self.beta_s,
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
