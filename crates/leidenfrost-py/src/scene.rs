//! Scenes: read from a TOML file or string, keys changed by their dotted names.

use crate::work::{scene_error, to_py};
use leidenfrost::error::{MAX_TEXT_INPUT, read_text_limited};
use leidenfrost::world::ensemble::scene_with;
use leidenfrost::world::scene::{self, Scene as WorldScene};
use pyo3::prelude::*;
use std::path::PathBuf;

/// A scene of the many-sphere world: the text it was read from, the keys changed since, and
/// the scene they make, checked as a scene file is.
#[pyclass(module = "leidenfrost._native", name = "Scene")]
#[derive(Clone)]
pub struct Scene {
    /// Where the text came from (a path, or `<string>`): messages start with it.
    source: String,
    /// The file's directory, if read from one.
    dir: Option<PathBuf>,
    base: String,
    sets: Vec<(String, toml::Value)>,
    text: String,
    pub scene: WorldScene,
}

/// A Python value (as JSON) as TOML.
fn toml_value(py: Python<'_>, key: &str, json: &str) -> PyResult<toml::Value> {
    let v: serde_json::Value = serde_json::from_str(json)
        .map_err(|e| scene_error(py, format!("{key}: not a value of a scene ({e})")))?;
    if v.is_null() {
        return Err(scene_error(
            py,
            format!("invalid {key} = None: accepted range is a value (TOML has no null)"),
        ));
    }
    toml::Value::try_from(v).map_err(|e| scene_error(py, format!("{key}: not a TOML value ({e})")))
}

#[pymethods]
impl Scene {
    /// Reads and checks the scene file at `path`.
    #[staticmethod]
    fn from_file(py: Python<'_>, path: PathBuf) -> PyResult<Scene> {
        let text = read_text_limited(&path, MAX_TEXT_INPUT).map_err(|e| to_py(py, e))?;
        let source = path.display().to_string();
        let sc = scene::parse_scene(&text, &source).map_err(|e| to_py(py, e))?;
        Ok(Scene {
            source,
            dir: path.parent().map(PathBuf::from),
            base: text.clone(),
            sets: Vec::new(),
            text,
            scene: sc,
        })
    }

    /// Parses and checks a scene from TOML text; `source` starts its messages.
    #[staticmethod]
    #[pyo3(signature = (text, source = "<string>".to_string()))]
    fn from_toml(py: Python<'_>, text: String, source: String) -> PyResult<Scene> {
        let sc = scene::parse_scene(&text, &source).map_err(|e| to_py(py, e))?;
        Ok(Scene {
            source,
            dir: None,
            base: text.clone(),
            sets: Vec::new(),
            text,
            scene: sc,
        })
    }

    /// Sets the dotted `key` (a plan's `[set]` name) to the value `json`, checked with the
    /// whole scene; on a refusal the scene is left as it was.
    fn set(&mut self, py: Python<'_>, key: &str, json: &str) -> PyResult<()> {
        let value = toml_value(py, key, json)?;
        let mut sets = self.sets.clone();
        sets.retain(|(k, _)| k != key);
        sets.push((key.to_string(), value));
        let (text, sc) = scene_with(&self.base, &self.source, &sets, |k| {
            format!("{} set {k}", self.source)
        })
        .map_err(|e| to_py(py, e))?;
        self.sets = sets;
        self.text = text;
        self.scene = sc;
        Ok(())
    }

    /// The value at the dotted `key` as JSON, defaults included (`None` if no such key).
    fn get(&self, key: &str) -> Option<String> {
        let mut v = serde_json::to_value(&self.scene).ok()?;
        for part in key.split('.') {
            v = v.get(part)?.clone();
        }
        Some(v.to_string())
    }

    /// An independent copy.
    fn copy(&self) -> Scene {
        self.clone()
    }

    /// The scene as TOML: the text read with the keys set since.
    fn to_toml(&self) -> String {
        self.text.clone()
    }

    /// Where the scene was read from.
    #[getter]
    fn source(&self) -> String {
        self.source.clone()
    }

    /// The directory of the file read, if any.
    #[getter]
    fn directory(&self) -> Option<PathBuf> {
        self.dir.clone()
    }

    /// The keys set since it was read, in order.
    #[getter]
    fn changed(&self) -> Vec<String> {
        self.sets.iter().map(|(k, _)| k.clone()).collect()
    }

    /// Number of spheres (listed and spawned) [-].
    #[getter]
    fn sphere_count(&self) -> usize {
        self.scene.sphere_count()
    }

    /// The scene's simulated time [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.scene.duration
    }

    /// Interval between track samples [s].
    #[getter]
    fn track_interval(&self) -> f64 {
        self.scene.output.track_interval
    }

    /// The whole scene, defaults included, as JSON.
    fn to_json(&self) -> String {
        serde_json::to_string(&self.scene).unwrap_or_default()
    }

    fn __repr__(&self) -> String {
        let changed = if self.sets.is_empty() {
            String::new()
        } else {
            format!(", changed {:?}", self.changed())
        };
        format!(
            "Scene({:?}: {} spheres, {} s{changed})",
            self.source,
            self.scene.sphere_count(),
            self.scene.duration
        )
    }
}
