//! # leidenfrost-tracks
//!
//! Statistics of horizontal (x, y) tracks of many spheres, simulated or filmed from above: the
//! quantities active-matter papers compare, computed as trackpy computes them where trackpy has
//! them (and as freud does for structure), so a filmed dataset and a simulated one can be set
//! side by side. It depends on nothing of the simulator (no chain model, rapier or rerun).
//!
//! - [`msd`]: the mean-squared displacement, time-averaged per particle over all pairs of frames
//!   present (gaps allowed), then ensemble-averaged with trackpy's weights (`trackpy.emsd`); fitted
//!   exponents at short and long lags and the effective diffusion coefficient.
//! - [`velocity`]: velocities by finite differences at the frame rate (as a video gives them),
//!   their autocorrelation, persistence time and Green-Kubo diffusion coefficient, and the
//!   speed distribution.
//! - [`pairs`]: the 2-D pair correlation g(r) with edge correction (trackpy's
//!   `pair_correlation_2d` for a box, the same idea for a disc), the rate of sphere-sphere
//!   contacts, and the time spent near a wall.
//! - [`motion`]: the self-intermediate scattering function F_s(k, t) and its relaxation time,
//!   the non-Gaussian parameter α₂(t), the self van Hove distribution G_s(r, t), and each
//!   velocity component's distribution with its kurtosis.
//! - [`structure`]: the static structure factor S(k), the hexatic order ψ₆ and g₆(r), cluster
//!   sizes, number fluctuations ΔN against ⟨N⟩, the velocity correlation C_vv(r) and polar order.
//! - [`collisions`]: the time between a sphere's contacts and its free path.
//! - [`drift`]: trackpy's `compute_drift`, and its subtraction.
//! - [`read`]: trackpy's CSV (`frame, particle, x, y`, pixels) and this project's tracks CSV
//!   (`t, id, x, y, ...`, metres), with errors naming the line and column.
//!
//! Positions are in metres and times in seconds throughout; a dataset is a set of [`Track`]s
//! sampled at whole frames of one frame interval.

pub mod collisions;
pub mod drift;
pub mod error;
pub mod motion;
pub mod msd;
pub mod pairs;
pub mod read;
pub mod structure;
pub mod velocity;

pub use read::MAX_FRAME_SPAN;

use crate::error::{Error, Result};
use serde::Serialize;

/// One particle's track: positions at increasing whole frames (gaps allowed).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Track {
    /// The particle's id in the source.
    pub id: i64,
    /// Frames, strictly increasing [-].
    pub frames: Vec<i64>,
    /// Horizontal positions, one per frame [m].
    pub x: Vec<f64>,
    /// Horizontal positions, one per frame [m].
    pub y: Vec<f64>,
}

impl Track {
    /// Frames from the first to the last, inclusive [-].
    pub fn span(&self) -> i64 {
        match (self.frames.first(), self.frames.last()) {
            (Some(a), Some(b)) => b - a + 1,
            _ => 0,
        }
    }
}

/// A dataset: tracks sampled every `frame_interval` seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracks {
    /// Time between frames [s] (1 / frames per second).
    pub frame_interval: f64,
    /// The particles' tracks, by increasing id.
    pub tracks: Vec<Track>,
}

/// The region the sphere centres move in, centred on the origin, for the edge correction of
/// g(r) and the time near a wall.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Arena {
    /// The rectangle spanned by all positions (trackpy's default box); no wall.
    BoundingBox,
    /// A square of half-side `half` [m] (a flat plate), walled if `wall`.
    Square {
        /// Half the side [m].
        half: f64,
        /// Whether a rim wall bounds it.
        wall: bool,
    },
    /// A disc of radius `radius` [m] (the paper's dish seen from above), walled if `wall`.
    Disc {
        /// Radius [m].
        radius: f64,
        /// Whether a rim wall bounds it.
        wall: bool,
    },
}

