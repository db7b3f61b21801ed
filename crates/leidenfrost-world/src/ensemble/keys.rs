//! A scene with some of its keys changed by their dotted names, the names of a plan's `[set]`
//! (a front end's `scene.set("kicks.fraction", 0.3)`).

use super::{find_line, set_key, toml_error};
use crate::scene::{Scene, parse_scene};
use leidenfrost_model::error::{Error, Result};
use toml::de::DeTable;
use toml::{Table, Value};

/// The scene `base` (its text, read from `source`) with each dotted key of `sets` set to its
/// value in turn, as TOML and parsed. The checks are the scene file's: a refusal of a changed
/// key (or of a key inside a changed table) names it as `changed(key)`, any other key by
/// `source`'s line, as [`parse_scene`] of `base` would.
pub fn scene_with(
    base: &str,
    source: &str,
    sets: &[(String, Value)],
    changed: impl Fn(&str) -> String,
) -> Result<(String, Scene)> {
    let mut table: Table =
        toml::from_str(base).map_err(|e| toml_error(source, base, &e, "a TOML scene"))?;
    for (k, v) in sets {
        set_key(&mut table, k, v.clone())
            .map_err(|why| Error::invalid(&changed(k), v, &format!("a scene key ({why})")))?;
    }
    let text = toml::to_string(&table)
        .map_err(|e| Error::Internal(format!("scene does not serialise: {e}")))?;
    let tree = DeTable::parse(base).ok().map(|t| t.into_inner());
    let relocate = |field: String| -> String {
        let path = field
            .strip_prefix(source)
            .and_then(|rest| rest.split_once(": "))
            .map_or(field.as_str(), |(_, p)| p);
        let path = path.strip_suffix(" (not given)").unwrap_or(path);
        let inside = |outer: &str, inner: &str| {
            inner
                .strip_prefix(outer)
                .is_some_and(|r| r.starts_with('.') || r.starts_with('['))
        };
        match sets
            .iter()
            .rev()
            .find(|(k, _)| path == k || inside(k, path) || inside(path, k))
        {
            Some((k, _)) if k == path => changed(k),
            Some((k, _)) => format!("{} ({path})", changed(k)),
            None => match tree.as_ref().map(|t| find_line(base, t, path)) {
                Some((line, true)) => format!("{source} line {line}: {path}"),
                Some((line, false)) => format!("{source} line {line}: {path} (not given)"),
                None => format!("{source} line 1: {path} (not given)"),
            },
        }
    };
    let scene = parse_scene(&text, source).map_err(|e| match e {
        Error::InvalidParameter {
            field,
            value,
            range,
        } => Error::InvalidParameter {
            field: relocate(field),
            value,
            range,
        },
        Error::UnstableStep {
            field,
            dt,
            limit,
            stepper,
            context,
        } => Error::UnstableStep {
            field: relocate(field),
            dt,
            limit,
            stepper,
            context,
        },
        other => other,
    })?;
    Ok((text, scene))
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "duration = 1.0\n[spawn]\ncount = 3\nregion = [-0.05, 0.05, -0.05, 0.05]\ndrop_height = [0.01, 0.02]\n";

    #[test]
    fn a_changed_key_is_checked_and_named_as_changed() {
        let named = |k: &str| format!("set {k}");
        let (_, sc) = scene_with(
            BASE,
            "s.toml",
            &[("kicks.fraction".into(), Value::Float(0.25))],
            named,
        )
        .unwrap();
        assert_eq!(sc.kicks.fraction, 0.25);
        let e = scene_with(
            BASE,
            "s.toml",
            &[("kicks.fraction".into(), Value::Float(11.0))],
            named,
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("invalid set kicks.fraction = 11"), "{e}");
        // A key the base sets keeps its line when another key is changed.
        let e = scene_with(
            "duration = -1.0\n[[spheres]]\nposition = [0.0, 0.0, 0.01]\n",
            "s.toml",
            &[("seed".into(), Value::Integer(2))],
            named,
        )
        .unwrap_err()
        .to_string();
        assert!(e.starts_with("invalid s.toml line 1: duration = -1"), "{e}");
    }
}
