//! The response map: the chain's normal response tabulated over impact speed, built once in
//! parallel and cached on disk under a key of everything it depends on.
//!
//! The key is a SHA-256 of the crate versions, the model's source fingerprint (so a build with
//! different model code never reuses a map), the map format, the chain parameters, the plate's
//! temperature, the numerics, and the tabulated speeds. A cache file is used only if it parses,
//! carries the key and holds the expected points with finite, physical values; anything else is
//! rebuilt with a warning. Files are written under a name unique to the process and renamed into
//! place, so concurrent runs sharing a cold cache each leave a whole file.

use leidenfrost_model::chain::{ChainParams, ImpactConfig, ImpactResult, ImpactRun, Numerics};
use leidenfrost_model::error::{Error, Result};
use leidenfrost_model::grid::log_space;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// What an interrupted build is called in its error ([`Error::Interrupted`]).
const BUILD: &str = "the response map's build";

/// Simulated time a chain impact of the maps advances between two looks at the stop flag [s]:
/// a few hundred steps at the automatic step, well under a millisecond of wall time.
const STOP_SLICE: f64 = 1e-4;

/// `Err(Interrupted(what))` once `stop` is set.
fn check_stop(stop: Option<&AtomicBool>, what: &str) -> Result<()> {
    if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
        return Err(Error::Interrupted(what.to_string()));
    }
    Ok(())
}

/// One chain impact, advanced in slices of [`STOP_SLICE`] with a look at `stop` between them
/// (the same steps as [`leidenfrost_model::chain::run_impact`]: a slice ends after the step that
/// crosses its end, so slicing changes no step).
pub(crate) fn stoppable_impact(
    cfg: &ImpactConfig,
    stop: Option<&AtomicBool>,
    what: &str,
) -> Result<ImpactResult> {
    check_stop(stop, what)?;
    let mut run = ImpactRun::start(cfg)?;
    while !run.advance_to(run.time() + STOP_SLICE)? {
        check_stop(stop, what)?;
    }
    Ok(run.finish_without_gap_frequency()?.result)
}

/// Version of the map's file format and of the tabulation in this file.
const MAP_FORMAT: u32 = 2;

/// One tabulated impact speed.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct MapPoint {
    /// Impact speed [m/s].
    pub impact_speed: f64,
    /// Release speed [m/s]: the chain's rebound speed, sqrt(2 g rebound height).
    pub release_speed: f64,
    /// Contact time [s].
    pub contact_time: f64,
}

/// What a map is built from: the chain, the plate's temperature, the numerics, the speeds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MapSpec {
    /// The chain model's parameters.
    pub params: ChainParams,
    /// Hot plate?
    pub hot: bool,
    /// The chain's numerics.
    pub numerics: Numerics,
    /// Tabulated impact speeds [-].
    pub points: usize,
    /// Least and greatest impact speed, log-spaced between [m/s].
    pub speed_range: [f64; 2],
}

/// The chain's response over impact speed.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ResponseMap {
    /// Hex digest of everything the map depends on ([`MapSpec::key`]).
    pub key: String,
    /// Points in increasing impact speed.
    pub points: Vec<MapPoint>,
}

/// Where a map came from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MapSource {
    /// Read from the cache.
    Cache,
    /// Built: there was no cache file for its key.
    Built,
    /// Built again: the cache file for its key was unusable, for the reason given.
    Rebuilt(String),
}

/// Everything the key covers: serialised, it is hashed.
#[derive(Serialize)]
struct KeyText<'a> {
    format: u32,
    model_version: &'a str,
    model_fingerprint: &'a str,
    world_version: &'a str,
    spec: &'a MapSpec,
}

impl MapSpec {
    /// Cache key of the map: a SHA-256 over the versions, the model's source fingerprint, the
    /// map format and this spec.
    pub fn key(&self) -> String {
        self.key_for(
            leidenfrost_model::VERSION,
            leidenfrost_model::SOURCE_FINGERPRINT,
        )
    }