/// How to compute the statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct StatsOptions {
    /// Sphere diameter [m]: the contact distance, the wall distance, the g(r) scale.
    pub diameter: f64,
    /// Longest lag of the MSD and VACF [frames]; `None`: half the longest track's span.
    pub max_lag: Option<usize>,
    /// Subtract the drift (trackpy's `compute_drift`) before anything else.
    pub subtract_drift: bool,
    /// Where the centres move (edge correction, walls).
    pub arena: Arena,
    /// Largest pair distance of g(r) [m]; `None`: five diameters.
    pub pair_cutoff: Option<f64>,
    /// Bin width of g(r) [m]; `None`: a tenth of a diameter.
    pub pair_bin: Option<f64>,
    /// Bins of the speed histogram and of each velocity component's [-].
    pub speed_bins: usize,
    /// Wavenumbers of F_s(k, t) [1/m]; empty: 2π / diameter.
    pub wavenumbers: Vec<f64>,
    /// Lags of the van Hove distribution [frames] (those beyond the longest lag left out).
    pub van_hove_lags: Vec<usize>,
    /// Largest |k| of S(k) [1/m]; `None`: 4 × 2π / diameter.
    pub k_max: Option<f64>,
    /// Bins of S(k) [-].
    pub k_bins: usize,
    /// Contact distance of the clusters [m]; `None`: 1.1 diameters (spheres seen from above
    /// rarely touch in the same frame: a tenth of a diameter of slack).
    pub cluster_distance: Option<f64>,
    /// Most frames of the structure statistics (S(k), ψ₆, clusters, ΔN, C_vv), evenly spaced
    /// [-].
    pub structure_frames: usize,
}

/// Most bins of g(r) (`pair_cutoff / pair_bin`) [-]: the histogram is sized by them.
pub const MAX_PAIR_BINS: f64 = 1e5;

/// Accepted range of g(r)'s largest distance [m].
pub const PAIR_CUTOFF_RANGE: [f64; 2] = [1e-9, 1e3];

/// Refuses a cutoff outside [`PAIR_CUTOFF_RANGE`] or a bin width outside
/// [cutoff / [`MAX_PAIR_BINS`], cutoff], named `pair_cutoff` and `pair_bin`.
fn check_pair_range(cutoff: f64, bin: f64) -> Result<()> {
    crate::error::check_range(
        "pair_cutoff",
        cutoff,
        PAIR_CUTOFF_RANGE[0],
        PAIR_CUTOFF_RANGE[1],
    )?;
    crate::error::check_range("pair_bin", bin, cutoff / MAX_PAIR_BINS, cutoff)
}

/// Most MSD values held at once: lags summed over particles, each lag the smaller of the
/// longest lag and the particle's span [-] (with its pair count and weight, ~1.2 GB).
pub const MAX_LAG_VALUES: u64 = 50_000_000;

impl StatsOptions {
    /// The pair statistics' cutoff and bin width [m] (defaults: five and a tenth of a
    /// diameter).
    pub fn pair_range(&self) -> (f64, f64) {
        (
            self.pair_cutoff.unwrap_or(5.0 * self.diameter),
            self.pair_bin.unwrap_or(0.1 * self.diameter),
        )
    }

    /// Checks the options, each named by its key (`diameter`, `max_lag`, `pair_cutoff`,
    /// `pair_bin`, `speed_bins`): a front end checks them before it reads any data. Every size
    /// they set is bounded here: g(r) has at most [`MAX_PAIR_BINS`] bins.
    pub fn validate(&self) -> Result<()> {
        crate::error::check_range("diameter", self.diameter, 1e-9, 1e3)?;
        self.validate_given()?;
        let (cutoff, bin) = self.pair_range();
        check_pair_range(cutoff, bin)?;
        let (k_max, _) = self.k_range();
        crate::error::check_range("k_max", k_max, 1e-9, 1e12)?;
        crate::error::check_range("cluster_distance", self.cluster_distance(), 1e-9, 1e3)
    }

