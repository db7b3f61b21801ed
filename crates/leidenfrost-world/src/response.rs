//! The response map: the chain's normal response tabulated over impact speed, built once in
//! parallel and cached on disk under a key of everything it depends on.
//!
//! The key is a SHA-256 of the crate versions, the model's source fingerprint (so a build with
//! different model code never reuses a map), the map format, the chain parameters, the plate's
//! temperature, the numerics, and the tabulated speeds. A cache file is used only if it parses,
//! carries the key and holds the expected points with finite, physical values; anything else is
//! rebuilt with a warning. Files are written under a name unique to the process and renamed into
//! place, so concurrent runs sharing a cold cache each leave a whole file.

use leidenfrost_model::chain::{ChainParams, ImpactConfig, Numerics, run_impact};
use leidenfrost_model::error::{Error, Result};
use leidenfrost_model::grid::log_space;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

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
        let speeds = spec.speeds()?;
        let g = spec.params.gravity;
        let pb = leidenfrost_model::progress::start(speeds.len() as u64, "response map: impacts");
        let points: Vec<MapPoint> = speeds
            .par_iter()
            .map(|&v| {
                let cfg = ImpactConfig::from_speed(spec.params, spec.numerics, v, spec.hot);
                let r = run_impact(&cfg)?.result;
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
        let path = spec.cache_file(dir);
        let source = match std::fs::read(&path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => MapSource::Built,
            Err(e) => MapSource::Rebuilt(format!("{} could not be read ({e})", path.display())),
            Ok(bytes) => match Self::check(&bytes, spec) {
                Ok(map) => return Ok((map, MapSource::Cache)),
                Err(why) => MapSource::Rebuilt(format!("{} {why}", path.display())),
            },
        };
        let map = Self::build(spec)?;
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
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