    /// The key a build with `model_version` and `model_fingerprint` would use (for tests).
    pub fn key_for(&self, model_version: &str, model_fingerprint: &str) -> String {
        let text = serde_json::to_string(&KeyText {
            format: MAP_FORMAT,
            model_version,
            model_fingerprint,
            world_version: env!("CARGO_PKG_VERSION"),
            spec: self,
        })
        .expect("a map spec serialises");
        format!("{:x}", Sha256::digest(text.as_bytes()))
    }

    /// The tabulated impact speeds [m/s].
    pub fn speeds(&self) -> Result<Vec<f64>> {
        log_space(self.speed_range[0], self.speed_range[1], self.points)
    }

    /// The cache file of this map in `dir`.
    pub fn cache_file(&self, dir: &Path) -> PathBuf {
        dir.join(format!("map-{}.json", self.key()))
    }
}

impl ResponseMap {
    /// Builds the map: one chain impact at each tabulated speed, in parallel.
    pub fn build(spec: &MapSpec) -> Result<ResponseMap> {
        Self::build_until(spec, None)
    }

    /// [`ResponseMap::build`], stopped within a fraction of a second once `stop` is set (every
    /// impact looks at it every [`STOP_SLICE`] of simulated time): then
    /// [`Error::Interrupted`], and nothing is kept.
    pub fn build_until(spec: &MapSpec, stop: Option<&AtomicBool>) -> Result<ResponseMap> {
        let speeds = spec.speeds()?;
        let g = spec.params.gravity;
        let pb = leidenfrost_model::progress::start(speeds.len() as u64, "response map: impacts");
        let points: Vec<MapPoint> = speeds
            .par_iter()
            .map(|&v| {
                let cfg = ImpactConfig::from_speed(spec.params, spec.numerics, v, spec.hot);
                let r = stoppable_impact(&cfg, stop, BUILD)?;
                pb.inc(1);
                Ok(MapPoint {
                    impact_speed: r.impact_speed,
                    release_speed: (2.0 * g * r.rebound_height).sqrt(),
                    contact_time: r.contact_time,
                })
            })
            .collect::<Result<_>>()?;
        Ok(ResponseMap {
            key: spec.key(),
            points,
        })
    }

    /// The map from the cache directory `dir` if a usable file with its key is there, else
    /// built and stored there.
    pub fn cached(dir: &Path, spec: &MapSpec) -> Result<(ResponseMap, MapSource)> {
        Self::cached_until(dir, spec, None)
    }

    /// [`ResponseMap::cached`], its build stopped once `stop` is set ([`Self::build_until`]):
    /// the cache then holds no file of this map, neither whole nor partial.
    pub fn cached_until(
        dir: &Path,
        spec: &MapSpec,
        stop: Option<&AtomicBool>,
    ) -> Result<(ResponseMap, MapSource)> {
        let path = spec.cache_file(dir);
        let source = match std::fs::read(&path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => MapSource::Built,
            Err(e) => MapSource::Rebuilt(format!("{} could not be read ({e})", path.display())),
            Ok(bytes) => match Self::check(&bytes, spec) {
                Ok(map) => return Ok((map, MapSource::Cache)),
                Err(why) => MapSource::Rebuilt(format!("{} {why}", path.display())),
            },
        };
        let map = Self::build_until(spec, stop)?;
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        remove_stale_partials(dir);
        write_whole(&path, &serde_json::to_vec(&map).expect("a map serialises"))?;
        Ok((map, source))
    }

