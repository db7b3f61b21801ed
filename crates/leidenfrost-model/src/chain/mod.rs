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
mod numerics;
mod reference;

pub use impact::{
    DEFAULT_MAX_DURATION, Impact, ImpactConfig, ImpactResult, ImpactRun, MAX_IMPACT_SPEED,
    TraceRow, auto_dt, run_impact,
};
pub use model::{Chain, Event, Phase};
pub use numerics::{
    ACCURACY_RANGE, ADAPTIVE_TOLERANCE_PER_ACCURACY, DEFAULT_ACCURACY, DT_RANGE, Numerics,
    StepPolicy, Stepper,
};
pub use reference::{ReferenceImpact, plain_reference};

use crate::error::{Error, Result, check_count, check_range};
use crate::material::{ContactArea, STANDARD_GRAVITY, Sphere};
use serde::{Deserialize, Serialize};

/// Fewest and most masses a chain may have.
pub const MASSES_RANGE: [u64; 2] = [3, 100_000];

/// The paper's number of masses N [-] (Fig. 4): the default chain, and the reference the studies
/// compare other N with.
pub const PAPER_MASSES: usize = 201;

/// Parameters of the chain model. Defaults are the paper's (Fig. 4 caption, Supplementary Text,
/// with the erratum m = M/N). Each field's name is the parameter's one name: the command-line
/// flag (`--kappa`) and the scene key (`model.kappa`) are spelled the same.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChainParams {
    /// The sphere the chain stands for.
    pub sphere: Sphere,
    /// Number of masses N [-].
    pub n: usize,
    /// Neo-Hookean spring constant kappa [N].
    pub kappa: f64,
    /// Surface penalty stiffness as a multiple of kappa/delta [-]: k_s = ks_factor kappa / delta.
    pub ks_factor: f64,
    /// Surface penalty damping beta_s [N s/m].
    pub beta_s: f64,
    /// Trap height l* [m]: the build-up ends when the bottom mass rises past it.
    pub trap_height: f64,
    /// Pressure build-up rate alpha [Pa/s].
    pub alpha: f64,
    /// Pressure escape time tau [s].
    pub tau: f64,
    /// Gravitational acceleration g [m/s^2].
    pub gravity: f64,
    /// Law of the area the vapour pushes on.
    pub contact_area: ContactArea,
}

impl Default for ChainParams {
    fn default() -> Self {
        ChainLaw::default().params(&Sphere::default(), STANDARD_GRAVITY)
    }
}

/// The chain's own parameters, declared once with their defaults (the paper's) and ranges: the
/// scene's `[model]` keys and, with the `clap` feature, the command line's flags (`--kappa`)
/// are these fields. The sphere and gravity, which the scene and the command line give
/// elsewhere, complete them into [`ChainParams`] ([`ChainLaw::params`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(deny_unknown_fields, default)]
pub struct ChainLaw {
    /// Number of masses N in the chain [-].
    #[cfg_attr(feature = "clap", arg(long, default_value_t = ChainLaw::default().n))]
    pub n: usize,
    /// Neo-Hookean spring constant kappa [N].
    #[cfg_attr(feature = "clap", arg(long, default_value_t = ChainLaw::default().kappa))]
    pub kappa: f64,
    /// Pressure build-up rate alpha [Pa/s]. Above the paper's 1.5e8 the automatic step
    /// shrinks as (1.5e8 / alpha)^1.1; the accuracy target is checked up to 6e8 (at 1.2e9 it
    /// errs by 4.4e-3: give a --dt of a few 1e-8 s there).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = ChainLaw::default().alpha))]
    pub alpha: f64,
    /// Pressure escape time tau [s].
    #[cfg_attr(feature = "clap", arg(long, default_value_t = ChainLaw::default().tau))]
    pub tau: f64,
    /// Trap height l* [m].
    #[cfg_attr(
        feature = "clap",
        arg(long, default_value_t = ChainLaw::default().trap_height)
    )]
    pub trap_height: f64,
    /// Surface stiffness k_s as a multiple of kappa/delta [-].
    #[cfg_attr(feature = "clap", arg(long, default_value_t = ChainLaw::default().ks_factor))]
    pub ks_factor: f64,
    /// Surface damping beta_s [N s/m].
    #[cfg_attr(feature = "clap", arg(long, default_value_t = ChainLaw::default().beta_s))]
    pub beta_s: f64,
    /// Contact-area law of the vapour's push: `plane_cut`, pi ((d/2)^2 - Y_cm^2), the
    /// Supplementary Text's words; or `printed`, pi [(d/2)^2 - (d/2 - Y_cm)^2], its formula as
    /// printed.
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            default_value = ChainLaw::default().contact_area.name(),
            value_parser = clap::builder::TypedValueParser::try_map(
                clap::builder::PossibleValuesParser::new(ContactArea::NAMES),
                |s| s.parse::<ContactArea>(),
            )
        )
    )]
    pub contact_area: ContactArea,
}

