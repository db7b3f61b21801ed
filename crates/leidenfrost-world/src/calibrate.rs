//! Calibrating the lateral kicks on a video: the kick model's parameters (`kicks.fraction`,
//! `kicks.retention`) that make a scene's simulated tracks move as the filmed ones do.
//!
//! The kick model is the one part of the world that is not the paper's. Its two parameters act
//! on different statistics: at each release the tangential velocity keeps the share `retention`
//! and gains a normal kick of `fraction` times the release speed, so the steady speed scales as
//! fraction / sqrt(1 - retention^2) while the velocity's memory between bounces, hence the
//! persistence and the crossover of the MSD, is set by the retention. The fit therefore matches
//! the speed distribution (Kolmogorov-Smirnov distance), the MSD (root-mean-square difference
//! of ln MSD over the common lags) and the normalised VACF (its root-mean-square difference,
//! which sees the persistence more sharply than the MSD does) together:
//! objective = KS + ln-MSD RMS + VACF RMS.
//!
//! Each evaluation runs the scene with one seed (common random numbers, so the objective is
//! smooth in the parameters), samples the tracks at the video's frame rate, and compares their
//! statistics with the video's. A grid over the parameter ranges finds the basin and a
//! Nelder-Mead search refines it, with the main seed and again with each further seed; the
//! answer is the mean of these fits.
//!
//! Uncertainty: the fits' spread over the simulation's seeds measures how far one realisation of
//! the scene moves the answer; the video is one more realisation, of its own length, so the
//! uncertainty of the mean of M fits is at least spread x sqrt(T_eval / T_video + 1 / M), with
//! T_eval the evaluations' simulated time and T_video the video's. The fits all start from the
//! grid's best, so where the video constrains the kicks weakly (a long valley of equally good
//! kicks) their spread understates it: the uncertainty is also at least a quarter of the range
//! of the kicks the video cannot tell from the answer ([`Consistent`]), so that +-2 sigma spans
//! it.
//!
//! Through the video's camera ([`View`]): a camera that films part of the plate sees each sphere
//! only while it is in the field of view, so its tracks have gaps and its statistics select the
//! motion there (fewer wall contacts, spheres crossing the view fast are seen briefly). With a
//! view, the simulated spheres are sampled through the same rectangle at the same frame rate
//! (a sphere leaving the view leaves a gap in its track, as in the video's), so the selection
//! is the same on both sides and cancels from the comparison.
//!
//! Goodness of fit: if the model can match the video, the video is just another realisation of
//! the fitted scene, and its distances from simulations at the answer are as large as the
//! distances between two simulations at the answer with different seeds. [`Goodness`] runs the
//! answer with M seeds for the video's length through the same view and compares the mean
//! distance video-simulation with the mean distance simulation-simulation, statistic by
//! statistic; a ratio above [`MISMATCH_RATIO`] is reported as a mismatch.

use crate::scene::{Kicks, Scene};
use crate::sim::{RunOptions, TrackSampler, run};
use leidenfrost_model::error::{Error, Result, check_count, check_range};
use leidenfrost_tracks::read::Units;
use leidenfrost_tracks::{StatsDistance, StatsOptions, TrackStats, Tracks};
use serde::Serialize;

/// How to search.
#[derive(Debug, Clone, PartialEq)]
pub struct KickSearch {
    /// Range of `kicks.fraction` searched [-].
    pub fraction_range: [f64; 2],
    /// Range of `kicks.retention` searched [-].
    pub retention_range: [f64; 2],
    /// Grid points per parameter [-].
    pub grid: usize,
    /// Nelder-Mead iterations after the grid [-].
    pub iterations: usize,
    /// Simulated time of each evaluation [s].
    pub duration: f64,
    /// Seed of the main fit; `repeats` more fits use the seeds after it.
    pub seed: u64,
    /// Fits with further seeds, for the mean and its spread [-].
    pub repeats: usize,
    /// Frames per second the simulated tracks are sampled at (the video's).
    pub fps: f64,
    /// The video's field of view on the plate; `None`: the whole plate is seen.
    pub view: Option<View>,
}

