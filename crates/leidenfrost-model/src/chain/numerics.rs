//! How the chain's equations are stepped: the stepper, the time step and the accuracy target.
//! One place owns their defaults and ranges; the command line and the scenes use these.

use crate::error::{Result, check_range};
use serde::{Deserialize, Serialize};

/// Time-stepping scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Stepper {
    /// The paper's scheme: symplectic, penalty force applied explicitly as written.
    Explicit,
    /// Surface penalty solved implicitly: the step is set by the chain, not by k_s. The default.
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

/// Default accuracy target: steps per bond transit time delta/c.
pub const DEFAULT_ACCURACY: f64 = 10.0;

/// Accepted range of a fixed chain time step [s].
pub const DT_RANGE: [f64; 2] = [1e-12, 1e-3];

/// Accepted range of the accuracy target [steps per bond transit time].
pub const ACCURACY_RANGE: [f64; 2] = [1e-3, 1e6];

/// How the chain is stepped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Numerics {
    /// Time-stepping scheme.
    pub stepper: Stepper,
    /// Fixed time step [s]; `None` chooses one from the stability limit and `accuracy`.
    pub dt: Option<f64>,
    /// Accuracy target of the automatic step: steps per bond transit time delta/c [-].
    pub accuracy: f64,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            stepper: Stepper::default(),
            dt: None,
            accuracy: DEFAULT_ACCURACY,
        }
    }
}

impl Numerics {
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
}
