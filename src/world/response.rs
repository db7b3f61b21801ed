//! The response map: the chain's normal response tabulated over impact speed, built once in
//! parallel and cached on disk under a key of every parameter that affects it.

use crate::chain::{ChainParams, run_impact};
use crate::error::{Error, Result};
use crate::studies::Numerics;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// Version of the map's format and of the model behind it; a change rebuilds every map.
const MAP_VERSION: u32 = 1;

/// One tabulated impact speed.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct MapPoint {
    /// Impact speed [m/s].
    pub impact_speed: f64,
    /// Release speed [m/s], sqrt(2 g rebound height).
    pub release_speed: f64,
    /// Contact time [s].
    pub contact_time: f64,
}

/// The chain's response over impact speed.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct ResponseMap {
    /// Hex digest of everything the map depends on.
    pub key: String,
    /// Points in increasing impact speed.
    pub points: Vec<MapPoint>,
}

/// What a map depends on: serialised, it is the cache key.
#[derive(Serialize)]
struct MapKey<'a> {
    version: u32,
    params: &'a ChainParams,
    hot: bool,
    stepper: &'a str,
    dt: Option<f64>,
    accuracy: f64,
    points: usize,
    speed_range: [f64; 2],
}

impl ResponseMap {
    /// Cache key of a map for these settings.
    pub fn key(
        params: &ChainParams,
        hot: bool,
        num: &Numerics,
        points: usize,
        speed_range: [f64; 2],
    ) -> String {
        let key = MapKey {
            version: MAP_VERSION,
            params,
            hot,
            stepper: num.stepper.name(),
            dt: num.dt,
            accuracy: num.accuracy,
            points,
            speed_range,
        };
        let text = serde_json::to_string(&key).expect("key serialises");
        format!("{:x}", Sha256::digest(text.as_bytes()))
    }

    /// Builds the map: `points` impact speeds log-spaced over `speed_range` [m/s], in parallel.
    pub fn build(
        params: &ChainParams,
        hot: bool,
        num: &Numerics,
        points: usize,
        speed_range: [f64; 2],
    ) -> Result<ResponseMap> {
        let g = params.gravity;
        let heights: Vec<f64> = crate::studies::log_space(speed_range[0], speed_range[1], points)?
            .into_iter()
            .map(|v| v * v / (2.0 * g))
            .collect();
        let pb = crate::progress::bar(points as u64, "response map: impacts");
        let out: Vec<MapPoint> = heights
            .par_iter()
            .map(|&h| {
                let r = run_impact(&num.impact_config(params, h, hot))?.result;
                pb.inc(1);
                Ok(MapPoint {
                    impact_speed: r.impact_speed,
                    release_speed: (2.0 * g * r.rebound_height).sqrt(),
                    contact_time: r.contact_time,
                })
            })
            .collect::<Result<_>>()?;
        pb.finish_and_clear();
        Ok(ResponseMap {
            key: Self::key(params, hot, num, points, speed_range),
            points: out,
        })
    }

    /// The map from the cache directory if present with this key, else built and stored there.
    /// Returns the map and whether it came from the cache.
    pub fn cached(
        dir: &Path,
        params: &ChainParams,
        hot: bool,
        num: &Numerics,
        points: usize,
        speed_range: [f64; 2],
    ) -> Result<(ResponseMap, bool)> {
        let key = Self::key(params, hot, num, points, speed_range);
        let path = dir.join(format!("map-{key}.json"));
        if let Ok(text) = std::fs::read_to_string(&path)
            && let Ok(map) = serde_json::from_str::<ResponseMap>(&text)
            && map.key == key
        {
            return Ok((map, true));
        }
        let map = Self::build(params, hot, num, points, speed_range)?;
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        crate::output::table::write_atomic(&path, |tmp| {
            std::fs::write(tmp, serde_json::to_string(&map).expect("map serialises"))
                .map_err(|e| Error::io(tmp, e))
        })?;
        Ok((map, false))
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

/// Where response maps are cached: `$LEIDENFROST_CACHE`, else `$XDG_CACHE_HOME/leidenfrost`,
/// else `~/.cache/leidenfrost`, else a folder in the system's temporary directory.
pub fn cache_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("LEIDENFROST_CACHE") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("leidenfrost");
    }
    if let Some(h) = std::env::var_os("HOME") {
        return PathBuf::from(h).join(".cache").join("leidenfrost");
    }
    std::env::temp_dir().join("leidenfrost-cache")
}