/// A top-down camera's field of view on the plate: the rectangle its pixels cover [m] (plate
/// coordinates, the plate's centre at 0, y up).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct View {
    /// Plate x of the view's left and right edges [m].
    pub x: [f64; 2],
    /// Plate y of the view's bottom and top edges [m].
    pub y: [f64; 2],
}

impl View {
    /// The view of a camera of `width` x `height` pixels of `metres_per_pixel` [m] whose pixel
    /// (column `origin_px.0`, row `origin_px.1`) films the plate's centre; pixels centred at
    /// whole coordinates, rows down (trackpy's convention), so the image covers columns
    /// -1/2 to width - 1/2.
    pub fn of_camera(
        width: u32,
        height: u32,
        metres_per_pixel: f64,
        origin_px: (f64, f64),
    ) -> View {
        let (cx, cy) = origin_px;
        let m = metres_per_pixel;
        View {
            x: [(-0.5 - cx) * m, (width as f64 - 0.5 - cx) * m],
            y: [(cy - height as f64 + 0.5) * m, (cy + 0.5) * m],
        }
    }

    /// The view of a camera of `size` (width, height) pixels with the scale and origin of
    /// `units`, if both its size and its scale are known.
    pub fn of_units(size: Option<(u32, u32)>, units: &Units) -> Option<View> {
        let ((w, h), m) = size.zip(units.metres_per_pixel)?;
        Some(View::of_camera(w, h, m, units.origin_px))
    }

    /// Whether the view holds the plate point (x, y) [m] (its edges included).
    pub fn sees(&self, x: f64, y: f64) -> bool {
        x >= self.x[0] && x <= self.x[1] && y >= self.y[0] && y <= self.y[1]
    }

    /// Checks the rectangle: finite edges, each pair increasing.
    pub fn validate(&self) -> Result<()> {
        check_range("view x", self.x[0], -1e6, 1e6)?;
        check_range("view x", self.x[1], self.x[0], 1e6)?;
        check_range("view y", self.y[0], -1e6, 1e6)?;
        check_range("view y", self.y[1], self.y[0], 1e6)
    }

    /// `tracks` as this camera sees them: each sphere's samples inside the view, its id kept
    /// across the gaps while it is out of view (as `render --truth` writes them), spheres never
    /// seen left out.
    pub fn observe(&self, tracks: Tracks) -> Tracks {
        let seen = tracks
            .tracks
            .into_iter()
            .map(|mut t| {
                let keep: Vec<bool> =
                    t.x.iter()
                        .zip(&t.y)
                        .map(|(&x, &y)| self.sees(x, y))
                        .collect();
                let pick = |v: Vec<f64>| -> Vec<f64> {
                    v.into_iter()
                        .zip(&keep)
                        .filter(|(_, k)| **k)
                        .map(|(v, _)| v)
                        .collect()
                };
                t.frames = t
                    .frames
                    .into_iter()
                    .zip(&keep)
                    .filter(|(_, k)| **k)
                    .map(|(f, _)| f)
                    .collect();
                t.x = pick(t.x);
                t.y = pick(t.y);
                t
            })
            .filter(|t| !t.frames.is_empty())
            .collect();
        Tracks {
            frame_interval: tracks.frame_interval,
            tracks: seen,
        }
    }
}

impl Default for KickSearch {
    fn default() -> Self {
        KickSearch {
            fraction_range: [0.02, 1.0],
            retention_range: [0.0, 0.97],
            grid: 7,
            iterations: 40,
            duration: 60.0,
            seed: 1,
            repeats: 3,
            fps: 125.0,
            view: None,
        }
    }
}

