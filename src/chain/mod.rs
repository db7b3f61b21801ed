//! The paper's reduced chain model of one impact (Fig. 4b, Supplementary eqs. 6-7).
//!
//! N point masses m = M/N joined by N-1 neo-Hookean springs of rest length delta = d/(N-1),
//! F = kappa (lambda - lambda^-2), fall onto a penalty surface (stiffness k_s, damping beta_s,
//! acting on the bottom mass while it is below y = 0). On a hot plate a trapped-vapour pressure
//! builds up (dP/dt = alpha) from each touch until the bottom mass rises past l*, then escapes
//! (dP/dt = -P/tau) until the next touch; it pushes the bottom mass over the area where a sphere
//! centred at the chain's centre of mass cuts the plate.

mod impact;
mod model;

pub use impact::{
    DEFAULT_ACCURACY, Impact, ImpactConfig, ImpactResult, ImpactRun, TraceRow, auto_dt, run_impact,
};
pub use model::{Chain, Event, Phase, Stepper};

use crate::error::{Result, check_range};
use crate::material::{G, Sphere};
use serde::{Deserialize, Serialize};

/// Parameters of the chain model. Defaults are the paper's (Fig. 4 caption, Supplementary Text,
/// with the erratum m = M/N).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChainParams {
    /// The sphere the chain stands for.
    pub sphere: Sphere,
    /// Number of masses N [-].
    pub masses: usize,
    /// Neo-Hookean spring constant kappa [N].
    pub kappa: f64,
    /// Surface penalty stiffness as a multiple of kappa/delta [-]: k_s = factor kappa / delta.
    pub surface_stiffness_factor: f64,
    /// Surface penalty damping beta_s [N s/m].
    pub surface_damping: f64,
    /// Trap height l* [m]: the build-up ends when the bottom mass rises past it.
    pub trap_height: f64,
    /// Pressure build-up rate alpha [Pa/s].
    pub build_rate: f64,
    /// Pressure escape time tau [s].
    pub escape_time: f64,
    /// Gravitational acceleration g [m/s^2].
    pub gravity: f64,
}

impl Default for ChainParams {
    fn default() -> Self {
        ChainParams {
            sphere: Sphere::default(),
            masses: 201,
            kappa: 0.6,
            surface_stiffness_factor: 1e5,
            surface_damping: 500.0,
            trap_height: 50e-6,
            build_rate: 1.5e8,
            escape_time: 5e-5,
            gravity: G,
        }
    }
}

impl ChainParams {
    /// Refuses parameters outside their physical or numerical range, naming the field.
    pub fn validate(&self) -> Result<()> {
        self.sphere.validate()?;
        check_range("n", self.masses as f64, 3.0, 100_000.0)?;
        check_range("kappa", self.kappa, 1e-9, 1e9)?;
        check_range(
            "surface_stiffness_factor",
            self.surface_stiffness_factor,
            1.0,
            1e10,
        )?;
        check_range("surface_damping", self.surface_damping, 0.0, 1e7)?;
        check_range("trap_height", self.trap_height, 1e-9, 1e-2)?;
        check_range("alpha", self.build_rate, 0.0, 1e13)?;
        check_range("tau", self.escape_time, 1e-12, 1e3)?;
        check_range("gravity", self.gravity, 0.0, 1e3)?;
        Ok(())
    }

    /// Point mass m = M/N [kg].
    pub fn point_mass(&self) -> f64 {
        self.sphere.mass / self.masses as f64
    }

    /// Spring rest length delta = d/(N-1) [m].
    pub fn rest_length(&self) -> f64 {
        self.sphere.diameter / (self.masses - 1) as f64
    }

    /// Surface penalty stiffness k_s [N/m].
    pub fn surface_stiffness(&self) -> f64 {
        self.surface_stiffness_factor * self.kappa / self.rest_length()
    }

    /// Sound speed c = sqrt(3 kappa delta / m) [m/s] (small strains).
    pub fn sound_speed(&self) -> f64 {
        (3.0 * self.kappa * self.rest_length() / self.point_mass()).sqrt()
    }

    /// Time [s] sound takes to cross one spring, delta / c.
    pub fn bond_transit_time(&self) -> f64 {
        self.rest_length() / self.sound_speed()
    }

    /// Tangent stiffness [N/m] of one spring at stretch `lambda`: kappa (1 + 2 lambda^-3) / delta.
    pub fn spring_stiffness(&self, lambda: f64) -> f64 {
        self.kappa * (1.0 + 2.0 / (lambda * lambda * lambda)) / self.rest_length()
    }

    /// Stability limit [s] of the chain's springs under the velocity-Verlet scheme, with the
    /// stiffest spring at stretch `lambda_min`: omega_max <= 2 sqrt(k/m), stable for omega dt <= 2.
    pub fn chain_stability_limit(&self, lambda_min: f64) -> f64 {
        (self.point_mass() / self.spring_stiffness(lambda_min)).sqrt()
    }

    /// Stability limit [s] of the explicit stepper: the bottom mass on the penalty spring and
    /// damper (plus the chain's stiffest spring at `lambda_min`), integrated explicitly.
    ///
    /// For kick-drift-kick with an explicit damper, with p = omega^2 h^2 / 2 and q = gamma h / 2
    /// (gamma = beta_s / m), the one-step map is stable iff q <= 2 and
    /// p (2 - q) <= 2 (1 + (1 - q)^2); solved for h by bisection.
    pub fn explicit_stability_limit(&self, lambda_min: f64) -> f64 {
        let m = self.point_mass();
        let omega2 = (self.surface_stiffness() + 4.0 * self.spring_stiffness(lambda_min)) / m;
        let gamma = self.surface_damping / m;
        let stable = |h: f64| {
            let p = 0.5 * omega2 * h * h;
            let q = 0.5 * gamma * h;
            q <= 2.0 && p * (2.0 - q) <= 2.0 * (1.0 + (1.0 - q) * (1.0 - q))
        };
        let (mut lo, mut hi) = (0.0, self.chain_stability_limit(lambda_min));
        if stable(hi) {
            return hi;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if stable(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }
}