    /// A cache file's map if it is one for `spec`, else why not.
    fn check(bytes: &[u8], spec: &MapSpec) -> std::result::Result<ResponseMap, String> {
        let map: ResponseMap =
            serde_json::from_slice(bytes).map_err(|e| format!("is not a map file ({e})"))?;
        if map.key != spec.key() {
            return Err("holds another map's key".into());
        }
        let speeds = spec.speeds().map_err(|e| e.to_string())?;
        if map.points.len() != speeds.len() {
            return Err(format!(
                "holds {} points instead of {}",
                map.points.len(),
                speeds.len()
            ));
        }
        for (k, (p, v)) in map.points.iter().zip(&speeds).enumerate() {
            let speed_ok = (p.impact_speed / v - 1.0).abs() < 1e-9;
            // A release above ten times the impact speed or a contact longer than an impact's
            // longest simulated time is no chain response.
            let release_ok = p.release_speed.is_finite()
                && p.release_speed >= 0.0
                && p.release_speed <= 10.0 * v + 1.0;
            let contact_ok = p.contact_time.is_finite()
                && p.contact_time >= 0.0
                && p.contact_time <= leidenfrost_model::chain::DEFAULT_MAX_DURATION;
            if !(speed_ok && release_ok && contact_ok) {
                return Err(format!("holds an unphysical point {k}: {p:?}"));
            }
        }
        Ok(map)
    }

    /// Whether `speed` [m/s] lies within the tabulated range.
    pub fn covers(&self, speed: f64) -> bool {
        let (a, b) = (self.points[0], self.points[self.points.len() - 1]);
        speed >= a.impact_speed && speed <= b.impact_speed
    }

    /// Release speed [m/s] and contact time [s] for an impact at `speed` [m/s], interpolated
    /// linearly in log speed; below the table the release scales with the lowest point's
    /// restitution, above it with the highest's.
    pub fn response(&self, speed: f64) -> (f64, f64) {
        let pts = &self.points;
        let first = pts[0];
        let last = pts[pts.len() - 1];
        if speed <= first.impact_speed {
            return (
                speed * first.release_speed / first.impact_speed,
                first.contact_time,
            );
        }
        if speed >= last.impact_speed {
            return (
                speed * last.release_speed / last.impact_speed,
                last.contact_time,
            );
        }
        let k = pts.partition_point(|p| p.impact_speed <= speed).max(1);
        let (a, b) = (pts[k - 1], pts[k]);
        let w = (speed / a.impact_speed).ln() / (b.impact_speed / a.impact_speed).ln();
        (
            a.release_speed + w * (b.release_speed - a.release_speed),
            a.contact_time + w * (b.contact_time - a.contact_time),
        )
    }
}

/// Response maps of one sphere at several masses, for spheres that shrink as they boil off:
/// each is the map of the chain [`ChainParams::with_mass`] gives at that mass, cached on its own
/// key; between two masses the response is interpolated linearly in mass.
#[derive(Debug, Clone, PartialEq)]
pub struct MapSet {
    /// Tabulated masses [kg], increasing.
    pub masses: Vec<f64>,
    /// The map at each mass.
    pub maps: Vec<ResponseMap>,
}

impl MapSet {
    /// The maps of `spec`'s sphere at each of `masses` [kg] (one mass: the map of `spec`
    /// itself), from the cache directory `dir` where usable, else built (and stored there).
    /// The source is `Cache` if every map came from the cache, `Rebuilt` if any was rebuilt.
    pub fn load(dir: Option<&Path>, spec: &MapSpec, masses: &[f64]) -> Result<(MapSet, MapSource)> {
        Self::load_until(dir, spec, masses, None)
    }

