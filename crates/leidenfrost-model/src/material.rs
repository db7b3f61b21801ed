//! The sphere and Hertz's theory of its impact (Supplementary eqs. 1, 4, 5).

use crate::error::{Result, check_range};
use serde::{Deserialize, Serialize};

/// The paper's gravitational acceleration [m/s^2] (Supplementary Text: g = 9.8 m/s^2), the
/// default of every `gravity` parameter.
pub const STANDARD_GRAVITY: f64 = 9.8;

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

    /// Eq. 4: Hertz's peak force [N] of an impact at `speed` [m/s]:
    /// k1^(2/5) (5/4 M V^2)^(3/5), which is k1^(2/5) (5/2 M g H)^(3/5) for a drop from H.
    pub fn hertz_peak_force(&self, speed: f64) -> f64 {
        self.hertz_k1().powf(0.4) * (1.25 * self.mass * speed * speed).powf(0.6)
    }

    /// Eq. 5: Hertz's contact time [s] of an impact at `speed` [m/s]:
    /// 3 (M/k1)^(2/5) (V^2/2)^(-1/10), which is 3 (M/k1)^(2/5) (g H)^(-1/10) for a drop from H.
    pub fn hertz_contact_time(&self, speed: f64) -> f64 {
        3.0 * (self.mass / self.hertz_k1()).powf(0.4) * (0.5 * speed * speed).powf(-0.1)
    }

    /// Hertz's mean force over contact [N] for an impact at `speed` [m/s]: the elastic impulse
    /// 2 M V over eq. 5's contact time.
    pub fn hertz_mean_force(&self, speed: f64) -> f64 {
        2.0 * self.mass * speed / self.hertz_contact_time(speed)
    }

    /// Area [m^2] where a sphere whose centre is at height `centre_height` [m] above the plane
    /// y = 0 cuts that plane: pi ((d/2)^2 - y^2), zero once the centre is above d/2 (the
    /// Supplementary Text's words, [`ContactArea::PlaneCut`]).
    pub fn plane_cut_area(&self, centre_height: f64) -> f64 {
        let r = self.radius();
        let y = centre_height.clamp(0.0, r);
        std::f64::consts::PI * (r * r - y * y)
    }

    /// The Supplementary Text's formula exactly as printed, pi [(d/2)^2 - (d/2 - Y_cm)^2]
    /// theta(d/2 - Y_cm) [m^2] ([`ContactArea::Printed`]): the full cross-section pi (d/2)^2
    /// at first touch (Y_cm = d/2), falling as the centre comes down, and zero once the centre
    /// is above d/2. For a centre below the plane (never reached by an impact) it is held at
    /// its value at Y_cm = 0.
    pub fn printed_area(&self, centre_height: f64) -> f64 {
        let r = self.radius();
        if centre_height > r {
            return 0.0;
        }
        let y = centre_height.max(0.0);
        std::f64::consts::PI * (r * r - (r - y) * (r - y))
    }
}

/// The law of the area over which the trapped vapour pushes on the chain's bottom mass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactArea {
    /// The plane cut of a sphere of diameter d centred at the chain's centre of mass,
    /// pi ((d/2)^2 - Y_cm^2): what the Supplementary Text says in words. The default.
    #[default]
    PlaneCut,
    /// The Supplementary Text's formula as printed, pi [(d/2)^2 - (d/2 - Y_cm)^2].
    Printed,
}

impl ContactArea {
    /// Every law's name, as in scene files and on the command line.
    pub const NAMES: [&'static str; 2] = ["plane_cut", "printed"];

    /// The name, as in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            ContactArea::PlaneCut => "plane_cut",
            ContactArea::Printed => "printed",
        }
    }

    /// The area [m^2] for `sphere` with its centre at `centre_height` [m].
    pub fn area(self, sphere: &Sphere, centre_height: f64) -> f64 {
        match self {
            ContactArea::PlaneCut => sphere.plane_cut_area(centre_height),
            ContactArea::Printed => sphere.printed_area(centre_height),
        }
    }
}

impl std::str::FromStr for ContactArea {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "plane_cut" => Ok(ContactArea::PlaneCut),
            "printed" => Ok(ContactArea::Printed),
            _ => Err(format!("one of {:?}", Self::NAMES)),
        }
    }
}

/// Speed [m/s] after free fall from `drop_height` [m] under gravity `g` [m/s^2]: sqrt(2 g H).
pub fn impact_speed(drop_height: f64, g: f64) -> f64 {
    (2.0 * g * drop_height.max(0.0)).sqrt()
}

/// Height [m] a ballistic flight reaches with upward speed `speed` [m/s] under gravity `g`
/// [m/s^2]: V^2 / 2g.
pub fn flight_height(speed: f64, g: f64) -> f64 {
    speed * speed / (2.0 * g)
}