impl KickSearch {
    /// Evaluations (runs of the scene) the search makes, about: the grid's, each fit's three
    /// starting vertices and one and a half per Nelder-Mead iteration (one to four each; the
    /// search stops early once the simplex has shrunk), the answer's, and the goodness's runs
    /// of the answer (at least three seeds, each as long as the video).
    pub fn evaluations(&self) -> usize {
        let per_fit = 3 + (3 * self.iterations).div_ceil(2);
        self.grid * self.grid + (self.repeats + 1) * per_fit + 1 + (self.repeats + 1).max(3)
    }
}

/// One evaluation of the objective.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Evaluation {
    /// `kicks.fraction` [-].
    pub fraction: f64,
    /// `kicks.retention` [-].
    pub retention: f64,
    /// KS distance of the speeds plus RMS difference of ln MSD [-].
    pub objective: f64,
}

/// The result of [`calibrate_kicks`].
#[derive(Debug, Clone, Serialize)]
pub struct KickFit {
    /// `kicks.fraction`: the mean of the fits with each seed [-].
    pub fraction: f64,
    /// `kicks.retention`: the mean of the fits [-].
    pub retention: f64,
    /// Standard deviation of the fraction over the fits [-].
    pub fraction_std: f64,
    /// Standard deviation of the retention over the fits [-].
    pub retention_std: f64,
    /// Uncertainty of the fraction: the larger of `fraction_std` x sqrt(T_eval / T_video +
    /// 1 / fits) (the video's own realisation included) and a quarter of the range of
    /// [`Consistent`] (so that +-2 sigma spans it); module documentation [-].
    pub fraction_uncertainty: f64,
    /// Uncertainty of the retention, likewise [-].
    pub retention_uncertainty: f64,
    /// The kicks the video cannot tell from the answer.
    pub consistent: Consistent,
    /// The field of view the simulated spheres were seen through; `None`: the whole plate.
    pub view: Option<View>,
    /// How well the answer matches the video, against the seed-to-seed scatter.
    pub goodness: Goodness,
    /// Each seed's best values, (fraction, retention), the main seed first.
    pub fits: Vec<[f64; 2]>,
    /// Objective at the answer, with the main seed [-].
    pub objective: f64,
    /// Every statistic's distance from the video at the answer, with the main seed.
    pub distance: StatsDistance,
    /// Evaluations made (each a run of the scene) [-].
    pub evaluations: usize,
    /// The grid's evaluations.
    pub grid: Vec<Evaluation>,
}

impl KickSearch {
    /// Checks the search's ranges and counts, each named by its key (`fraction_range`,
    /// `retention_range`, `grid`, `iterations`, `repeats`, `duration`); the frame rate, taken
    /// from the video, is checked by [`calibrate_kicks`].
    pub fn validate(&self) -> Result<()> {
        let [f0, f1] = self.fraction_range;
        let [r0, r1] = self.retention_range;
        check_range("fraction_range", f0, 0.0, 10.0)?;
        check_range("fraction_range", f1, f0, 10.0)?;
        check_range("retention_range", r0, 0.0, 1.0)?;
        check_range("retention_range", r1, r0, 1.0)?;
        check_count("grid", self.grid as u64, 2, 100)?;
        check_count("iterations", self.iterations as u64, 0, 10_000)?;
        check_count("repeats", self.repeats as u64, 0, 100)?;
        check_range("duration", self.duration, 0.1, 1e5)?;
        Ok(())
    }
}

/// Ratio of the mean distance video-simulation to the mean distance simulation-simulation
/// above which a statistic is reported as not matched. Under a model that matches, the ratio
/// scatters about 1 (the video is one more realisation); 2 leaves room for that scatter with
/// a handful of seeds while a model off by a seed-to-seed scatter or more is caught.
pub const MISMATCH_RATIO: f64 = 2.0;