impl Default for ChainLaw {
    /// The paper's (Fig. 4 caption, Supplementary Text, with the erratum m = M/N).
    fn default() -> Self {
        ChainLaw {
            n: PAPER_MASSES,
            kappa: 0.6,
            alpha: 1.5e8,
            tau: 5e-5,
            trap_height: 50e-6,
            ks_factor: 1e5,
            beta_s: 500.0,
            contact_area: ContactArea::PlaneCut,
        }
    }
}

impl ChainLaw {
    /// The chain of `sphere` under `gravity` [m/s^2].
    pub fn params(&self, sphere: &Sphere, gravity: f64) -> ChainParams {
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

    /// Refuses parameters outside their range, each named by its key: the one table of the
    /// chain's ranges, used by [`ChainParams::validate`] and so by every front end.
    pub fn validate(&self) -> Result<()> {
        check_count("n", self.n as u64, MASSES_RANGE[0], MASSES_RANGE[1])?;
        check_range("kappa", self.kappa, 1e-9, 1e9)?;
        check_range("ks_factor", self.ks_factor, 1.0, 1e10)?;
        check_range("beta_s", self.beta_s, 0.0, 1e7)?;
        check_range("trap_height", self.trap_height, 1e-9, 1e-2)?;
        check_range("alpha", self.alpha, 0.0, 1e13)?;
        check_range("tau", self.tau, 1e-12, 1e3)
    }
}

impl ChainParams {
    /// The chain's own parameters, without the sphere and gravity.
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

    /// Refuses parameters outside their physical or numerical range, naming the field. Gravity
    /// may be 0 here (a chain in free flight); an impact needs it positive
    /// ([`ChainParams::validate_for_impact`]).
    pub fn validate(&self) -> Result<()> {
        self.sphere.validate()?;
        self.law().validate()?;
        check_range("gravity", self.gravity, 0.0, GRAVITY_RANGE[1])?;
        Ok(())
    }

    /// [`ChainParams::validate`], and a positive gravity: without it a sphere leaving the plate
    /// never comes back, and no rebound height exists.
    pub fn validate_for_impact(&self) -> Result<()> {
        self.validate()?;
        check_gravity(self.gravity)
    }

    /// The same sphere's chain at `mass` [kg], as it shrinks by boiling off (constant density):
    /// the diameter scales as (mass / M)^(1/3) and kappa, which stands for Y d^2, as the diameter
    /// squared, so that the material's sound speed stays; the vapour law (l*, alpha, tau) and
    /// everything else are unchanged. The one rule for ageing spheres, in the bounce model and
    /// the world alike.
    pub fn with_mass(&self, mass: f64) -> ChainParams {
        let scale = (mass / self.sphere.mass).cbrt();
        let mut aged = *self;
        aged.sphere.mass = mass;
        aged.sphere.diameter = self.sphere.diameter * scale;
        aged.kappa = self.kappa * scale * scale;
        aged
    }

    /// Point mass m = M/N [kg].
    pub(crate) fn point_mass(&self) -> f64 {
        self.sphere.mass / self.n as f64
    }

    /// Spring rest length delta = d/(N-1) [m].
    pub(crate) fn rest_length(&self) -> f64 {
        self.sphere.diameter / (self.n - 1) as f64
    }

    /// Surface penalty stiffness k_s [N/m].
    pub(crate) fn surface_stiffness(&self) -> f64 {
        self.ks_factor * self.kappa / self.rest_length()
    }

    /// Area [m^2] the vapour pushes on with the chain's centre at `centre_height` [m].
    pub(crate) fn contact_area_at(&self, centre_height: f64) -> f64 {
        self.contact_area.area(&self.sphere, centre_height)
    }

    /// Sound speed c = sqrt(3 kappa delta / m) [m/s] (small strains).
    pub(crate) fn sound_speed(&self) -> f64 {
        (3.0 * self.kappa * self.rest_length() / self.point_mass()).sqrt()
    }

    /// Time [s] sound takes to cross one spring, delta / c.
    pub(crate) fn bond_transit_time(&self) -> f64 {
        self.rest_length() / self.sound_speed()
    }

    /// Tangent stiffness [N/m] of one spring at stretch `lambda`: kappa (1 + 2 lambda^-3) / delta.
    pub(crate) fn spring_stiffness(&self, lambda: f64) -> f64 {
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
        let gamma = self.beta_s / m;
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

/// Accepted range of gravity for impacts and worlds [m/s^2]: (0, 1000].
pub(crate) const GRAVITY_RANGE: [f64; 2] = [0.0, 1e3];

/// Refuses a gravity [m/s^2] outside (0, 1000], with the reason for 0.
pub fn check_gravity(g: f64) -> Result<()> {
    if g.is_finite() && g > GRAVITY_RANGE[0] && g <= GRAVITY_RANGE[1] {
        Ok(())
    } else {
        Err(Error::key(
            "gravity",
            g,
            "(0, 1000] m/s^2 (a sphere must fall back to the plate: gravity 0 has no rebound \
             height and no next impact)",
        ))
    }
}
