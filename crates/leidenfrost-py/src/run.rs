//! Runs of a scene, their tables kept as columns; and the bounce sequence's options.

use crate::scene::Scene;
use crate::work::{blocking, to_py};
use leidenfrost::bounce::{BounceConfig, Experiment, Fluctuations, PAPER_MASS_LOSS, Stop};
use leidenfrost::error::{Error, Result, check_range};
use leidenfrost::output::camera::{FrameSampler, FrameSink};
use leidenfrost::output::files::{Outputs, check_directory, default_cache_dir};
use leidenfrost::output::recording::{self, Recorder};
use leidenfrost::world::scene::{self, Fidelity};
use leidenfrost::world::sim::{self, Cause, DeathRow, ImpactRow, Observer, RunOptions, TrackRow};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::{Map, Value};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

/// Trail behind each sphere in the recording [s]: the command line's (Fig. 1a's 0.42 s).
const TRAIL_SECONDS: f64 = 0.42;

/// The run's tables as columns, filled as it goes.
struct Columns {
    /// Track sample interval [s], to number the frames.
    interval: f64,
    /// Whether the world's track samples are kept.
    keep_tracks: bool,
    frame: Vec<i64>,
    t: Vec<f64>,
    particle: Vec<i64>,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    vx: Vec<f64>,
    vy: Vec<f64>,
    vz: Vec<f64>,
    impacts: Vec<ImpactRow>,
    deaths: Vec<DeathRow>,
}

/// trackpy's table as a camera films it: each frame's spheres in view, in its pixels.
struct PixelColumns {
    camera: leidenfrost::output::camera::Camera,
    frame: Vec<i64>,
    particle: Vec<i64>,
    x: Vec<f64>,
    y: Vec<f64>,
}

impl PixelColumns {
    /// Empty columns, sampled at the camera's frames.
    fn sampler(camera: leidenfrost::output::camera::Camera) -> FrameSampler<PixelColumns> {
        let sink = PixelColumns {
            camera,
            frame: Vec::new(),
            particle: Vec::new(),
            x: Vec::new(),
            y: Vec::new(),
        };
        FrameSampler::new(camera, 1, 0.0, sink)
    }
}

impl FrameSink for PixelColumns {
    fn sample(
        &mut self,
        frame: u64,
        _sub: u32,
        _t: f64,
        spheres: &[(usize, [f64; 3])],
    ) -> Result<()> {
        for &(id, c) in spheres {
            let (col, row) = self.camera.pixel(c[0], c[1]);
            if self.camera.sees(col, row) {
                self.frame.push(frame as i64);
                self.particle.push(id as i64);
                self.x.push(col);
                self.y.push(row);
            }
        }
        Ok(())
    }
}

/// Most track rows reserved before a run; past it the columns grow as they fill.
const MAX_RESERVED_ROWS: f64 = 2e8;

impl Columns {
    /// Columns with room for every sample of `spheres` over `duration` [s] at `interval` [s]:
    /// filled without reallocating (the peak memory is the table's own).
    fn reserved(interval: f64, spheres: usize, duration: f64) -> Columns {
        let samples = (duration / interval).floor() + 1.0;
        let rows = (samples * spheres as f64).min(MAX_RESERVED_ROWS) as usize;
        let f = || Vec::with_capacity(rows);
        let i = || Vec::with_capacity(rows);
        Columns {
            interval,
            keep_tracks: true,
            frame: i(),
            t: f(),
            particle: i(),
            x: f(),
            y: f(),
            z: f(),
            vx: f(),
            vy: f(),
            vz: f(),
            impacts: Vec::new(),
            deaths: Vec::new(),
        }
    }
}

impl Observer for Columns {
    fn tracks(&mut self, t: f64, rows: &[TrackRow]) -> Result<()> {
        if !self.keep_tracks {
            return Ok(());
        }
        // Samples fall on whole multiples of the interval.
        let frame = (t / self.interval).round() as i64;
        for r in rows {
            self.frame.push(frame);
            self.t.push(r.t);
            self.particle.push(r.id as i64);
            self.x.push(r.x);
            self.y.push(r.y);
            self.z.push(r.z);
            self.vx.push(r.vx);
            self.vy.push(r.vy);
            self.vz.push(r.vz);
        }
        Ok(())
    }