    /// Checks the options a user gives, as given, without the defaults that follow from the
    /// diameter (which may come from a file): a front end checks its flags with this before it
    /// reads anything, and [`StatsOptions::validate`] once the diameter is known.
    pub fn validate_given(&self) -> Result<()> {
        if let Some(m) = self.max_lag {
            crate::error::check_count("max_lag", m as u64, 1, MAX_FRAME_SPAN as u64)?;
        }
        if let Some(cutoff) = self.pair_cutoff {
            crate::error::check_range(
                "pair_cutoff",
                cutoff,
                PAIR_CUTOFF_RANGE[0],
                PAIR_CUTOFF_RANGE[1],
            )?;
            if let Some(bin) = self.pair_bin {
                check_pair_range(cutoff, bin)?;
            }
        }
        crate::error::check_count("speed_bins", self.speed_bins as u64, 1, 10_000)?;
        crate::error::check_count("wavenumber", self.wavenumbers.len() as u64, 0, 16)?;
        for &k in &self.wavenumbers {
            crate::error::check_range("wavenumber", k, 1e-9, 1e12)?;
        }
        crate::error::check_count("van_hove_lag", self.van_hove_lags.len() as u64, 0, 16)?;
        for &m in &self.van_hove_lags {
            crate::error::check_count("van_hove_lag", m as u64, 1, MAX_FRAME_SPAN as u64)?;
        }
        if let Some(k_max) = self.k_max {
            crate::error::check_range("k_max", k_max, 1e-9, 1e12)?;
        }
        crate::error::check_count("k_bins", self.k_bins as u64, 1, 10_000)?;
        if let Some(d) = self.cluster_distance {
            crate::error::check_range("cluster_distance", d, 1e-9, 1e3)?;
        }
        crate::error::check_count(
            "structure_frames",
            self.structure_frames as u64,
            1,
            1_000_000,
        )?;
        Ok(())
    }

    /// S(k)'s largest |k| [1/m] and bins.
    pub fn k_range(&self) -> (f64, usize) {
        (
            self.k_max
                .unwrap_or(4.0 * std::f64::consts::TAU / self.diameter),
            self.k_bins,
        )
    }

    /// The clusters' contact distance [m].
    pub fn cluster_distance(&self) -> f64 {
        self.cluster_distance.unwrap_or(1.1 * self.diameter)
    }

    /// F_s's wavenumbers [1/m].
    pub fn fs_wavenumbers(&self) -> Vec<f64> {
        if self.wavenumbers.is_empty() {
            vec![std::f64::consts::TAU / self.diameter]
        } else {
            self.wavenumbers.clone()
        }
    }

    /// Defaults for spheres of `diameter` [m] in `arena`.
    pub fn new(diameter: f64, arena: Arena) -> Self {
        StatsOptions {
            diameter,
            max_lag: None,
            subtract_drift: false,
            arena,
            pair_cutoff: None,
            pair_bin: None,
            speed_bins: 40,
            wavenumbers: Vec::new(),
            van_hove_lags: vec![1, 10, 100],
            k_max: None,
            k_bins: 80,
            cluster_distance: None,
            structure_frames: 200,
        }
    }
}

/// Every statistic of one dataset.
#[derive(Debug, Clone, Serialize)]
pub struct TrackStats {
    /// Particles [-].
    pub particles: usize,
    /// Distinct frames with at least one particle [-].
    pub frames: usize,
    /// Rows (particle-frames) [-].
    pub rows: usize,
    /// Time between frames [s].
    pub frame_interval: f64,
    /// From the first frame to the last [s].
    pub duration: f64,
    /// Whether the drift was subtracted.
    pub drift_subtracted: bool,
    /// Mean-squared displacement and its fits.
    pub msd: msd::Msd,
    /// Velocity autocorrelation, persistence, Green-Kubo diffusion.
    pub vacf: velocity::Vacf,
    /// Horizontal speed distribution.
    pub speed: velocity::Speeds,
    /// Pair correlation g(r).
    pub pair_correlation: pairs::PairCorrelation,
    /// Sphere-sphere contacts (centres closer than a diameter) per sphere per second [1/s].
    pub contact_rate: f64,
    /// Share of sphere-frames whose edge is within one diameter of a wall (centre within 1.5
    /// diameters); `None` without a wall [-].
    pub wall_fraction: Option<f64>,
    /// F_s(k, t), α₂(t), G_s(r, t).
    pub displacements: motion::Displacements,
    /// Each velocity component's distribution.
    pub velocity_components: motion::VelocityComponents,
    /// S(k), ψ₆, g₆(r), clusters, ΔN, C_vv(r), polar order.
    pub structure: structure::Structure,
    /// Time between contacts and free path.
    pub collisions: collisions::Collisions,
}

