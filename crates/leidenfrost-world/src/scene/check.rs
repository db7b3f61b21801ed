//! The scene check: every range, then the feasibility of the spheres' placement. Each message
//! names the key path and its line ([`Locator`]).

use super::locate::Locator;
use super::place::Grid;
use super::{MAX_SPHERES, PlateShape, Scene, check_duration};
use leidenfrost_model::chain::MAX_IMPACT_SPEED;
use leidenfrost_model::error::{Error, Result};

impl Scene {
    /// Validation: every range, then the spheres' placement; the stages in this order, so the
    /// first refusal is the same whatever is wrong after it.
    pub(super) fn check(&self, loc: &Locator) -> Result<()> {
        self.check_sizes(loc)?;
        self.check_run(loc)?;
        self.check_plate(loc)?;
        self.check_model(loc)?;
        self.check_tables(loc)?;
        self.check_spheres(loc)?;
        self.check_spawn(loc)?;
        self.check_placement(loc)
    }

    /// The sphere count and the arrays' lengths, before anything per sphere.
    fn check_sizes(&self, loc: &Locator) -> Result<()> {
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
        Ok(())
    }

    /// The run's own keys: seed, duration, world step, gravity, dimensions.
    fn check_run(&self, loc: &Locator) -> Result<()> {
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
        Ok(())
    }

    /// The plate's size and shape.
    fn check_plate(&self, loc: &Locator) -> Result<()> {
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

        Ok(())
    }

    /// The sphere and the `[model]` table: the chain's parameters and numerics, the other levels' settings.
    fn check_model(&self, loc: &Locator) -> Result<()> {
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

        Ok(())
    }

    /// The `[kicks]`, `[contact]`, `[ageing]` and `[output]` tables.
    fn check_tables(&self, loc: &Locator) -> Result<()> {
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

        Ok(())
    }

    /// The explicit spheres: each start in range and on the plate, none overlapping another.
    fn check_spheres(&self, loc: &Locator) -> Result<()> {
        let planar = self.dimensions == 2;
        let plate = &self.plate;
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

        Ok(())
    }

    /// The `[spawn]` table: a region on the plate, drop heights and speeds the chain takes.
    fn check_spawn(&self, loc: &Locator) -> Result<()> {
        let planar = self.dimensions == 2;
        let plate = &self.plate;
        let r = self.sphere.radius();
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

        Ok(())
    }

    /// At least one sphere, all placed, and the traced ones among them.
    fn check_placement(&self, loc: &Locator) -> Result<()> {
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
