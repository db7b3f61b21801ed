//! The studies' designs as the paper ran them (or as this project reproduces them): drop
//! heights, grids and plans. The command line and the examples both start from these.

use crate::chain::{DEFAULT_ACCURACY, Numerics, PAPER_MASSES, StepPolicy, Stepper};
use crate::error::{Error, Result, check_count, check_range};
use crate::grid::{lin_space, log_space};

/// The paper's height [m]: the drop height of its Fig. 4c impact and the steady bounce height of
/// its experiments (3.5 cm); the default of `impact`, `converge`, `tradeoff` and `calibrate-alpha`.
pub const PAPER_HEIGHT: f64 = 0.035;

/// Drop heights of Fig. 4d: `points` heights from `from` to `to` [m], log-spaced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPlan {
    /// Lowest drop height [m].
    pub from: f64,
    /// Highest drop height [m].
    pub to: f64,
    /// Number of heights [-].
    pub points: usize,
}

impl Default for SweepPlan {
    /// 2 mm to 10 cm, 40 heights: the range of Fig. 4d.
    fn default() -> Self {
        SweepPlan {
            from: 0.002,
            to: 0.1,
            points: 40,
        }
    }
}

impl SweepPlan {
    /// The heights [m]; refuses a plan outside 0 < from < to <= 100 m or fewer than 2 points.
    pub fn heights(&self) -> Result<Vec<f64>> {
        check_range("from", self.from, 1e-9, 100.0)?;
        check_range("to", self.to, 1e-9, 100.0)?;
        if self.to <= self.from {
            return Err(Error::key(
                "to",
                self.to,
                &format!("above from = {} m", self.from),
            ));
        }
        check_count("points", self.points as u64, 2, 100_000)?;
        log_space(self.from, self.to, self.points)
    }
}

/// Supp. Fig. 5: the kappas tried, and the drop heights (the experiments' 0.4 mm to 20 cm) at
/// which each is judged against Hertz's mean force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KappaPlan {
    /// Smallest kappa tried [N].
    pub kappa_from: f64,
    /// Largest kappa tried [N].
    pub kappa_to: f64,
    /// Number of kappas tried, evenly spaced [-].
    pub kappas: usize,
    /// Lowest drop height [m].
    pub height_from: f64,
    /// Highest drop height [m].
    pub height_to: f64,
    /// Number of drop heights, log-spaced [-].
    pub heights: usize,
}

impl Default for KappaPlan {
    fn default() -> Self {
        KappaPlan {
            kappa_from: 0.2,
            kappa_to: 1.6,
            kappas: 15,
            height_from: 4e-4,
            height_to: 0.2,
            heights: 12,
        }
    }
}

/// Most impacts of a calibration grid (kappas x heights) [-]: its runs are held in memory
/// (~140 bytes each) before any is run.
pub const MAX_KAPPA_IMPACTS: u64 = 1_000_000;

impl KappaPlan {
    /// The number of impacts, kappas x heights, checked before any grid is built: each count
    /// in [2, 10000] and their product at most [`MAX_KAPPA_IMPACTS`].
    pub fn impacts(&self) -> Result<usize> {
        check_count("kappas", self.kappas as u64, 2, 10_000)?;
        check_count("heights", self.heights as u64, 2, 10_000)?;
        let n = self.kappas as u64 * self.heights as u64;
        if n > MAX_KAPPA_IMPACTS {
            return Err(Error::key(
                "kappas",
                format!("{} (x {} heights = {n} impacts)", self.kappas, self.heights),
                &format!("at most {MAX_KAPPA_IMPACTS} impacts in all (kappas x heights)"),
            ));
        }
        Ok(n as usize)
    }

    /// The kappas [N]; refuses anything but 0 < kappa_from < kappa_to and at least 2 kappas.
    pub fn kappa_grid(&self) -> Result<Vec<f64>> {
        check_range("kappa_from", self.kappa_from, 1e-9, 1e9)?;
        check_range("kappa_to", self.kappa_to, 1e-9, 1e9)?;
        if self.kappa_to <= self.kappa_from {
            return Err(Error::key(
                "kappa_to",
                self.kappa_to,
                &format!("above kappa_from = {} N", self.kappa_from),
            ));
        }
        self.impacts()?;
        Ok(lin_space(self.kappa_from, self.kappa_to, self.kappas))
    }

    /// The drop heights [m].
    pub fn height_grid(&self) -> Result<Vec<f64>> {
        self.impacts()?;
        log_space(self.height_from, self.height_to, self.heights)
    }
}

/// Supp. Fig. 6: the numbers of masses compared, at one drop height.
#[derive(Debug, Clone, PartialEq)]
pub struct ConvergePlan {
    /// Numbers of masses N [-].
    pub ns: Vec<usize>,
    /// Drop height [m].
    pub height: f64,
}

