//! Track statistics (`leidenfrost tracks --json`) of tables handed over as CSV bytes in either
//! of the tool's formats (trackpy's `frame, particle, x, y` in pixels, or `t, id, x, y, ...` in
//! seconds and metres), read by the command line's own reader so that the numbers are its.

use crate::scene::Scene;
use crate::work::{blocking, to_py};
use leidenfrost::error::{Error, Result, check_range};
use leidenfrost::material::Sphere;
use leidenfrost::tracks::read::{Format, Units, parse_tracks};
use leidenfrost::tracks::{Arena, StatsOptions, TrackStats};
use leidenfrost::world::calibrate::View;
use pyo3::prelude::*;
use serde::Deserialize;
use serde_json::json;

/// The options of `tracks`, by its flags' names.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
struct Options {
    metres_per_pixel: Option<f64>,
    fps: Option<f64>,
    origin_px: Option<(f64, f64)>,
    view_px: Option<(f64, f64)>,
    diameter: Option<f64>,
    max_lag: Option<usize>,
    subtract_drift: bool,
    pair_cutoff: Option<f64>,
    pair_bin: Option<f64>,
    wavenumbers: Vec<f64>,
    cluster_distance: Option<f64>,
    structure_frames: Option<usize>,
}

/// The statistics of each table of `tables` (name, CSV bytes), the first the reference the
/// others are compared with, as `tracks --json` prints them (without its wall time).
#[pyfunction]
#[pyo3(signature = (tables, options, scene, progress))]
pub fn track_stats(
    py: Python<'_>,
    tables: Vec<(String, Vec<u8>)>,
    options: &str,
    scene: Option<PyRef<'_, Scene>>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    let o: Options = serde_json::from_str(options)
        .map_err(|e| crate::work::scene_error(py, format!("invalid option: {e}")))?;
    let sc = scene.map(|s| s.scene.clone());
    let work = move || -> Result<serde_json::Value> {
        if tables.is_empty() {
            return Err(Error::invalid("tracks", "[]", "at least one table"));
        }
        let view_px = match o.view_px {
            Some((w, h)) => {
                for (k, v) in [("view_px width", w), ("view_px height", h)] {
                    check_range(k, v, 1.0, 1e6)?;
                    if v.fract() != 0.0 {
                        return Err(Error::invalid(k, v, "a whole number of pixels"));
                    }
                }
                if o.metres_per_pixel.is_none() {
                    return Err(Error::invalid(
                        "view_px",
                        format!("{w},{h}"),
                        "given with metres_per_pixel",
                    ));
                }
                Some((w as u32, h as u32))
            }
            None => None,
        };
        let origin_px = match (o.origin_px, view_px) {
            (Some(p), _) => p,
            (None, Some((w, h))) => (0.5 * (w as f64 - 1.0), 0.5 * (h as f64 - 1.0)),
            (None, None) => (0.0, 0.0),
        };
        let units = Units {
            metres_per_pixel: o.metres_per_pixel,
            fps: o.fps,
            origin_px,
        };
        let defaults = StatsOptions::new(Sphere::default().diameter, Arena::BoundingBox);
        let structure_frames = o.structure_frames.unwrap_or(defaults.structure_frames);
        let given = StatsOptions {
            max_lag: o.max_lag,
            pair_cutoff: o.pair_cutoff,
            pair_bin: o.pair_bin,
            wavenumbers: o.wavenumbers.clone(),
            cluster_distance: o.cluster_distance,
            structure_frames,
            ..defaults
        };
        given.validate_given()?;
        units.validate()?;
        let d = o
            .diameter
            .or(sc.as_ref().map(|s| s.sphere.diameter))
            .unwrap_or(Sphere::default().diameter);
        check_range("diameter", d, 1e-6, 10.0)?;
        let arena = sc.as_ref().map_or(Arena::BoundingBox, |s| s.arena());
        let mut opts = StatsOptions::new(d, arena);
        opts.max_lag = o.max_lag;
        opts.subtract_drift = o.subtract_drift;
        opts.pair_cutoff = o.pair_cutoff;
        opts.pair_bin = o.pair_bin;
        opts.wavenumbers = o.wavenumbers;
        opts.cluster_distance = o.cluster_distance;
        opts.structure_frames = structure_frames;
        opts.validate()?;
        let view = match (view_px, o.metres_per_pixel) {
            (Some((w, h)), Some(m)) => Some(View::of_camera(w, h, m, origin_px)),
            _ => None,
        };
        let mut sets: Vec<(String, Format, TrackStats)> = Vec::new();
        for (name, bytes) in &tables {
            let (data, format) = parse_tracks(bytes, name, &units)?;
            let data = match &view {
                Some(v) if matches!(format, Format::Native) => v.observe(data),
                _ => data,
            };
            let stats = data.stats(&opts, name)?;
            sets.push((name.clone(), format, stats));
        }
        let comparisons: Vec<serde_json::Value> = sets
            .iter()
            .skip(1)
            .map(|(name, _, s)| {
                json!({ "reference": sets[0].0, "file": name, "distance": sets[0].2.distance(s) })
            })
            .collect();
        Ok(json!({
            "datasets": sets.iter().map(|(n, f, s)| json!({"file": n, "format": f, "stats": s})).collect::<Vec<_>>(),
            "comparisons": comparisons,
        }))
    };
    let value = blocking(py, progress, None, work)?.map_err(|e| to_py(py, e))?;
    Ok(value.to_string())
}