    fn impact(&mut self, row: &ImpactRow) -> Result<()> {
        self.impacts.push(*row);
        Ok(())
    }

    fn death(&mut self, row: &DeathRow) -> Result<()> {
        self.deaths.push(*row);
        Ok(())
    }
}

/// The run's summary (JSON), the reason its response map was rebuilt if it was, and its
/// tracks, impacts and deaths as columns.
type RunTables<'py> = (
    String,
    Option<String>,
    Bound<'py, PyDict>,
    Bound<'py, PyDict>,
    Bound<'py, PyDict>,
);

/// What a run gives back: its summary (the command line's JSON) and its tables.
struct Ran {
    summary: Value,
    rebuilt: Option<String>,
    columns: Columns,
    pixels: Option<PixelColumns>,
}

/// Runs `scene` (`leidenfrost run --json`), keeping the tables; writes the recording to
/// `rrd` if given. Interrupted (Ctrl-C), it stops within a world step, removes the recording
/// it had begun and raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (scene, duration, fidelity, rrd, threads, cache_dir, camera, progress))]
#[allow(
    clippy::too_many_arguments,
    reason = "the Python call's keywords, one each"
)]
pub fn run<'py>(
    py: Python<'py>,
    scene: PyRef<'py, Scene>,
    duration: Option<f64>,
    fidelity: Option<String>,
    rrd: Option<PathBuf>,
    threads: Option<usize>,
    cache_dir: Option<PathBuf>,
    camera: Option<&str>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<RunTables<'py>> {
    let camera: Option<crate::video::CameraOptions> = match camera {
        Some(c) => Some(
            serde_json::from_str(c)
                .map_err(|e| crate::work::scene_error(py, format!("invalid camera option: {e}")))?,
        ),
        None => None,
    };
    let sc = scene.scene.clone();
    drop(scene);
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let request = Request {
        duration,
        fidelity,
        rrd,
        threads,
        cache_dir,
        camera,
    };
    let work = move || execute(&sc, request, &flag);
    let ran = blocking(py, progress, Some(stop), work)?.map_err(|e| to_py(py, e))?;
    let (mut tracks, impacts, deaths) = tables(py, ran.columns)?;
    if let Some(p) = ran.pixels {
        let fps = p.camera.fps;
        let t: Vec<f64> = p.frame.iter().map(|&f| f as f64 / fps).collect();
        tracks = PyDict::new(py);
        tracks.set_item("frame", PyArray1::from_vec(py, p.frame))?;
        tracks.set_item("particle", PyArray1::from_vec(py, p.particle))?;
        tracks.set_item("x", PyArray1::from_vec(py, p.x))?;
        tracks.set_item("y", PyArray1::from_vec(py, p.y))?;
        tracks.set_item("t", PyArray1::from_vec(py, t))?;
    }
    Ok((
        ran.summary.to_string(),
        ran.rebuilt,
        tracks,
        impacts,
        deaths,
    ))
}

/// What `run` asks for besides the scene.
struct Request {
    duration: Option<f64>,
    fidelity: Option<String>,
    rrd: Option<PathBuf>,
    threads: Option<usize>,
    cache_dir: Option<PathBuf>,
    camera: Option<crate::video::CameraOptions>,
}