/// One statistic's distance at the answer: from the video, and between seeds.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Scatter {
    /// Mean distance of the video from the simulations at the answer [-].
    pub video: f64,
    /// Standard deviation of that distance over the seeds: how much one realisation of the
    /// simulation moves it [-].
    pub video_std: f64,
    /// Mean distance between two simulations at the answer with different seeds [-].
    pub seed_to_seed: f64,
    /// Largest distance between two such simulations [-].
    pub seed_to_seed_max: f64,
    /// `video` / `seed_to_seed` [-].
    pub ratio: f64,
}

/// The goodness of a kick fit (module documentation).
#[derive(Debug, Clone, Serialize)]
pub struct Goodness {
    /// Seeds run at the answer [-].
    pub seeds: usize,
    /// Simulated time of each, the video's [s].
    pub duration: f64,
    /// The objective (KS + ln-MSD RMS + VACF RMS).
    pub objective: Scatter,
    /// KS distance of the speeds.
    pub speed_ks: Scatter,
    /// RMS difference of ln MSD.
    pub msd_log_rms: Scatter,
    /// RMS difference of the normalised VACF.
    pub vacf_rms: Scatter,
    /// RMS difference of g(r) (not in the objective).
    pub pair_correlation_rms: Scatter,
    /// Whether every ratio is at most [`MISMATCH_RATIO`].
    pub matches: bool,
    /// What does not match, when something does not; `None` when everything does.
    pub warning: Option<String>,
}

/// The kicks that the video cannot tell from the answer: the fits, and the grid's points whose
/// objective is at most the largest distance between two simulations at the answer with
/// different seeds. If the model holds, the video's objective at the true kicks is distributed
/// as those distances are (the video is one more realisation), so the true kicks lie in this
/// set unless the video is more atypical than every pair of seeds (a test inverted into a set). A video that sees little (a small field of view, few
/// spheres) leaves a long valley of such kicks, along which the fits with each seed, all started
/// from the grid's best, need not spread.
#[derive(Debug, Clone, Serialize)]
pub struct Consistent {
    /// The objective's threshold: the largest seed-to-seed distance at the answer [-].
    pub threshold: f64,
    /// Grid points within it [-].
    pub grid_points: usize,
    /// Range of `kicks.fraction` within it (the grid's points and the fits) [-].
    pub fraction: [f64; 2],
    /// Range of `kicks.retention` within it [-].
    pub retention: [f64; 2],
}

impl Consistent {
    fn of(grid: &[Evaluation], fits: &[[f64; 2]], goodness: &Goodness) -> Consistent {
        let threshold = goodness.objective.seed_to_seed_max;
        let near: Vec<[f64; 2]> = grid
            .iter()
            .filter(|e| e.objective <= threshold)
            .map(|e| [e.fraction, e.retention])
            .collect();
        let grid_points = near.len();
        let all: Vec<[f64; 2]> = near.into_iter().chain(fits.iter().copied()).collect();
        let range = |i: usize| {
            all.iter()
                .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], p| {
                    [lo.min(p[i]), hi.max(p[i])]
                })
        };
        Consistent {
            threshold,
            grid_points,
            fraction: range(0),
            retention: range(1),
        }
    }
}

/// The distance of simulated tracks that give no statistics.
fn unseen() -> StatsDistance {
    StatsDistance {
        speed_ks: f64::INFINITY,
        msd_log_rms: f64::INFINITY,
        vacf_rms: f64::INFINITY,
        pair_correlation_rms: f64::INFINITY,
        contact_rate_relative: f64::INFINITY,
        wall_fraction_difference: None,
        persistence_time_relative: None,
        self_scattering_rms: f64::INFINITY,
        relaxation_time_relative: None,
        non_gaussian_rms: f64::INFINITY,
        kurtosis_difference: f64::INFINITY,
        structure_factor_rms: f64::INFINITY,
        hexatic_difference: f64::INFINITY,
        g6_rms: f64::INFINITY,
        cluster_size_relative: f64::INFINITY,
        number_fluctuation_exponent_difference: None,
        velocity_correlation_rms: f64::INFINITY,
        polar_order_difference: f64::INFINITY,
        free_time_relative: f64::INFINITY,
    }
}