/// Distances between two datasets' statistics, one per statistic.
#[derive(Debug, Clone, Serialize)]
pub struct StatsDistance {
    /// Two-sample Kolmogorov-Smirnov statistic of the speed distributions (largest difference
    /// of the cumulative distributions) [-].
    pub speed_ks: f64,
    /// Root-mean-square difference of ln MSD over the common lags [-] (a relative difference).
    pub msd_log_rms: f64,
    /// Root-mean-square difference of the normalised VACF over the common lags [-].
    pub vacf_rms: f64,
    /// Root-mean-square difference of g(r) over the common bins [-].
    pub pair_correlation_rms: f64,
    /// |a - b| / mean of the contact rates [-]; 0 if both are 0.
    pub contact_rate_relative: f64,
    /// |a - b| of the wall fractions; `None` unless both have one [-].
    pub wall_fraction_difference: Option<f64>,
    /// |a - b| / mean of the persistence times; `None` unless both have one [-].
    pub persistence_time_relative: Option<f64>,
    /// RMS difference of F_s(k, t) over the common lags, at the first wavenumber if both have
    /// it [-].
    pub self_scattering_rms: f64,
    /// |a - b| / mean of the first wavenumber's relaxation times; `None` unless both have one.
    pub relaxation_time_relative: Option<f64>,
    /// RMS difference of α₂(t) over the common lags [-].
    pub non_gaussian_rms: f64,
    /// |a - b| of the velocity components' kurtosis, the mean of x and y [-].
    pub kurtosis_difference: f64,
    /// RMS difference of S(k) over the common bins [-].
    pub structure_factor_rms: f64,
    /// |a - b| of the global hexatic order [-].
    pub hexatic_difference: f64,
    /// RMS difference of g₆(r) over the common bins [-].
    pub g6_rms: f64,
    /// |a - b| / mean of the mean cluster sizes [-].
    pub cluster_size_relative: f64,
    /// |a - b| of the number-fluctuation exponents; `None` unless both have one [-].
    pub number_fluctuation_exponent_difference: Option<f64>,
    /// RMS difference of C_vv(r) over the common bins [-].
    pub velocity_correlation_rms: f64,
    /// |a - b| of the polar order [-].
    pub polar_order_difference: f64,
    /// |a - b| / mean of the mean free times [-] (NaN unless both have one).
    pub free_time_relative: f64,
}

impl Tracks {
    /// Checks the dataset can give statistics: at least two particles, two frames, and not
    /// every position the same point. `source` names it in messages.
    pub fn check(&self, source: &str) -> Result<()> {
        if !(self.frame_interval.is_finite() && self.frame_interval > 0.0) {
            return Err(Error::invalid(
                &format!("{source}: frame interval"),
                self.frame_interval,
                "a positive time between frames [s]",
            ));
        }
        if self.tracks.len() < 2 {
            return Err(Error::invalid(
                &format!("{source}: column particle"),
                format!("{} particle(s)", self.tracks.len()),
                "at least two particles (pair statistics need two)",
            ));
        }
        let frames = self.frame_numbers();
        if frames.len() < 2 {
            return Err(Error::invalid(
                &format!("{source}: column frame"),
                format!("{} frame(s)", frames.len()),
                "at least two frames (displacements need two)",
            ));
        }
        let first = (self.tracks[0].x[0], self.tracks[0].y[0]);
        let all_same = self
            .tracks
            .iter()
            .all(|t| t.x.iter().zip(&t.y).all(|p| (*p.0, *p.1) == first));
        if all_same {
            return Err(Error::invalid(
                &format!("{source}: columns x, y"),
                format!("every position at ({}, {})", first.0, first.1),
                "positions that are not all the same point",
            ));
        }
        Ok(())
    }