    /// [`MapSet::load`], stopped within a fraction of a second once `stop` is set (a signal):
    /// then [`Error::Interrupted`]; the maps already stored stay whole, the one being built is
    /// not stored.
    pub fn load_until(
        dir: Option<&Path>,
        spec: &MapSpec,
        masses: &[f64],
        stop: Option<&AtomicBool>,
    ) -> Result<(MapSet, MapSource)> {
        if masses.is_empty()
            || masses
                .windows(2)
                .any(|w| w[0].partial_cmp(&w[1]) != Some(std::cmp::Ordering::Less))
        {
            return Err(Error::Internal(format!(
                "map masses must increase strictly: {masses:?}"
            )));
        }
        let mut maps = Vec::with_capacity(masses.len());
        let mut sources = Vec::with_capacity(masses.len());
        for &m in masses {
            let mut at = *spec;
            if m != spec.params.sphere.mass {
                at.params = spec.params.with_mass(m);
            }
            let (map, source) = match dir {
                Some(dir) => ResponseMap::cached_until(dir, &at, stop)?,
                None => (ResponseMap::build_until(&at, stop)?, MapSource::Built),
            };
            maps.push(map);
            sources.push(source);
        }
        let source = if let Some(MapSource::Rebuilt(why)) =
            sources.iter().find(|s| matches!(s, MapSource::Rebuilt(_)))
        {
            MapSource::Rebuilt(why.clone())
        } else if sources.iter().all(|s| *s == MapSource::Cache) {
            MapSource::Cache
        } else {
            MapSource::Built
        };
        Ok((
            MapSet {
                masses: masses.to_vec(),
                maps,
            },
            source,
        ))
    }

    /// Whether `speed` [m/s] lies within the tabulated range (the same at every mass).
    pub fn covers(&self, speed: f64) -> bool {
        self.maps[0].covers(speed)
    }

    /// Release speed [m/s] and contact time [s] of a sphere of `mass` [kg] hitting at `speed`
    /// [m/s]: each bracketing map's response, interpolated linearly in mass (the end map's
    /// outside the tabulated masses).
    pub fn response(&self, mass: f64, speed: f64) -> (f64, f64) {
        let m = &self.masses;
        if m.len() == 1 || mass <= m[0] {
            return self.maps[0].response(speed);
        }
        if mass >= m[m.len() - 1] {
            return self.maps[m.len() - 1].response(speed);
        }
        let k = m.partition_point(|x| *x <= mass).clamp(1, m.len() - 1);
        let w = (mass - m[k - 1]) / (m[k] - m[k - 1]);
        let (a, b) = (
            self.maps[k - 1].response(speed),
            self.maps[k].response(speed),
        );
        (a.0 + w * (b.0 - a.0), a.1 + w * (b.1 - a.1))
    }
}

/// One map response checked against the live chain.
#[derive(Debug, Clone, Copy, Serialize, Default, PartialEq)]
pub struct MapProbe {
    /// Sphere mass [kg].
    pub mass: f64,
    /// Impact speed [m/s].
    pub impact_speed: f64,
    /// Release speed from the maps [m/s].
    pub map_release_speed: f64,
    /// Release speed of the live chain of that sphere [m/s].
    pub chain_release_speed: f64,
    /// |map - chain| / chain, release speed [-].
    pub release_error: f64,
    /// Contact time from the maps [s].
    pub map_contact_time: f64,
    /// Contact time of the live chain [s].
    pub chain_contact_time: f64,
    /// |map - chain| / chain, contact time [-].
    pub contact_error: f64,
}

impl MapSet {
    /// Where interpolation errs most: every tabulated mass and every mass halfway between two,
    /// times `speeds` impact speeds taken among the geometric midpoints of neighbouring
    /// tabulated speeds within [`PROBE_SPEEDS`] (spread evenly over them).
    pub fn probe_points(&self, spec: &MapSpec, speeds: usize) -> Result<Vec<(f64, f64)>> {
        let nodes = spec.speeds()?;
        let mids: Vec<f64> = nodes
            .windows(2)
            .map(|w| (w[0] * w[1]).sqrt())
            .filter(|v| (PROBE_SPEEDS[0]..=PROBE_SPEEDS[1]).contains(v))
            .collect();
        if mids.is_empty() {
            return Err(Error::invalid(
                "model.map_speed_range",
                format!("{:?}", spec.speed_range),
                &format!(
                    "tabulated speeds with midpoints inside {:?} m/s to probe",
                    PROBE_SPEEDS
                ),
            ));
        }
        let k = speeds.clamp(1, mids.len());
        let picked: Vec<f64> = (0..k)
            .map(|j| mids[j * (mids.len() - 1) / (k - 1).max(1)])
            .collect();
        let mut masses = Vec::new();
        for (j, m) in self.masses.iter().enumerate() {
            masses.push(*m);
            if let Some(next) = self.masses.get(j + 1) {
                masses.push(0.5 * (m + next));
            }
        }
        Ok(masses
            .iter()
            .flat_map(|m| picked.iter().map(move |v| (*m, *v)))
            .collect())
    }