/// The parts of a distance that [`Goodness`] compares, in its order.
fn parts(d: &StatsDistance) -> [f64; 5] {
    [
        d.speed_ks + d.msd_log_rms + d.vacf_rms,
        d.speed_ks,
        d.msd_log_rms,
        d.vacf_rms,
        d.pair_correlation_rms,
    ]
}

impl Goodness {
    /// From the video's distances to each seed's simulation and the simulations' statistics.
    fn of(video: &[StatsDistance], sims: &[TrackStats], duration: f64) -> Goodness {
        let mut pairs = Vec::new();
        for i in 0..sims.len() {
            for j in i + 1..sims.len() {
                pairs.push(parts(&sims[i].distance(&sims[j])));
            }
        }
        let video: Vec<[f64; 5]> = video.iter().map(parts).collect();
        let mean = |rows: &[[f64; 5]], k: usize| {
            rows.iter().map(|r| r[k]).sum::<f64>() / rows.len().max(1) as f64
        };
        let scatter = |k: usize| {
            let (v, s) = (mean(&video, k), mean(&pairs, k));
            let var = video.iter().map(|r| (r[k] - v).powi(2)).sum::<f64>()
                / (video.len().max(2) - 1) as f64;
            Scatter {
                video: v,
                video_std: var.sqrt(),
                seed_to_seed: s,
                seed_to_seed_max: pairs.iter().map(|r| r[k]).fold(0.0, f64::max),
                ratio: if s > 0.0 {
                    v / s
                } else if v > 0.0 {
                    f64::INFINITY
                } else {
                    1.0
                },
            }
        };
        let names = [
            "the objective",
            "speed KS",
            "ln-MSD RMS",
            "VACF RMS",
            "g(r) RMS",
        ];
        let all: Vec<Scatter> = (0..5).map(scatter).collect();
        let off: Vec<String> = names
            .iter()
            .zip(&all)
            .filter(|(_, s)| s.ratio.is_nan() || s.ratio > MISMATCH_RATIO)
            .map(|(n, s)| {
                format!(
                    "{n} {:.3} against {:.3} between seeds ({:.1}x)",
                    s.video, s.seed_to_seed, s.ratio
                )
            })
            .collect();
        let off = if sims.len() < 2 {
            vec![format!(
                "no seed-to-seed scatter: {} of the runs at the answer gave statistics",
                sims.len()
            )]
        } else {
            off
        };
        let warning = (!off.is_empty()).then(|| {
            format!(
                "the model does not match the video at the answer: {} (more than {MISMATCH_RATIO}x \
                 the seed-to-seed scatter of {} runs of {duration:.1} s): the kicks found are the \
                 nearest the model gets, not a match",
                off.join(", "),
                sims.len()
            )
        });
        Goodness {
            seeds: sims.len(),
            duration,
            objective: all[0],
            speed_ks: all[1],
            msd_log_rms: all[2],
            vacf_rms: all[3],
            pair_correlation_rms: all[4],
            matches: off.is_empty(),
            warning,
        }
    }
}

/// The statistics of `scene` run for `duration` [s] with `kicks` and `seed`, sampled at `fps`.
pub fn simulated_stats(
    scene: &Scene,
    opts: &RunOptions,
    stats: &StatsOptions,
    kicks: Kicks,
    seed: u64,
    duration: f64,
    fps: f64,
) -> Result<TrackStats> {
    observed_stats(scene, opts, stats, kicks, seed, duration, fps, None)
}