/// The run of `sc` for `r`, stopped by `flag`: its outputs committed, or (interrupted, failed)
/// none left.
fn execute(
    sc: &leidenfrost::world::scene::Scene,
    r: Request,
    flag: &Arc<AtomicBool>,
) -> Result<Ran> {
    let Request {
        duration,
        fidelity,
        rrd,
        threads,
        cache_dir,
        camera,
    } = r;
    sim::check_threads(threads.unwrap_or(0))?;
    if let Some(d) = duration {
        scene::check_duration(d)?;
    }
    let fidelity = match fidelity {
        Some(f) => Some(f.parse::<Fidelity>().map_err(|why| {
            Error::invalid(
                "fidelity",
                &f,
                &format!("one of {:?} ({why})", Fidelity::NAMES),
            )
        })?),
        None => None,
    };
    let camera = camera.map(|c| c.camera(&sc.plate)).transpose()?;
    let cache = cache_dir.unwrap_or_else(default_cache_dir);
    check_directory("cache_dir", &cache)?;
    let mut out = Outputs::new();
    let mut recorder = match &rrd {
        Some(p) if !recording::AVAILABLE => {
            return Err(Error::invalid("rrd", p.display(), recording::ABSENT));
        }
        Some(p) => {
            out.check("rrd", p)?;
            let radii = vec![sc.sphere.radius(); sc.sphere_count()];
            Some(Recorder::staged(
                &mut out,
                p,
                &sc.plate,
                &radii,
                TRAIL_SECONDS,
            )?)
        }
        None => None,
    };
    // Filmed by a camera, the tracks are its frames in its pixels (as `run --tracks-format
    // trackpy`), and the world's own samples are not kept.
    let mut columns = Columns::reserved(
        sc.output.track_interval,
        if camera.is_some() {
            0
        } else {
            sc.sphere_count()
        },
        duration.unwrap_or(sc.duration),
    );
    columns.keep_tracks = camera.is_none();
    let mut film = camera.map(PixelColumns::sampler);
    let opts = RunOptions {
        fidelity,
        duration,
        interrupt: Some(flag.clone()),
        threads: threads.unwrap_or(0),
        cache_dir: Some(cache),
    };
    let summary = {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut columns];
        if let Some(f) = film.as_mut() {
            observers.push(f);
        }
        if let Some(rec) = recorder.as_mut() {
            observers.insert(0, rec);
        }
        sim::run(sc, &opts, &mut observers)
    };
    let closed = recorder.map(Recorder::finish);
    let s = summary?;
    if s.interrupted {
        // Nothing committed: the recording's temporary file goes with `out`.
        return Err(Error::Interrupted("the run".into()));
    }
    if let Some(c) = closed {
        c?;
    }
    out.commit()?;
    let rebuilt = match &s.map_source {
        Some(leidenfrost::world::response::MapSource::Rebuilt(why)) => Some(why.clone()),
        _ => None,
    };
    Ok(Ran {
        summary: serde_json::to_value(&s).expect("summary serialises"),
        rebuilt,
        columns,
        pixels: film.map(|f| f.sink),
    })
}

/// The tables as dicts of numpy columns, each vector handed over without a copy.
type Tables<'py> = (Bound<'py, PyDict>, Bound<'py, PyDict>, Bound<'py, PyDict>);

