//! Scene files (TOML) of the many-sphere world: the plate, the spheres and where they start, the
//! fidelity of the impacts, the chain model's parameters, and the default outputs.
//!
//! Every table and every key is optional except where a sphere has to be placed: at least one
//! `[[spheres]]` entry (each with its `position`) or a `[spawn]` table (with `count`, `region` and
//! `drop_height`). The schema, units, defaults and ranges are documented in `docs/reference/scenes.md`.
//!
//! [`load_scene`] and [`parse_scene`] read, parse and validate a scene. Every refusal is an
//! [`Error::InvalidParameter`](leidenfrost_model::error::Error::InvalidParameter) whose field names the source, the line and the key path, e.g.
//! `scenes/x.toml line 12: plate.radius`, with the accepted range.
//!
//! The module's stages: `types` (what a scene holds, with its defaults), `check` (every range
//! and the placement's feasibility), `place` (the spawned spheres' positions) and `locate` (the
//! line and key path of every message).

mod check;
mod locate;
mod place;
mod types;

pub use crate::plate::{Plate, PlateShape};
pub use types::*;

use leidenfrost_model::error::Result;
use locate::Locator;
use std::path::Path;
use toml::de::DeTable;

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
const SCHEMA: &str = "a scene as documented in docs/reference/scenes.md";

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

    /// Where the centres move, for the track statistics: the plate less a sphere radius, with
    /// a wall if the plate has a rim.
    pub fn arena(&self) -> leidenfrost_tracks::Arena {
        let inner = self.plate.radius - self.sphere.radius();
        let wall = self.plate.rim_height > 0.0;
        match self.plate.shape {
            PlateShape::Flat => leidenfrost_tracks::Arena::Square { half: inner, wall },
            PlateShape::Dish => leidenfrost_tracks::Arena::Disc {
                radius: inner,
                wall,
            },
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
    pub(crate) fn try_initial_spheres(&self) -> Result<Vec<SphereSpec>> {
        self.place(&Locator::new("scene", "", None))
    }
}