    /// Refuses a longest lag `max_lag` (`given` by the user, or the default) whose MSD values
    /// over all particles exceed [`MAX_LAG_VALUES`], naming `max_lag` and the largest lag that
    /// fits.
    pub fn check_lag_values(&self, max_lag: usize, given: bool) -> Result<()> {
        let values = |lag: usize| -> u64 {
            self.tracks
                .iter()
                .filter(|t| t.frames.len() >= 2)
                .map(|t| (lag as u64).min((t.span() - 1).max(0) as u64))
                .sum()
        };
        if values(max_lag) <= MAX_LAG_VALUES {
            return Ok(());
        }
        // The largest lag that fits, by bisection (values grows with the lag).
        let (mut lo, mut hi) = (0usize, max_lag);
        while hi - lo > 1 {
            let mid = lo + (hi - lo) / 2;
            if values(mid) <= MAX_LAG_VALUES {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Err(Error::key(
            "max_lag",
            if given {
                max_lag.to_string()
            } else {
                format!("{max_lag} (the default: half the longest track)")
            },
            &format!(
                "[1, {lo}] for these {} particles: at most {MAX_LAG_VALUES} MSD values \
                 (lags summed over particles) are held",
                self.tracks.len()
            ),
        ))
    }

    /// The distinct frames with at least one particle, increasing.
    pub fn frame_numbers(&self) -> Vec<i64> {
        let mut f: Vec<i64> = self
            .tracks
            .iter()
            .flat_map(|t| t.frames.iter().copied())
            .collect();
        f.sort_unstable();
        f.dedup();
        f
    }

    /// Every row (particle-frame) [-].
    pub fn rows(&self) -> usize {
        self.tracks.iter().map(|t| t.frames.len()).sum()
    }

    /// The positions frame by frame, for each frame present (increasing).
    pub fn by_frame(&self) -> Vec<pairs::Frame> {
        let mut rows: Vec<(i64, usize, f64, f64)> = self
            .tracks
            .iter()
            .enumerate()
            .flat_map(|(k, t)| {
                t.frames
                    .iter()
                    .zip(t.x.iter().zip(&t.y))
                    .map(move |(&f, (&x, &y))| (f, k, x, y))
            })
            .collect();
        rows.sort_by_key(|r| (r.0, r.1));
        let mut out: Vec<pairs::Frame> = Vec::new();
        for (f, k, x, y) in rows {
            match out.last_mut() {
                Some(frame) if frame.frame == f => {
                    frame.ids.push(k);
                    frame.points.push((x, y));
                }
                _ => out.push(pairs::Frame {
                    frame: f,
                    ids: vec![k],
                    points: vec![(x, y)],
                }),
            }
        }
        out
    }

    /// Every statistic, after checking the dataset (`source` names it).
    pub fn stats(&self, opts: &StatsOptions, source: &str) -> Result<TrackStats> {
        opts.validate()?;
        self.check(source)?;
        let owned;
        let data = if opts.subtract_drift {
            owned = drift::subtract(self, &drift::compute(self));
            &owned
        } else {
            self
        };
        let longest = data.tracks.iter().map(Track::span).max().unwrap_or(0);
        let max_lag = opts
            .max_lag
            .unwrap_or((longest / 2).max(1) as usize)
            .clamp(1, (longest - 1).max(1) as usize);
        data.check_lag_values(max_lag, opts.max_lag.is_some())?;
        let frames = data.frame_numbers();
        let by_frame = data.by_frame();
        let d = opts.diameter;
        let (cutoff, bin) = opts.pair_range();
        let arena = pairs::Region::of(opts.arena, &by_frame);
        let (k_max, k_bins) = opts.k_range();
        let structure_opts = structure::StructureOptions {
            diameter: d,
            k_max,
            k_bins,
            cutoff,
            bin,
            cluster_distance: opts.cluster_distance(),
            frames: opts.structure_frames,
        };
        Ok(TrackStats {
            particles: data.tracks.len(),
            frames: frames.len(),
            rows: data.rows(),
            frame_interval: data.frame_interval,
            duration: (frames[frames.len() - 1] - frames[0]) as f64 * data.frame_interval,
            drift_subtracted: opts.subtract_drift,
            msd: msd::ensemble(data, max_lag),
            vacf: velocity::vacf(data, max_lag),
            speed: velocity::speeds(data, opts.speed_bins.max(1)),
            pair_correlation: pairs::pair_correlation(&by_frame, &arena, cutoff, bin),
            contact_rate: pairs::contact_rate(&by_frame, d, data.frame_interval),
            wall_fraction: pairs::wall_fraction(&by_frame, &arena, d),
            displacements: motion::displacements(
                data,
                max_lag,
                &opts.fs_wavenumbers(),
                &opts.van_hove_lags,
            ),
            velocity_components: motion::velocity_components(data, opts.speed_bins.max(1)),
            structure: structure::structure(
                &by_frame,
                &arena,
                data.frame_interval,
                &structure_opts,
            ),
            collisions: collisions::collisions(data, &by_frame, d),
        })
    }
}

/// One curve of a statistic, for tables and figures.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// The statistic (`msd`, `self_scattering`, `structure_factor`, ...).
    pub statistic: &'static str,
    /// Its parameter where it has one (the wavenumber [1/m] of F_s, the lag [s] of G_s), else
    /// NaN.
    pub parameter: f64,
    /// Abscissae (in the statistic's units: [s], [m], [1/m], [-]).
    pub x: Vec<f64>,
    /// Values.
    pub y: Vec<f64>,
}

impl TrackStats {
    /// Every curve of these statistics: x and y columns of each (histograms at bin centres),
    /// in SI units.
    pub fn curves(&self) -> Vec<Curve> {
        let centres =
            |e: &[f64]| -> Vec<f64> { e.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect() };
        let c = |statistic, parameter, x: &[f64], y: &[f64]| Curve {
            statistic,
            parameter,
            x: x.to_vec(),
            y: y.to_vec(),
        };
        let nan = f64::NAN;
        let d = &self.displacements;
        let st = &self.structure;
        let mut out = vec![
            c("msd", nan, &self.msd.lag_time, &self.msd.msd),
            c("vacf", nan, &self.vacf.lag_time, &self.vacf.normalized),
            c(
                "speed_density",
                nan,
                &centres(&self.speed.histogram_edges),
                &self.speed.histogram_density,
            ),
            c(
                "pair_correlation",
                nan,
                &self.pair_correlation.r,
                &self.pair_correlation.g,
            ),
        ];
        for (k, fs) in d
            .self_scattering
            .wavenumbers
            .iter()
            .zip(&d.self_scattering.fs)
        {
            out.push(c("self_scattering", *k, &d.self_scattering.lag_time, fs));
        }
        out.push(c(
            "non_gaussian",
            nan,
            &d.non_gaussian.lag_time,
            &d.non_gaussian.alpha2,
        ));
        for ((t, e), p) in d
            .van_hove
            .lag_time
            .iter()
            .zip(&d.van_hove.r_edges)
            .zip(&d.van_hove.density)
        {
            out.push(c("van_hove", *t, &centres(e), p));
        }
        let vc = &self.velocity_components;
        out.push(c(
            "velocity_x_density",
            nan,
            &centres(&vc.edges),
            &vc.density_x,
        ));
        out.push(c(
            "velocity_y_density",
            nan,
            &centres(&vc.edges),
            &vc.density_y,
        ));
        out.push(c(
            "structure_factor",
            nan,
            &st.structure_factor.k,
            &st.structure_factor.s,
        ));
        out.push(c("g6", nan, &st.hexatic.r, &st.hexatic.g6));
        let sizes: Vec<f64> = st.clusters.size.iter().map(|&s| s as f64).collect();
        out.push(c(
            "cluster_size_fraction",
            st.clusters.distance,
            &sizes,
            &st.clusters.fraction,
        ));
        out.push(c(
            "number_fluctuations",
            nan,
            &st.number_fluctuations.mean,
            &st.number_fluctuations.std,
        ));
        out.push(c(
            "velocity_correlation",
            nan,
            &st.velocity.r,
            &st.velocity.cvv,
        ));
        out.push(c(
            "free_time_density",
            nan,
            &centres(&self.collisions.time_edges),
            &self.collisions.time_density,
        ));
        out
    }