fn tables(py: Python<'_>, c: Columns) -> PyResult<Tables<'_>> {
    let tracks = PyDict::new(py);
    tracks.set_item("frame", PyArray1::from_vec(py, c.frame))?;
    tracks.set_item("particle", PyArray1::from_vec(py, c.particle))?;
    tracks.set_item("x", PyArray1::from_vec(py, c.x))?;
    tracks.set_item("y", PyArray1::from_vec(py, c.y))?;
    tracks.set_item("t", PyArray1::from_vec(py, c.t))?;
    tracks.set_item("z", PyArray1::from_vec(py, c.z))?;
    tracks.set_item("vx", PyArray1::from_vec(py, c.vx))?;
    tracks.set_item("vy", PyArray1::from_vec(py, c.vy))?;
    tracks.set_item("vz", PyArray1::from_vec(py, c.vz))?;
    let impacts = PyDict::new(py);
    let im = &c.impacts;
    let col = |f: fn(&ImpactRow) -> f64| PyArray1::from_vec(py, im.iter().map(f).collect());
    impacts.set_item("t", col(|r| r.t))?;
    impacts.set_item(
        "particle",
        PyArray1::from_vec(py, im.iter().map(|r| r.id as i64).collect()),
    )?;
    impacts.set_item("v_in", col(|r| r.v_in))?;
    impacts.set_item("v_out", col(|r| r.v_out))?;
    impacts.set_item("energy_change", col(|r| r.energy_change))?;
    impacts.set_item("contact_time", col(|r| r.contact_time))?;
    impacts.set_item("mass", col(|r| r.mass))?;
    let deaths = PyDict::new(py);
    let de = &c.deaths;
    deaths.set_item(
        "t",
        PyArray1::from_vec(py, de.iter().map(|r| r.t).collect()),
    )?;
    deaths.set_item(
        "particle",
        PyArray1::from_vec(py, de.iter().map(|r| r.id as i64).collect()),
    )?;
    let cause = |c: Cause| match c {
        Cause::Fracture => "fracture",
        Cause::BoiledAway => "boiled_away",
        Cause::Lost => "lost",
    };
    deaths.set_item(
        "cause",
        de.iter().map(|r| cause(r.cause)).collect::<Vec<_>>(),
    )?;
    deaths.set_item(
        "impacts",
        PyArray1::from_vec(py, de.iter().map(|r| r.impacts as i64).collect()),
    )?;
    deaths.set_item(
        "mass",
        PyArray1::from_vec(py, de.iter().map(|r| r.mass).collect()),
    )?;
    Ok((tracks, impacts, deaths))
}

fn number(key: &str, v: &Value) -> Result<f64> {
    v.as_f64().ok_or_else(|| Error::invalid(key, v, "a number"))
}

fn count(key: &str, v: &Value) -> Result<u64> {
    v.as_u64()
        .ok_or_else(|| Error::invalid(key, v, "a whole number >= 0"))
}

/// A bounce sequence's configuration from the model's keywords and the sequence's, checked as
/// the command line checks `bounce`'s flags.
pub fn bounce_config(model: &Map<String, Value>, o: &Map<String, Value>) -> Result<BounceConfig> {
    let get = |k: &str| o.get(k).filter(|v| !v.is_null());
    let fluct = get("fluctuations")
        .and_then(Value::as_bool)
        .unwrap_or(false);
    if !fluct
        && let Some(k) = ["trap_height_spread", "alpha_spread", "seed"]
            .iter()
            .find(|k| get(k).is_some())
    {
        return Err(Error::invalid(
            k,
            &o[*k],
            "not given: the command does not use it (they set the fluctuations, which \
             fluctuations=True turns on)",
        ));
    }
    let mut cfg = match get("experiment") {
        Some(e) => {
            if let Some(k) = ["height", "hot", "bounces", "duration"]
                .iter()
                .find(|k| get(k).is_some())
            {
                return Err(Error::invalid(
                    k,
                    &o[*k],
                    "not given with experiment (the experiment sets it)",
                ));
            }
            let name = e.as_str().unwrap_or_default();
            name.parse::<Experiment>()
                .map_err(|why| Error::invalid("experiment", e, &why))?
                .config()
        }
        None => {
            let height = get("height").map_or(Ok(0.06), |v| number("height", v))?;
            let hot = get("hot").and_then(Value::as_bool).unwrap_or(true);
            let stop = match (get("bounces"), get("duration")) {
                (Some(_), Some(v)) => {
                    return Err(Error::invalid(
                        "duration",
                        v,
                        "not given with bounces (one of the two stops the sequence)",
                    ));
                }
                (_, Some(d)) => Stop::Duration(number("duration", d)?),
                (Some(n), None) => Stop::Bounces(count("bounces", n)? as usize),
                (None, None) => Stop::Bounces(40),
            };
            BounceConfig {
                stop,
                ..BounceConfig::new(height, hot)
            }
        }
    };
    let (params, num) = crate::model::from_kwargs(model, false)?;
    cfg.params = params;
    cfg.numerics = num;
    cfg.rest_height =
        get("rest_height").map_or(Ok(cfg.rest_height), |v| number("rest_height", v))?;
    cfg.fluctuations = if fluct {
        Some(Fluctuations {
            trap_height_spread: get("trap_height_spread")
                .map_or(Ok(0.2), |v| number("trap_height_spread", v))?,
            alpha_spread: get("alpha_spread").map_or(Ok(0.2), |v| number("alpha_spread", v))?,
            seed: get("seed").map_or(Ok(1), |v| count("seed", v))?,
        })
    } else {
        None
    };
    cfg.mass_loss = match get("mass_loss") {
        Some(Value::Bool(true)) => Some(PAPER_MASS_LOSS),
        Some(Value::Bool(false)) | None => None,
        Some(v) => Some(number("mass_loss", v)?),
    };
    if let Some(v) = get("trajectory_interval") {
        let dt = number("trajectory_interval", v)?;
        check_range("trajectory_interval", dt, 1e-7, 1.0)?;
        cfg.trajectory_interval = Some(dt);
    }
    Ok(cfg)
}