/// As [`simulated_stats`], the spheres seen through `view` (the whole plate if `None`).
#[allow(clippy::too_many_arguments)]
pub fn observed_stats(
    scene: &Scene,
    opts: &RunOptions,
    stats: &StatsOptions,
    kicks: Kicks,
    seed: u64,
    duration: f64,
    fps: f64,
    view: Option<&View>,
) -> Result<TrackStats> {
    Ok(
        observed_tracks(scene, opts, kicks, seed, duration, fps, view)?
            .stats(stats, "the simulated tracks")?,
    )
}

/// The tracks of `scene` run for `duration` [s] with `kicks` and `seed`, sampled at `fps` and
/// seen through `view` (the whole plate if `None`).
pub fn observed_tracks(
    scene: &Scene,
    opts: &RunOptions,
    kicks: Kicks,
    seed: u64,
    duration: f64,
    fps: f64,
    view: Option<&View>,
) -> Result<Tracks> {
    let mut sc = scene.clone();
    sc.kicks = kicks;
    sc.seed = seed;
    sc.duration = duration;
    let mut sampler = TrackSampler::new(fps);
    let opts = RunOptions {
        duration: None,
        ..opts.clone()
    };
    run(&sc, &opts, &mut sampler)?;
    let tracks = sampler.into_tracks();
    Ok(match view {
        Some(v) => v.observe(tracks),
        None => tracks,
    })
}

/// The statistics of simulated tracks, `None` when they cannot give any (fewer than two
/// spheres seen, or fewer than two frames: kicks too weak to bring the spheres into the
/// view); other errors are errors.
fn stats_if_seen(tracks: &Tracks, stats: &StatsOptions) -> Result<Option<TrackStats>> {
    let source = "the simulated tracks";
    if tracks.check(source).is_err() {
        return Ok(None);
    }
    Ok(tracks.stats(stats, source).map(Some)?)
}