    /// The distance of each statistic between `self` and `other`.
    pub fn distance(&self, other: &TrackStats) -> StatsDistance {
        let (d, e) = (&self.displacements, &other.displacements);
        let (s, t) = (&self.structure, &other.structure);
        StatsDistance {
            speed_ks: velocity::ks_statistic(&self.speed.sorted, &other.speed.sorted),
            msd_log_rms: rms_common(
                &self.msd.lag_time,
                &self.msd.msd,
                &other.msd.lag_time,
                &other.msd.msd,
                |a, b| (a > 0.0 && b > 0.0).then(|| a.ln() - b.ln()),
            ),
            vacf_rms: difference_rms(
                &self.vacf.lag_time,
                &self.vacf.normalized,
                &other.vacf.lag_time,
                &other.vacf.normalized,
            ),
            pair_correlation_rms: difference_rms(
                &self.pair_correlation.r,
                &self.pair_correlation.g,
                &other.pair_correlation.r,
                &other.pair_correlation.g,
            ),
            contact_rate_relative: relative(self.contact_rate, other.contact_rate),
            wall_fraction_difference: absolute_difference(self.wall_fraction, other.wall_fraction),
            persistence_time_relative: match (
                self.vacf.persistence_time,
                other.vacf.persistence_time,
            ) {
                (Some(a), Some(b)) => Some(relative(a, b)),
                _ => None,
            },
            self_scattering_rms: first_self_scattering_rms(&d.self_scattering, &e.self_scattering),
            relaxation_time_relative: match (
                d.self_scattering.relaxation_time.first(),
                e.self_scattering.relaxation_time.first(),
            ) {
                (Some(Some(a)), Some(Some(b))) => Some(relative(*a, *b)),
                _ => None,
            },
            non_gaussian_rms: difference_rms(
                &d.non_gaussian.lag_time,
                &d.non_gaussian.alpha2,
                &e.non_gaussian.lag_time,
                &e.non_gaussian.alpha2,
            ),
            kurtosis_difference: (self.mean_kurtosis() - other.mean_kurtosis()).abs(),
            structure_factor_rms: difference_rms(
                &s.structure_factor.k,
                &s.structure_factor.s,
                &t.structure_factor.k,
                &t.structure_factor.s,
            ),
            hexatic_difference: (s.hexatic.global - t.hexatic.global).abs(),
            g6_rms: difference_rms(&s.hexatic.r, &s.hexatic.g6, &t.hexatic.r, &t.hexatic.g6),
            cluster_size_relative: relative(s.clusters.mean_size, t.clusters.mean_size),
            number_fluctuation_exponent_difference: absolute_difference(
                s.number_fluctuations.exponent,
                t.number_fluctuations.exponent,
            ),
            velocity_correlation_rms: difference_rms(
                &s.velocity.r,
                &s.velocity.cvv,
                &t.velocity.r,
                &t.velocity.cvv,
            ),
            polar_order_difference: (s.velocity.polar_order - t.velocity.polar_order).abs(),
            free_time_relative: relative(
                self.collisions.mean_free_time,
                other.collisions.mean_free_time,
            ),
        }
    }

