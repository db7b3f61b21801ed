//! The plate: its shape and temperature as a scene gives them, and its geometry: the gap of a
//! sphere to it and the local normal (parry3d point projection), its surface height, the rim
//! wall. One type serves the scene, the world, the recording and the figures.
//!
//! The flat plate is the half-space z <= 0 (the gap of a sphere is z - r, written out); the dish
//! (the paper's curved plate) is the inside of a parry3d `Ball` of the radius of curvature
//! centred above the plate's centre, so its surface is z = R - sqrt(R^2 - x^2 - y^2). Queries run in rapier's f32 (a
//! resolution of ~0.06 um at 0.8 m); the world keeps its own state in f64.

use parry3d::math::{Pose, Vector};
use parry3d::query::PointQuery;
use parry3d::shape::Ball;
use serde::{Deserialize, Serialize};

/// Shape of the plate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlateShape {
    /// A flat square of half-side `radius`.
    #[default]
    Flat,
    /// A spherical dish (concave up) of radius of curvature `radius_of_curvature`, cut at the
    /// rim radius `radius` seen from above.
    Dish,
}

/// The plate (a scene's `[plate]`). Its surface passes through the origin at its centre; z is up.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Plate {
    /// Flat or dish.
    pub shape: PlateShape,
    /// Radius of curvature of the dish [m], in [0.05, 1e3], larger than `radius`; the paper's
    /// curved plate: 0.819 m. Unused for a flat plate.
    pub radius_of_curvature: f64,
    /// Half-size of the plate seen from above [m], in [0.02, 10]: half the side of the square
    /// (flat), the rim radius (dish).
    pub radius: f64,
    /// Height of the rim wall around the plate [m], in [0, 1]; 0: no wall.
    pub rim_height: f64,
    /// Hot plate (215 C, the vapour law on) or cold (25 C).
    pub hot: bool,
}

impl Default for Plate {
    fn default() -> Self {
        Plate {
            shape: PlateShape::Flat,
            radius_of_curvature: 0.819,
            radius: 0.15,
            rim_height: 0.0,
            hot: true,
        }
    }
}

impl Plate {
    /// Radius of curvature of a dish [m]; `None` for a flat plate.
    pub fn curvature_radius(&self) -> Option<f64> {
        match self.shape {
            PlateShape::Flat => None,
            PlateShape::Dish => Some(self.radius_of_curvature),
        }
    }

    /// Whether a sphere of radius `r` [m] centred above (`x`, `y`) [m] lies inside the plate
    /// seen from above: |x|, |y| + r <= radius (flat), x^2 + y^2 <= (radius - r)^2 (dish).
    pub fn holds(&self, x: f64, y: f64, r: f64) -> bool {
        match self.shape {
            PlateShape::Flat => x.abs() + r <= self.radius && y.abs() + r <= self.radius,
            PlateShape::Dish => r <= self.radius && x * x + y * y <= (self.radius - r).powi(2),
        }
    }

    /// Words for [`Plate::holds`], for messages.
    pub(crate) fn holds_words(&self, r: f64) -> String {
        match self.shape {
            PlateShape::Flat => format!(
                "|x| + r <= plate.radius and |y| + r <= plate.radius (r = {r} m, plate.radius = {} m)",
                self.radius
            ),
            PlateShape::Dish => format!(
                "x^2 + y^2 <= (plate.radius - r)^2 (r = {r} m, plate.radius = {} m)",
                self.radius
            ),
        }
    }

    /// Height of the surface at (`x`, `y`) [m]: 0 on a flat plate, R_c - sqrt(R_c^2 - x^2 - y^2)
    /// in a dish (clamped at the sphere's equator beyond R_c).
    pub fn surface_height(&self, x: f64, y: f64) -> f64 {
        match self.curvature_radius() {
            None => 0.0,
            Some(r) => r - (r * r - x * x - y * y).max(0.0).sqrt(),
        }
    }