/// Fits the kicks of `scene` to the `video` statistics (see the module's documentation).
#[allow(
    clippy::too_many_lines,
    reason = "the fit's steps (grid, refinements per seed, goodness at the answer, uncertainty) share the objective and its evaluation count"
)]
pub fn calibrate_kicks(
    scene: &Scene,
    video: &TrackStats,
    search: &KickSearch,
    opts: &RunOptions,
    stats: &StatsOptions,
) -> Result<KickFit> {
    let [f0, f1] = search.fraction_range;
    let [r0, r1] = search.retention_range;
    search.validate()?;
    check_range("fps", search.fps, 1e-3, 1e5)?;
    if let Some(v) = &search.view {
        v.validate()?;
    }
    if !scene.plate.hot {
        return Err(Error::invalid(
            "scene plate.hot",
            false,
            "a hot plate: only a hot plate kicks",
        ));
    }
    let mut evaluations = 0usize;
    let mut objective = |f: f64, r: f64, seed: u64| -> Result<(f64, StatsDistance)> {
        let f = f.clamp(f0, f1);
        let r = r.clamp(r0, r1);
        let kicks = Kicks {
            fraction: f,
            retention: r,
        };
        let t = observed_tracks(
            scene,
            opts,
            kicks,
            seed,
            search.duration,
            search.fps,
            search.view.as_ref(),
        )?;
        evaluations += 1;
        let Some(s) = stats_if_seen(&t, stats)? else {
            // Nothing to compare: as far from the video as can be.
            return Ok((f64::MAX, unseen()));
        };
        let d = video.distance(&s);
        let j = d.speed_ks + d.msd_log_rms + d.vacf_rms;
        Ok((if j.is_finite() { j } else { f64::MAX }, d))
    };
    let n = search.grid;
    let at = |lo: f64, hi: f64, k: usize| lo + (hi - lo) * k as f64 / (n - 1) as f64;
    let mut grid = Vec::with_capacity(n * n);
    for i in 0..n {
        for k in 0..n {
            let (f, r) = (at(f0, f1, i), at(r0, r1, k));
            let (j, _) = objective(f, r, search.seed)?;
            grid.push(Evaluation {
                fraction: f,
                retention: r,
                objective: j,
            });
        }
    }
    let best = *grid
        .iter()
        .min_by(|a, b| a.objective.total_cmp(&b.objective))
        .expect("a grid of at least 4 points");
    let step = [(f1 - f0) / (n - 1) as f64, (r1 - r0) / (n - 1) as f64];
    let refine = |seed: u64,
                  objective: &mut dyn FnMut(f64, f64, u64) -> Result<(f64, StatsDistance)>|
     -> Result<[f64; 3]> {
        nelder_mead(
            [best.fraction, best.retention],
            [0.5 * step[0], 0.5 * step[1]],
            search.iterations,
            |p| Ok(objective(p[0], p[1], seed)?.0),
        )
    };
    let mut fits = Vec::new();
    for k in 0..=search.repeats {
        let [f, r, _] = refine(search.seed + k as u64, &mut objective)?;
        fits.push([f.clamp(f0, f1), r.clamp(r0, r1)]);
    }
    let mean = |i: usize| fits.iter().map(|p| p[i]).sum::<f64>() / fits.len() as f64;
    let std = |i: usize| {
        if fits.len() < 2 {
            return f64::NAN;
        }
        let m = mean(i);
        (fits.iter().map(|p| (p[i] - m).powi(2)).sum::<f64>() / (fits.len() - 1) as f64).sqrt()
    };
    let (fraction, retention) = (mean(0), mean(1));
    let (objective_value, distance) = objective(fraction, retention, search.seed)?;
    // The goodness: the answer run for the video's length with at least three seeds.
    let seeds = (search.repeats + 1).max(3);
    let video_duration = video.duration.max(1.0 / search.fps);
    let mut sims = Vec::with_capacity(seeds);
    for k in 0..seeds {
        let t = observed_tracks(
            scene,
            opts,
            Kicks {
                fraction,
                retention,
            },
            search.seed + k as u64,
            video_duration,
            search.fps,
            search.view.as_ref(),
        )?;
        // A seed whose spheres the camera never sees twice has no statistics: left out.
        if let Some(s) = stats_if_seen(&t, stats)? {
            sims.push(s);
        }
    }
    evaluations += seeds;
    let to_video: Vec<StatsDistance> = sims.iter().map(|s| video.distance(s)).collect();
    let goodness = Goodness::of(&to_video, &sims, video_duration);
    let inflate = (search.duration / video_duration + 1.0 / fits.len() as f64).sqrt();
    let consistent = Consistent::of(&grid, &fits, &goodness);
    let uncertainty = |i: usize| {
        let spread = std(i) * inflate;
        let range = if i == 0 {
            consistent.fraction
        } else {
            consistent.retention
        };
        spread.max(0.25 * (range[1] - range[0]))
    };
    Ok(KickFit {
        fraction,
        retention,
        fraction_std: std(0),
        retention_std: std(1),
        fraction_uncertainty: uncertainty(0),
        retention_uncertainty: uncertainty(1),
        consistent,
        view: search.view,
        goodness,
        fits,
        objective: objective_value,
        distance,
        evaluations,
        grid,
    })
}

