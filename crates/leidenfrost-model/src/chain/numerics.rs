//! How the chain's equations are stepped: the stepper, the step policy, the time step and the
//! accuracy target. One place owns their defaults and ranges; the command line and the scenes
//! use these.

use crate::error::{Result, check_range};
use crate::material::ContactArea;
use serde::{Deserialize, Serialize};

/// Time-stepping scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Stepper {
    /// The paper's scheme: symplectic, penalty force applied explicitly as written.
    Explicit,
    /// Surface penalty solved implicitly: the step is set by the chain, not by k_s; the
    /// springs' forces carry the modified-potential correction that makes the phase of the
    /// chain's vibrations fourth order in the step. The default.
    #[default]
    Implicit,
}

impl Stepper {
    /// Every stepper's name, as on the command line and in scenes.
    pub const NAMES: [&'static str; 2] = ["explicit", "implicit"];

    /// Lower-case name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Stepper::Explicit => "explicit",
            Stepper::Implicit => "implicit",
        }
    }
}

impl std::str::FromStr for Stepper {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "explicit" => Ok(Stepper::Explicit),
            "implicit" => Ok(Stepper::Implicit),
            _ => Err(format!("one of {:?}", Self::NAMES)),
        }
    }
}

/// How the step size is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StepPolicy {
    /// One step for the whole impact: `dt`, or chosen from the accuracy target. The default:
    /// with the implicit stepper's corrected forces it meets an accuracy target in fewer
    /// steps than the adaptive policy (README, "Speed and accuracy").
    #[default]
    Fixed,
    /// Error-controlled steps: each step's local error estimate (from the change of every
    /// spring's tension and of the bottom mass's acceleration over it) is kept below a
    /// tolerance per unit time set by the accuracy target; a step beyond it is taken back and
    /// retried shorter. While the chain is off the plate and above it (centre higher than d/2,
    /// no vapour force) the steps are a fixed share of the stability limit.
    Adaptive,
}

impl StepPolicy {
    /// Every policy's name, as on the command line and in scenes.
    pub const NAMES: [&'static str; 2] = ["fixed", "adaptive"];

    /// Lower-case name, as on the command line.
    pub fn name(self) -> &'static str {
        match self {
            StepPolicy::Fixed => "fixed",
            StepPolicy::Adaptive => "adaptive",
        }
    }
}

impl std::str::FromStr for StepPolicy {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s {
            "fixed" => Ok(StepPolicy::Fixed),
            "adaptive" => Ok(StepPolicy::Adaptive),
            _ => Err(format!("one of {:?}", Self::NAMES)),
        }
    }
}

/// Default accuracy target: the relative error of the rebound height [-].
pub const DEFAULT_ACCURACY: f64 = 2.5e-3;

/// Accepted range of a fixed chain time step [s].
pub const DT_RANGE: [f64; 2] = [1e-12, 1e-3];

/// Accepted range of the accuracy target [relative rebound error].
pub const ACCURACY_RANGE: [f64; 2] = [1e-6, 0.1];

/// Tolerance of the adaptive policy per unit of accuracy target [m/s]: the local error of the
/// heights per unit time allowed for a target relative rebound error of 1. Measured: over the
/// 40 heights of Fig. 4d (2 mm - 10 cm, hot and cold, N = 201) the largest rebound error
/// against the explicit dt = 1e-8 s reference stays below the target for targets from 1e-4 to
/// 1e-2 (README, "Speed and accuracy").
pub const ADAPTIVE_TOLERANCE_PER_ACCURACY: f64 = 0.6;

/// Fixed step, in bond transit times delta/c, chosen for the accuracy target
/// `FIXED_REFERENCE_ACCURACY`: 0.85 times the 1.5e-6 s (0.0790 transits at N = 201) whose
/// largest rebound error over the Fig. 4d heights was measured to be that target; the 15 %
/// margin on the step because that error is not smooth in the step (late near-misses of the
/// ringing bottom switch touches on and off: 1.427 us erred by 2.51e-3 where 1.457 us erred
/// by 1.73e-3 and 1.5 us by 2.02e-3).
pub(crate) const FIXED_STEP_PER_TRANSIT: f64 = 0.85 * 0.0790;