    /// Gap [m] between a sphere of radius `r` centred at `c` and the surface (negative when
    /// it overlaps), and the unit normal of the surface there, pointing away from the plate.
    pub(crate) fn gap_and_normal(&self, c: [f64; 3], r: f64) -> (f64, [f64; 3]) {
        let p = Vector::new(c[0] as f32, c[1] as f32, c[2] as f32);
        let (foot, n) = match self.curvature_radius() {
            // The half-space z <= 0: its projection is the foot (x, y, 0), so the gap is z - r
            // exactly; written out, as this runs for every sphere at every step.
            None => return (c[2] - r, [0.0, 0.0, 1.0]),
            Some(rc) if c[2] > 0.5 * rc => {
                // Far above the cap (no contact possible): the nearest point of the whole Ball
                // would be on its upper half, so measure down to the cap instead.
                let z = self.surface_height(c[0], c[1]);
                return (c[2] - z - r, [0.0, 0.0, 1.0]);
            }
            Some(rc) => {
                let bowl = Ball::new(rc as f32);
                let at = Pose::from_translation(Vector::new(0.0, 0.0, rc as f32));
                let foot = to_f64(bowl.project_point(&at, p, false).point);
                // The normal points from the surface towards the centre of curvature.
                let to_c = [-foot[0], -foot[1], rc - foot[2]];
                let len = (to_c[0].powi(2) + to_c[1].powi(2) + to_c[2].powi(2)).sqrt();
                (foot, [to_c[0] / len, to_c[1] / len, to_c[2] / len])
            }
        };
        let along = (c[0] - foot[0]) * n[0] + (c[1] - foot[1]) * n[1] + (c[2] - foot[2]) * n[2];
        (along - r, n)
    }

    /// Centre of a sphere of radius `r` near `c` moved along the local normal so that its gap
    /// to the surface is `gap` [m].
    pub fn place(&self, c: [f64; 3], r: f64, gap: f64) -> [f64; 3] {
        let (g, n) = self.gap_and_normal(c, r);
        let shift = gap - g;
        [
            c[0] + shift * n[0],
            c[1] + shift * n[1],
            c[2] + shift * n[2],
        ]
    }

    /// Whether the centre lies above the plate (not past its edge).
    pub fn covers(&self, c: [f64; 3]) -> bool {
        match self.curvature_radius() {
            None => c[0].abs() <= self.radius && c[1].abs() <= self.radius,
            Some(_) => c[0] * c[0] + c[1] * c[1] <= self.radius * self.radius,
        }
    }

    /// Whether a sphere of radius `r` at `c` is inside the rim wall (and below its top).
    pub(crate) fn inside_wall(&self, c: [f64; 3], r: f64) -> bool {
        let limit = self.radius - r + 1e-9;
        match self.curvature_radius() {
            None => c[0].abs() <= limit && c[1].abs() <= limit,
            Some(_) => c[0] * c[0] + c[1] * c[1] <= limit * limit,
        }
    }

    /// Keeps a sphere inside the rim wall: if it has crossed the wall (and is below its top),
    /// puts it back against the wall and reverses its outward horizontal velocity with
    /// restitution `e`. Returns whether it hit.
    pub(crate) fn rim_bounce(&self, c: &mut [f64; 3], v: &mut [f64; 3], r: f64, e: f64) -> bool {
        if self.rim_height <= 0.0 {
            return false;
        }
        let top = self
            .surface_height(c[0].clamp(-self.radius, self.radius), 0.0)
            .max(self.surface_height(0.0, c[1].clamp(-self.radius, self.radius)))
            + self.rim_height;
        if c[2] - r > top {
            return false;
        }
        let limit = self.radius - r;
        let mut hit = false;
        match self.curvature_radius() {
            None => {
                for k in 0..2 {
                    if c[k].abs() > limit {
                        c[k] = limit.copysign(c[k]);
                        if v[k] * c[k] > 0.0 {
                            v[k] *= -e;
                        }
                        hit = true;
                    }
                }
            }
            Some(_) => {
                let rho = (c[0] * c[0] + c[1] * c[1]).sqrt();
                if rho > limit {
                    let (ux, uy) = (c[0] / rho, c[1] / rho);
                    c[0] = ux * limit;
                    c[1] = uy * limit;
                    let vr = v[0] * ux + v[1] * uy;
                    if vr > 0.0 {
                        v[0] -= (1.0 + e) * vr * ux;
                        v[1] -= (1.0 + e) * vr * uy;
                    }
                    hit = true;
                }
            }
        }
        hit
    }
}

fn to_f64(v: Vector) -> [f64; 3] {
    [v.x as f64, v.y as f64, v.z as f64]
}