    /// The maps' response at each (mass [kg], impact speed [m/s]) of `points` against a live
    /// chain impact of that sphere (the chain of `spec` at that mass), in parallel.
    pub fn probe(&self, spec: &MapSpec, points: &[(f64, f64)]) -> Result<Vec<MapProbe>> {
        self.probe_until(spec, points, None)
    }

    /// [`MapSet::probe`], stopped within a fraction of a second once `stop` is set.
    pub fn probe_until(
        &self,
        spec: &MapSpec,
        points: &[(f64, f64)],
        stop: Option<&AtomicBool>,
    ) -> Result<Vec<MapProbe>> {
        let g = spec.params.gravity;
        points
            .par_iter()
            .map(|&(mass, speed)| {
                let params = if mass == spec.params.sphere.mass {
                    spec.params
                } else {
                    spec.params.with_mass(mass)
                };
                let cfg = ImpactConfig::from_speed(params, spec.numerics, speed, spec.hot);
                let r = stoppable_impact(&cfg, stop, "the maps' probes against the chain")?;
                let chain_release_speed = (2.0 * g * r.rebound_height).sqrt();
                let (map_release_speed, map_contact_time) = self.response(mass, speed);
                let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-300);
                Ok(MapProbe {
                    mass,
                    impact_speed: speed,
                    map_release_speed,
                    chain_release_speed,
                    release_error: rel(map_release_speed, chain_release_speed),
                    map_contact_time,
                    chain_contact_time: r.contact_time,
                    contact_error: rel(map_contact_time, r.contact_time),
                })
            })
            .collect()
    }
}

/// Impact speeds the map is probed at [m/s]: drops of the bottom from about 0.5 mm to 11 cm,
/// the bounces a run sees.
pub(crate) const PROBE_SPEEDS: [f64; 2] = [0.1, 1.5];

/// Removes the temporary map files ([`write_whole`]'s `.map-<key>.json.<pid>.<nanos>.partial`)
/// in the cache `dir` whose process is no longer running (killed while writing). Linux only
/// (`/proc`); elsewhere such files are ignored: no map is ever read from them.
fn remove_stale_partials(dir: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = name.strip_prefix(".map-") else {
            continue;
        };
        let Some(rest) = rest.strip_suffix(".partial") else {
            continue;
        };
        // `<key>.json.<pid>.<nanos>`
        let mut fields = rest.rsplit('.');
        let (_nanos, pid) = (fields.next(), fields.next());
        if let Some(pid) = pid.and_then(|p| p.parse::<u32>().ok())
            && pid != std::process::id()
            && !Path::new(&format!("/proc/{pid}")).exists()
        {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// Writes `bytes` to `path` through a file named for this process and moment, renamed into
/// place: readers see no file or a whole one, and concurrent writers do not mix.
fn write_whole(path: &Path, bytes: &[u8]) -> Result<()> {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    let name = path
        .file_name()
        .map_or_else(|| "map".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.{}.{nanos}.partial", std::process::id()));
    let written = std::fs::write(&tmp, bytes)
        .map_err(|e| Error::io(&tmp, e))
        .and_then(|()| std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e)));
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    written
}