/// The fixed step of the `printed` contact-area law as a share of the `plane_cut` law's for the
/// same accuracy target [-] (5.0e-8 s at the default target), and no larger steps in flight.
/// That law's impacts end with late near-misses of the ringing bottom far closer than
/// `plane_cut`'s, which a touch or not decides (~3e-3 on the rebound). Measured over the 40
/// heights of Fig. 4d, hot and cold (`examples/step_rule.rs`), worst rebound / injection errors
/// of fixed steps of 1e-6, 5e-7 and 3e-7 s against the explicit scheme at dt = 1e-8 s:
/// 5.5e-2 / 2.3e-1, 1.3e-2 / 4.7e-2, 8.0e-3 / 2.9e-2; of 1e-7 and 5e-8 s against it at
/// dt = 5e-9 s: 3.2e-3 / 1.3e-2 and 2.4e-3 / 9.6e-3. This share with the flight steps of
/// `plane_cut` errs by 1.4e-2 / 4.8e-2 against 1e-8 s (a near-miss in flight becomes a
/// touch); without them, by 3.5e-3 / 1.4e-2 against 1e-8 s and 2.4e-3 / 9.6e-3 against 5e-9 s:
/// for this law 1e-8 s is itself off by 1.2e-3 at 1.22 cm, where a near-miss comes out right
/// only with steps of 1e-8 s or less (the explicit scheme at 2.5e-9 s differs from 5e-9 s by
/// 5e-5 there).
pub(crate) const PRINTED_STEP_SHARE: f64 = 0.037;

/// Whether the automatic fixed step may grow in free flight under the contact-area law `law`:
/// measured harmless for `plane_cut`, not for `printed` (see `PRINTED_STEP_SHARE`).
pub(crate) fn flight_steps_grow(law: ContactArea) -> bool {
    law == ContactArea::PlaneCut
}

/// Pressure build-up rate [Pa/s] of the calibration above: the paper's.
pub(crate) const CALIBRATION_ALPHA: f64 = 1.5e8;

/// Exponent of the fixed step's dependence on the pressure build-up rate alpha above the
/// calibration's: the step is (CALIBRATION_ALPHA / alpha)^exponent of the calibrated one (no
/// change below). A faster build-up makes the vapour's push on the bottom mass change faster,
/// and the error falls as about h^2 there rather than h^2.7. Measured over the 40 heights of
/// Fig. 4d, hot and cold, against the plain explicit scheme at dt = 1e-8 s (`examples/step_rule.rs`),
/// worst rebound errors of fixed steps (no flight growth): alpha = 3e8 Pa/s: 1e-6, 8e-7, 6e-7,
/// 5e-7 s err by 1.35e-3, 5.8e-4, 2.8e-4, 1.5e-4 (the calibrated rule's 1.28e-6 s, growing
/// in flight, by 3.27e-3, and its steps of 0.94-1.2 us erratically by 1.0e-3 to 3.6e-3); alpha = 6e8: 1e-6, 5e-7, 2.5e-7, 1.25e-7 s by 2.2e-2,
/// 4.8e-3, 1.5e-3, 3.8e-4 (the reference itself converged: against dt = 5e-9 s the same to
/// 2e-4 of the error); alpha = 7.5e7 (half the paper's): the calibrated rule errs by 1.6e-4.
/// The exponent gives the step meeting the target with a 15 % margin at 6e8, and ~0.6 us at
/// 3e8; 4.5e8 and 1.2e9 were held out of the fit and checked (see the README's table).
pub(crate) const ALPHA_STEP_EXPONENT: f64 = 1.1;

/// The fixed step's share for the pressure build-up rate `alpha` [Pa/s] [-].
pub(crate) fn alpha_step_share(alpha: f64) -> f64 {
    if alpha > CALIBRATION_ALPHA {
        (CALIBRATION_ALPHA / alpha).powf(ALPHA_STEP_EXPONENT)
    } else {
        1.0
    }
}

/// The largest rebound error [-] over the Fig. 4d heights of a fixed step of 1.5e-6 s.
pub(crate) const FIXED_REFERENCE_ACCURACY: f64 = 2.02e-3;

/// Exponents of the fixed step's dependence on the accuracy target, below and above the
/// reference: the step is FIXED_STEP_PER_TRANSIT (target / reference)^exponent. Measured
/// largest rebound errors over the Fig. 4d heights (hot and cold, against explicit
/// dt = 1e-8 s) for fixed implicit steps of 0.5, 0.7, 1, 1.25, 1.5, 1.75, 2, 2.25 and 2.5 us:
/// 9.78e-5, 3.41e-4, 7.29e-4, 1.34e-3, 2.02e-3, 4.12e-3, 5.09e-3, 1.43e-2, 1.06e-2 (3 us is
/// beyond the stability limit of the most compressed spring) (the error grows as about h^2.7:
/// fourth order in the phase, lower at the plate's switches); the exponents are the smallest
/// (below) and largest (above) that keep every measured step's error within the target it
/// would be chosen for.
pub(crate) const FIXED_ACCURACY_EXPONENTS: [f64; 2] = [0.34, 0.29];