impl Default for ConvergePlan {
    fn default() -> Self {
        ConvergePlan {
            ns: vec![11, 21, 51, 101, PAPER_MASSES, 401],
            height: PAPER_HEIGHT,
        }
    }
}

/// One setting of the speed-accuracy trade.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TradeoffSetting {
    /// Stepper.
    pub stepper: Stepper,
    /// Number of masses N.
    pub n: usize,
    /// The numerics: policy, fixed step (if any) and accuracy target.
    pub numerics: Numerics,
}

impl TradeoffSetting {
    /// A fixed step `dt` [s].
    pub fn fixed(stepper: Stepper, n: usize, dt: f64) -> Self {
        TradeoffSetting {
            stepper,
            n,
            numerics: Numerics::fixed(stepper, dt),
        }
    }

    /// Steps chosen by `policy` for the accuracy target `accuracy` [-].
    pub fn chosen(stepper: Stepper, n: usize, policy: StepPolicy, accuracy: f64) -> Self {
        TradeoffSetting {
            stepper,
            n,
            numerics: Numerics {
                stepper,
                policy,
                dt: None,
                accuracy,
            },
        }
    }
}

/// The speed-accuracy trade of one hot impact: settings measured against the explicit
/// dt = 1e-8 s, N = 201 reference.
#[derive(Debug, Clone, PartialEq)]
pub struct TradeoffPlan {
    /// Drop height [m].
    pub height: f64,
    /// The settings, in order.
    pub settings: Vec<TradeoffSetting>,
    /// Runs of each cheap setting (under 0.1 s) whose median wall time is reported [-].
    pub repeats: usize,
    /// Further drop heights [m] at which each setting's errors are also measured (against an
    /// explicit dt = 1e-8 s reference at each), the row then reporting the worst.
    pub error_heights: Vec<f64>,
}

impl Default for TradeoffPlan {
    /// At N = 201, the adaptive policy at accuracy targets from 1e-4 to 3e-2 (the default
    /// target first), the fixed policy's automatic step at 1e-3, 2.5e-3 (the default numerics)
    /// and 1e-2, fixed
    /// implicit steps from 1e-7 to 1e-5 s (the last beyond the compressed chain's limit, to
    /// show the refusal), explicit steps near its limit and the explicit stepper under the
    /// adaptive policy; and both policies at the default target for N = 51, 101, 151 and 401.
    fn default() -> Self {
        use StepPolicy::{Adaptive, Fixed};
        use Stepper::{Explicit, Implicit};
        let mut settings = vec![TradeoffSetting::chosen(
            Implicit,
            PAPER_MASSES,
            Adaptive,
            DEFAULT_ACCURACY,
        )];
        for a in [1e-4, 3e-4, 1e-3, 1e-2, 3e-2] {
            settings.push(TradeoffSetting::chosen(Implicit, PAPER_MASSES, Adaptive, a));
        }
        for a in [1e-3, DEFAULT_ACCURACY, 1e-2] {
            settings.push(TradeoffSetting::chosen(Implicit, PAPER_MASSES, Fixed, a));
        }
        for dt in [1e-7, 3e-7, 1e-6, 3e-6, 1e-5] {
            settings.push(TradeoffSetting::fixed(Implicit, PAPER_MASSES, dt));
        }
        for dt in [2e-8, 3e-8, 5e-8] {
            settings.push(TradeoffSetting::fixed(Explicit, PAPER_MASSES, dt));
        }
        settings.push(TradeoffSetting::chosen(
            Explicit,
            PAPER_MASSES,
            Adaptive,
            DEFAULT_ACCURACY,
        ));
        for n in [51, 101, 151, 401] {
            for policy in [Adaptive, Fixed] {
                settings.push(TradeoffSetting::chosen(
                    Implicit,
                    n,
                    policy,
                    DEFAULT_ACCURACY,
                ));
            }
        }
        TradeoffPlan {
            height: PAPER_HEIGHT,
            settings,
            repeats: 5,
            error_heights: Vec::new(),
        }
    }
}

/// The search of `calibrate_alpha`: the steady height to reproduce and the bracket searched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlphaPlan {
    /// Measured steady bounce height [m] (the experiments: 3.5 cm).
    pub steady_height: f64,
    /// Heights within this distance of the target count as the same answer [m].
    pub tolerance: f64,
    /// Smallest alpha searched [Pa/s].
    pub alpha_from: f64,
    /// Largest alpha searched [Pa/s].
    pub alpha_to: f64,
}

impl Default for AlphaPlan {
    fn default() -> Self {
        AlphaPlan {
            steady_height: PAPER_HEIGHT,
            tolerance: 1e-3,
            alpha_from: 1e7,
            alpha_to: 1e10,
        }
    }
}