    /// The kurtosis of the velocity components, averaged over x and y.
    fn mean_kurtosis(&self) -> f64 {
        0.5 * (self.velocity_components.kurtosis[0] + self.velocity_components.kurtosis[1])
    }
}

/// |a − b| over their mean magnitude; 0 when both are 0.
fn relative(a: f64, b: f64) -> f64 {
    let m = 0.5 * (a.abs() + b.abs());
    if m > 0.0 { (a - b).abs() / m } else { 0.0 }
}

/// |a − b| where both exist.
fn absolute_difference(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some((a - b).abs()),
        _ => None,
    }
}

/// The RMS difference of two series over their common abscissae (see [`rms_common`]).
fn difference_rms(xa: &[f64], ya: &[f64], xb: &[f64], yb: &[f64]) -> f64 {
    rms_common(xa, ya, xb, yb, |a, b| Some(a - b))
}

/// The RMS difference of F_s(k, t) at the first wavenumber, NaN unless both have it and it is
/// the same.
fn first_self_scattering_rms(a: &motion::SelfScattering, b: &motion::SelfScattering) -> f64 {
    match (a.fs.first(), b.fs.first()) {
        (Some(fa), Some(fb)) if a.wavenumbers[0] == b.wavenumbers[0] => {
            difference_rms(&a.lag_time, fa, &b.lag_time, fb)
        }
        _ => f64::NAN,
    }
}

/// Root-mean-square of `diff` over the abscissae the two series share (to 1e-9 relative),
/// where both values are finite and `diff` gives a value; NaN if none.
fn rms_common(
    xa: &[f64],
    ya: &[f64],
    xb: &[f64],
    yb: &[f64],
    diff: impl Fn(f64, f64) -> Option<f64>,
) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    let mut j = 0;
    for (x, a) in xa.iter().zip(ya) {
        while j < xb.len() && xb[j] < x * (1.0 - 1e-9) {
            j += 1;
        }
        if j < xb.len() && (xb[j] - x).abs() <= 1e-9 * x.abs().max(1e-300) {
            let b = yb[j];
            if a.is_finite()
                && b.is_finite()
                && let Some(d) = diff(*a, b)
            {
                sum += d * d;
                n += 1;
            }
        }
    }
    if n == 0 {
        f64::NAN
    } else {
        (sum / n as f64).sqrt()
    }
}

#[cfg(test)]
pub(crate) mod testing {
    //! Synthetic tracks with known statistics.