/// Nelder-Mead minimisation in two dimensions from `start` with initial steps `step`, for at
/// most `iterations` iterations; returns (x, y, f) of the best vertex.
fn nelder_mead(
    start: [f64; 2],
    step: [f64; 2],
    iterations: usize,
    mut f: impl FnMut([f64; 2]) -> Result<f64>,
) -> Result<[f64; 3]> {
    let mut simplex: Vec<([f64; 2], f64)> = Vec::with_capacity(3);
    for p in [
        start,
        [start[0] + step[0], start[1]],
        [start[0], start[1] + step[1]],
    ] {
        let v = f(p)?;
        simplex.push((p, v));
    }
    let lerp =
        |a: [f64; 2], b: [f64; 2], t: f64| [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    for _ in 0..iterations {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        let (best, worst) = (simplex[0], simplex[2]);
        let centre = lerp(simplex[0].0, simplex[1].0, 0.5);
        let reflect = lerp(worst.0, centre, 2.0);
        let fr = f(reflect)?;
        if fr < best.1 {
            let expand = lerp(worst.0, centre, 3.0);
            let fe = f(expand)?;
            simplex[2] = if fe < fr { (expand, fe) } else { (reflect, fr) };
        } else if fr < simplex[1].1 {
            simplex[2] = (reflect, fr);
        } else {
            let contract = lerp(worst.0, centre, 0.5);
            let fc = f(contract)?;
            if fc < worst.1 {
                simplex[2] = (contract, fc);
            } else {
                for vertex in simplex.iter_mut().skip(1) {
                    let p = lerp(best.0, vertex.0, 0.5);
                    *vertex = (p, f(p)?);
                }
            }
        }
        let size = (simplex[1].0[0] - simplex[0].0[0])
            .abs()
            .max((simplex[2].0[0] - simplex[0].0[0]).abs())
            / step[0].abs().max(1e-300)
            + (simplex[1].0[1] - simplex[0].0[1])
                .abs()
                .max((simplex[2].0[1] - simplex[0].0[1]).abs())
                / step[1].abs().max(1e-300);
        if size < 1e-3 {
            break;
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    Ok([simplex[0].0[0], simplex[0].0[1], simplex[0].1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use leidenfrost_tracks::Track;

    #[test]
    fn a_camera_view_covers_its_pixels_and_keeps_ids_across_gaps() {
        // 100 x 80 px of 1 mm, the plate's centre at the image centre: x in [-50, 50] mm,
        // y in [-40, 40] mm.
        let v = View::of_camera(100, 80, 1e-3, (49.5, 39.5));
        for (got, want) in [(v.x, [-0.05, 0.05]), (v.y, [-0.04, 0.04])] {
            assert!((got[0] - want[0]).abs() < 1e-15 && (got[1] - want[1]).abs() < 1e-15);
        }
        // Off-centre origin: the plate's centre filmed at pixel (0, 0), the image's top left.
        let corner = View::of_camera(100, 80, 1e-3, (0.0, 0.0));
        assert!(corner.sees(0.0, 0.0) && corner.sees(0.09, -0.07) && !corner.sees(-0.001, 0.0));
        // A sphere crossing out of the view and back: two stretches, one id, a gap between.
        let xs = [0.0, 0.03, 0.06, 0.09, 0.06, 0.03, 0.0, 0.2];
        let tracks = Tracks {
            frame_interval: 0.01,
            tracks: vec![
                Track {
                    id: 4,
                    frames: (10..18).collect(),
                    x: xs.to_vec(),
                    y: vec![0.0; 8],
                },
                Track {
                    id: 5,
                    frames: vec![0, 1],
                    x: vec![1.0, 1.1],
                    y: vec![0.0, 0.0],
                },
            ],
        };
        let seen = v.observe(tracks);
        assert_eq!(seen.tracks.len(), 1, "a sphere never in view is left out");
        let t = &seen.tracks[0];
        assert_eq!(t.id, 4);
        assert_eq!(t.frames, vec![10, 11, 15, 16]);
        assert_eq!(t.x, vec![0.0, 0.03, 0.03, 0.0]);
        assert_eq!(seen.frame_interval, 0.01);
    }

    #[test]
    fn nelder_mead_finds_the_minimum_of_a_quadratic() {
        let [x, y, v] = nelder_mead([0.0, 0.0], [0.5, 0.5], 200, |p| {
            Ok((p[0] - 0.3).powi(2) + 3.0 * (p[1] + 0.7).powi(2) + 1.0)
        })
        .unwrap();
        assert!((x - 0.3).abs() < 1e-3 && (y + 0.7).abs() < 1e-3 && (v - 1.0).abs() < 1e-6);
    }
}
