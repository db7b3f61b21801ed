//! `leidenfrost._native`, the extension under the Python package `leidenfrost` (python/):
//! the library's impacts, sweeps, bounce sequences, scenes, runs and track statistics. Results
//! cross as the command line's JSON (the same serialisation, so the same numbers) and tables
//! as numpy columns (no Python object per row); the package's Python code makes DataFrames.

mod model;
mod run;
mod scene;
mod stats;
mod video;
mod work;

use leidenfrost::chain::{ImpactConfig, run_impact};
use leidenfrost::error::{Result, check_range};
use leidenfrost::studies::{self, SweepPlan};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde_json::{Map, Value, json};
use work::{blocking, to_py};

/// Keyword arguments of the model, as the package passes them (a JSON object).
fn kwargs(py: Python<'_>, model: &str) -> PyResult<Map<String, Value>> {
    match serde_json::from_str(model) {
        Ok(Value::Object(o)) => Ok(o),
        _ => Err(work::scene_error(
            py,
            format!("model keywords must be a JSON object, not {model}"),
        )),
    }
}

/// One impact (`leidenfrost impact --json`): the result's JSON, and the trace's columns when
/// `trace_interval` is given.
#[pyfunction]
#[pyo3(signature = (model, height, hot, n_auto, trace_interval, progress))]
fn impact<'py>(
    py: Python<'py>,
    model: &str,
    height: f64,
    hot: bool,
    n_auto: bool,
    trace_interval: Option<f64>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<(String, Option<Bound<'py, PyDict>>)> {
    let kw = kwargs(py, model)?;
    let work = move || -> Result<(Value, Vec<leidenfrost::chain::TraceRow>)> {
        check_range("height", height, 0.0, 100.0)?;
        let (params, num) = model::from_kwargs(&kw, false)?;
        let (params, n_choice) = studies::level_of_detail(params, &num, n_auto)?;
        let mut cfg = ImpactConfig::from_height(params, num, height, hot);
        if let Some(dt) = trace_interval {
            check_range("trace_interval", dt, 1e-9, 1.0)?;
            cfg.trace_interval = Some(dt);
        }
        let imp = run_impact(&cfg)?;
        let mut value = serde_json::to_value(&imp.result).expect("result serialises");
        if let (Some(choice), Value::Object(o)) = (&n_choice, &mut value) {
            o.insert("n_choice".into(), json!(choice));
        }
        Ok((value, imp.trace))
    };
    let (value, trace) = blocking(py, progress, None, work)?.map_err(|e| to_py(py, e))?;
    let trace = match trace_interval {
        Some(_) => {
            let d = PyDict::new(py);
            let col = |f: fn(&leidenfrost::chain::TraceRow) -> f64| {
                PyArray1::from_vec(py, trace.iter().map(f).collect())
            };
            d.set_item("t", col(|r| r.t))?;
            d.set_item("gap", col(|r| r.gap))?;
            d.set_item("pressure", col(|r| r.pressure))?;
            d.set_item("area", col(|r| r.area))?;
            d.set_item("centre_height", col(|r| r.centre_height))?;
            d.set_item("centre_velocity", col(|r| r.centre_velocity))?;
            d.set_item("plate_force", col(|r| r.plate_force))?;
            Some(d)
        }
        None => None,
    };
    Ok((value.to_string(), trace))
}

/// Cold and hot impacts over drop heights (`leidenfrost sweep --json`, Fig. 4d).
#[pyfunction]
#[pyo3(signature = (model, from_height, to_height, points, n_auto, progress))]
fn sweep(
    py: Python<'_>,
    model: &str,
    from_height: f64,
    to_height: f64,
    points: usize,
    n_auto: bool,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    let kw = kwargs(py, model)?;
    let work = move || -> Result<Value> {
        let (params, num) = model::from_kwargs(&kw, true)?;
        let plan = SweepPlan {
            from: from_height,
            to: to_height,
            points,
        };
        // The plan's keys by the keywords' names.
        let heights = plan.heights().map_err(|e| {
            e.named_key(|k| match k {
                "from" => "from_height".into(),
                "to" => "to_height".into(),
                k => k.into(),
            })
        })?;
        let (params, n_choice) = studies::level_of_detail(params, &num, n_auto)?;
        let runs = studies::sweep_runs(&params, &heights);
        let results = studies::run_impacts("sweep: impacts", &num, &runs)?;
        let points = studies::sweep_points(&params, &results);
        let eq = studies::equilibrium_height(&points);
        let crossings = studies::crossings(&points);
        Ok(json!({
            "points": points,
            "equilibrium_height": eq,
            "crossings": crossings,
            "n": params.n,
            "n_choice": n_choice,
        }))
    };
    let value = blocking(py, progress, None, work)?.map_err(|e| to_py(py, e))?;
    Ok(value.to_string())
}

/// One sphere's bounce sequence (`leidenfrost bounce --json`); `options` holds the sequence's
/// keywords (experiment, height, hot, bounces, duration, rest_height, fluctuations, ...).
#[pyfunction]
#[pyo3(signature = (model, options, progress))]
fn bounce(
    py: Python<'_>,
    model: &str,
    options: &str,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<String> {
    let kw = kwargs(py, model)?;
    let opts = kwargs(py, options)?;
    let work = move || -> Result<Value> {
        let cfg = run::bounce_config(&kw, &opts)?;
        let seq = leidenfrost::bounce::run_sequence(&cfg)?;
        Ok(serde_json::to_value(&seq).expect("sequence serialises"))
    };
    let value = blocking(py, progress, None, work)?.map_err(|e| to_py(py, e))?;
    Ok(value.to_string())
}

/// The model's keyword names.
#[pyfunction]
fn model_keys() -> Vec<String> {
    model::keys()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    work::install();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("RECORDING", leidenfrost::output::recording::AVAILABLE)?;
    m.add_function(wrap_pyfunction!(impact, m)?)?;
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(bounce, m)?)?;
    m.add_function(wrap_pyfunction!(model_keys, m)?)?;
    m.add_class::<scene::Scene>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(stats::track_stats, m)?)?;
    m.add_function(wrap_pyfunction!(video::render, m)?)?;
    m.add_function(wrap_pyfunction!(video::calibrate_kicks, m)?)?;
    Ok(())
}