/// How the chain is stepped, declared once with its defaults and ranges: the scene's `[model]`
/// keys of the same names and, with the `clap` feature, the command line's flags (whose help
/// the field comments are).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct Numerics {
    /// Time stepper: `implicit` (surface penalty solved implicitly, step set by the chain;
    /// springs' forces corrected for the step's phase error) or `explicit` (the paper's scheme;
    /// step bounded by the stiff surface, ~7e-8 s).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            default_value = Stepper::default().name(),
            value_parser = clap::builder::TypedValueParser::try_map(
                clap::builder::PossibleValuesParser::new(Stepper::NAMES),
                |s| s.parse::<Stepper>(),
            )
        )
    )]
    pub stepper: Stepper,
    /// How the steps are chosen: `fixed` (one step from --accuracy, larger in free flight after
    /// the last lift-off) or `adaptive` (error-controlled steps, large ones in flight) (not used
    /// with --dt).
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            default_value = StepPolicy::default().name(),
            value_parser = clap::builder::TypedValueParser::try_map(
                clap::builder::PossibleValuesParser::new(StepPolicy::NAMES),
                |s| s.parse::<StepPolicy>(),
            )
        )
    )]
    pub policy: StepPolicy,
    /// Fixed time step [s], in [1e-12, 1e-3]. Left out: the step policy, the stepper's
    /// stability limit and --accuracy choose the steps. A step beyond the stability limit is
    /// refused (exit 2).
    #[cfg_attr(feature = "clap", arg(long))]
    pub dt: Option<f64>,
    /// Accuracy target: the relative error of the rebound height the steps aim at [-], in
    /// [1e-6, 0.1] (not used with --dt).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = DEFAULT_ACCURACY))]
    pub accuracy: f64,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            stepper: Stepper::default(),
            policy: StepPolicy::default(),
            dt: None,
            accuracy: DEFAULT_ACCURACY,
        }
    }
}

impl Numerics {
    /// The paper's fixed-step numerics at `dt` [s] with `stepper`.
    pub fn fixed(stepper: Stepper, dt: f64) -> Self {
        Numerics {
            stepper,
            policy: StepPolicy::Fixed,
            dt: Some(dt),
            ..Numerics::default()
        }
    }

    /// The policy in force: fixed when a step is given, else `policy`.
    pub(crate) fn effective_policy(&self) -> StepPolicy {
        if self.dt.is_some() {
            StepPolicy::Fixed
        } else {
            self.policy
        }
    }

    /// Refuses a time step or accuracy target outside its range, naming `dt` or `accuracy`.
    pub fn validate(&self) -> Result<()> {
        if let Some(dt) = self.dt {
            check_range("dt", dt, DT_RANGE[0], DT_RANGE[1])?;
        }
        check_range(
            "accuracy",
            self.accuracy,
            ACCURACY_RANGE[0],
            ACCURACY_RANGE[1],
        )
    }

    /// Tolerance of the adaptive policy [m/s]: local error of the heights per unit time.
    pub(crate) fn adaptive_tolerance(&self) -> f64 {
        ADAPTIVE_TOLERANCE_PER_ACCURACY * self.accuracy
    }

    /// The fixed policy's step for the accuracy target, the contact-area law `law` and the
    /// pressure build-up rate `alpha` [Pa/s], in bond transit times [-]: calibrated on
    /// `plane_cut` at the paper's alpha, a share of it for `printed` and for a faster build-up.
    pub(crate) fn fixed_step_in_transits(&self, law: ContactArea, alpha: f64) -> f64 {
        let share = match law {
            ContactArea::PlaneCut => 1.0,
            ContactArea::Printed => PRINTED_STEP_SHARE,
        };
        share * alpha_step_share(alpha) * self.plane_cut_step_in_transits()
    }

    /// The fixed policy's step for the accuracy target with the `plane_cut` law [-].
    fn plane_cut_step_in_transits(&self) -> f64 {
        let ratio = self.accuracy / FIXED_REFERENCE_ACCURACY;
        let exponent = if ratio < 1.0 {
            FIXED_ACCURACY_EXPONENTS[0]
        } else {
            FIXED_ACCURACY_EXPONENTS[1]
        };
        FIXED_STEP_PER_TRANSIT * ratio.powf(exponent)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_alpha_calibration_is_the_paper_s_default() {
        assert_eq!(CALIBRATION_ALPHA, crate::chain::ChainLaw::default().alpha);
        assert_eq!(alpha_step_share(CALIBRATION_ALPHA), 1.0);
        assert_eq!(alpha_step_share(0.5 * CALIBRATION_ALPHA), 1.0);
        let double = alpha_step_share(2.0 * CALIBRATION_ALPHA);
        assert!((double - 0.5f64.powf(ALPHA_STEP_EXPONENT)).abs() < 1e-15);
    }
}
