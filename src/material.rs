//! The sphere and Hertz's theory of its impact (Supplementary eqs. 1, 4, 5).

use crate::error::{Result, check_range};
use serde::{Deserialize, Serialize};

/// Gravitational acceleration used by the paper [m/s^2].
pub const G: f64 = 9.8;

/// A water-saturated hydrogel sphere. Defaults are the paper's spheres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Sphere {
    /// Diameter d [m].
    pub diameter: f64,
    /// Mass M [kg].
    pub mass: f64,
    /// Young's modulus Y [Pa].
    pub youngs_modulus: f64,
    /// Poisson ratio nu [-].
    pub poisson_ratio: f64,
}

impl Default for Sphere {
    fn default() -> Self {
        Sphere {
            diameter: 1.49e-2,
            mass: 1.75e-3,
            youngs_modulus: 5.0e4,
            poisson_ratio: 0.5,
        }
    }
}

impl Sphere {
    /// Refuses unphysical values, naming the field.
    pub fn validate(&self) -> Result<()> {
        check_range("diameter", self.diameter, 1e-6, 10.0)?;
        check_range("mass", self.mass, 1e-12, 1e3)?;
        check_range("youngs_modulus", self.youngs_modulus, 1.0, 1e12)?;
        check_range("poisson_ratio", self.poisson_ratio, 0.0, 0.5)?;
        Ok(())
    }

    /// Radius d/2 [m].
    pub fn radius(&self) -> f64 {
        0.5 * self.diameter
    }

    /// Hertz's stiffness of a sphere on a rigid flat, k1 = 4 Y sqrt(d/2) / (3 (1 - nu^2))
    /// [N/m^(3/2)]: F = k1 Delta^(3/2).
    pub fn hertz_k1(&self) -> f64 {
        4.0 * self.youngs_modulus * self.radius().sqrt()
            / (3.0 * (1.0 - self.poisson_ratio * self.poisson_ratio))
    }

    /// Eq. 1: force [N] of the sphere squeezed by `displacement` [m] between two rigid plates.
    pub fn squeeze_force(&self, displacement: f64) -> f64 {
        let nu2 = self.poisson_ratio * self.poisson_ratio;
        self.youngs_modulus * self.diameter.sqrt() / (3.0 * (1.0 - nu2))
            * displacement.max(0.0).powf(1.5)
    }

    /// Eq. 4: Hertz's peak impact force [N] for a drop from `drop_height` [m].
    pub fn hertz_peak_force(&self, drop_height: f64) -> f64 {
        self.hertz_k1().powf(0.4) * (2.5 * self.mass * G * drop_height).powf(0.6)
    }

    /// Eq. 5: Hertz's contact time [s], t_c = 3 (M/k1)^(2/5) (g H)^(-1/10).
    pub fn hertz_contact_time(&self, drop_height: f64) -> f64 {
        3.0 * (self.mass / self.hertz_k1()).powf(0.4) * (G * drop_height).powf(-0.1)
    }

    /// Hertz's mean force over contact [N]: the elastic impulse 2 M V over eq. 5's contact time.
    pub fn hertz_mean_force(&self, drop_height: f64) -> f64 {
        2.0 * self.mass * impact_speed(drop_height) / self.hertz_contact_time(drop_height)
    }

    /// Hertz's maximum compression [m]: (5 M V^2 / (4 k1))^(2/5).
    pub fn hertz_max_compression(&self, drop_height: f64) -> f64 {
        let v = impact_speed(drop_height);
        (1.25 * self.mass * v * v / self.hertz_k1()).powf(0.4)
    }

    /// Area [m^2] where a sphere whose centre is at height `centre_height` [m] above the plane
    /// y = 0 cuts that plane: pi ((d/2)^2 - y^2), zero once the centre is above d/2.
    ///
    /// The Supplementary Text writes pi[(d/2)^2 - (d/2 - Y_cm)^2], which is the full cross-section
    /// at first touch and jumps to zero just above it; the text's own words ("intersection area
    /// of a sphere ... located at the centre of mass with the plane") give this formula, used here.
    pub fn plane_cut_area(&self, centre_height: f64) -> f64 {
        let r = self.radius();
        let y = centre_height.clamp(0.0, r);
        std::f64::consts::PI * (r * r - y * y)
    }
}

/// Speed [m/s] after free fall from `drop_height` [m]: sqrt(2 g H).
pub fn impact_speed(drop_height: f64) -> f64 {
    (2.0 * G * drop_height.max(0.0)).sqrt()
}

/// Height [m] a ballistic flight reaches with upward speed `speed` [m/s]: V^2 / 2g.
pub fn flight_height(speed: f64) -> f64 {
    speed * speed / (2.0 * G)
}