    use super::{Track, Tracks};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal, Uniform};

    /// Active Brownian particles in the plane: speed `v0` [m/s], direction diffusing with
    /// rotational diffusion 1/`tau` (persistence time `tau` [s]), sampled at `fps` for
    /// `frames` frames, integrated with 50 substeps per frame; no walls.
    pub fn active_brownian(
        particles: usize,
        frames: usize,
        fps: f64,
        v0: f64,
        tau: f64,
        seed: u64,
    ) -> Tracks {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let sub = 50;
        let h = 1.0 / (fps * sub as f64);
        let angle = Uniform::new(0.0, std::f64::consts::TAU).unwrap();
        let tracks = (0..particles)
            .map(|p| {
                let (mut x, mut y) = (0.0f64, 0.0f64);
                let mut theta: f64 = angle.sample(&mut rng);
                let mut t = Track {
                    id: p as i64,
                    frames: Vec::with_capacity(frames),
                    x: Vec::with_capacity(frames),
                    y: Vec::with_capacity(frames),
                };
                for f in 0..frames {
                    t.frames.push(f as i64);
                    t.x.push(x);
                    t.y.push(y);
                    for _ in 0..sub {
                        // Midpoint in the angle: second order in h.
                        let n: f64 = StandardNormal.sample(&mut rng);
                        let dtheta = (2.0 * h / tau).sqrt() * n;
                        let mid = theta + 0.5 * dtheta;
                        x += v0 * h * mid.cos();
                        y += v0 * h * mid.sin();
                        theta += dtheta;
                    }
                }
                t
            })
            .collect();
        Tracks {
            frame_interval: 1.0 / fps,
            tracks,
        }
    }

    /// The closed-form MSD of an active Brownian particle [m^2] at lag `t` [s]:
    /// 2 v0^2 tau^2 (t/tau - 1 + e^{-t/tau}).
    pub fn abp_msd(v0: f64, tau: f64, t: f64) -> f64 {
        2.0 * v0 * v0 * tau * tau * (t / tau - 1.0 + (-t / tau).exp())
    }
}

#[cfg(test)]
// The expected values are trackpy's output, printed to 17 digits.
#[allow(clippy::excessive_precision)]
mod tests {
    use super::testing::*;
    use super::*;

    #[test]
    fn bad_datasets_are_refused_naming_the_column() {
        let one = |frames: Vec<i64>, x: Vec<f64>| Track {
            id: 0,
            y: vec![0.0; x.len()],
            frames,
            x,
        };
        let single_particle = Tracks {
            frame_interval: 0.01,
            tracks: vec![one(vec![0, 1], vec![0.0, 1.0])],
        };
        let e = single_particle.check("a.csv").unwrap_err().to_string();
        assert!(
            e.contains("a.csv: column particle") && e.contains("two particles"),
            "{e}"
        );
        let single_frame = Tracks {
            frame_interval: 0.01,
            tracks: vec![
                one(vec![3], vec![0.0]),
                Track {
                    id: 1,
                    ..one(vec![3], vec![1.0])
                },
            ],
        };
        let e = single_frame.check("a.csv").unwrap_err().to_string();
        assert!(
            e.contains("column frame") && e.contains("two frames"),
            "{e}"
        );
        let one_point = Tracks {
            frame_interval: 0.01,
            tracks: vec![
                one(vec![0, 1], vec![2.0, 2.0]),
                Track {
                    id: 1,
                    ..one(vec![0, 1], vec![2.0, 2.0])
                },
            ],
        };
        let e = one_point.check("a.csv").unwrap_err().to_string();
        assert!(
            e.contains("columns x, y") && e.contains("same point"),
            "{e}"
        );
    }

    #[test]
    fn a_dataset_is_at_distance_zero_from_itself_and_not_from_another() {
        let a = active_brownian(20, 400, 50.0, 0.2, 0.5, 1);
        let b = active_brownian(20, 400, 50.0, 0.3, 0.1, 2);
        let opts = StatsOptions::new(0.015, Arena::BoundingBox);
        let (sa, sb) = (a.stats(&opts, "a").unwrap(), b.stats(&opts, "b").unwrap());
        let same = sa.distance(&sa);
        assert_eq!(same.speed_ks, 0.0);
        assert_eq!(same.msd_log_rms, 0.0);
        assert_eq!(same.vacf_rms, 0.0);
        let other = sa.distance(&sb);
        assert!(other.speed_ks > 0.5, "{other:?}");
        assert!(other.msd_log_rms > 0.3, "{other:?}");
        assert!(other.persistence_time_relative.unwrap() > 0.5, "{other:?}");
    }
}
