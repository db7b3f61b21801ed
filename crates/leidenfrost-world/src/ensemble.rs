//! Ensemble plans: a base scene and the scene keys to vary, expanded into members.
//!
//! A plan file (TOML, documented in `scenes/README.md`) names a base `scene`, values `[set]`
//! for every member, and either a `[grid]` of axes (every combination) or a list of
//! `[[members]]` (each a table of overrides), and `replicates`, the members per parameter point.
//! Keys are scene keys, dotted (`"kicks.fraction"`) or as nested tables.
//!
//! Members are numbered in a canonical order: replicate slowest, then the parameter points (the
//! list in file order, or the grid with its keys sorted and the last key varying fastest). Adding
//! replicates or list entries therefore appends members and never renumbers existing ones. Each
//! member's scene `seed` is the first draw of the plan seed's ChaCha8 stream numbered by the
//! member id, unless the plan sets `seed` itself (then replicates must be 1).
//!
//! A member is identified by the SHA-256 of its scene text: an ensemble directory knows which of
//! its members belong to the plan and which were run from something else.

use crate::scene::{Scene, parse_scene};
use leidenfrost_model::error::{Error, Result};
pub use leidenfrost_model::grid::Shard;
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// Most members a plan may expand to.
pub const MAX_MEMBERS: usize = 100_000;

/// Most replicates per parameter point.
pub const MAX_REPLICATES: u64 = 10_000;

/// The keys a plan file may hold at its top level.
const PLAN_KEYS: [&str; 6] = ["scene", "seed", "replicates", "set", "grid", "members"];

/// One member of an ensemble: a scene and where it sits in the plan.
#[derive(Debug, Clone, Serialize)]
pub struct Member {
    /// Position in the canonical order [-].
    pub id: usize,
    /// Parameter point (members differing only by their seed share it) [-].
    pub point: usize,
    /// Replicate at that point, 0.. [-].
    pub replicate: usize,
    /// The plan's values of this member, by key (the varied keys only).
    pub params: Vec<(String, Value)>,
    /// The scene's seed [-].
    pub seed: u64,
    /// The member's scene, as TOML.
    #[serde(skip)]
    pub scene_text: String,
    /// SHA-256 of `scene_text`, hex.
    pub scene_sha256: String,
    /// The member's scene, parsed.
    #[serde(skip)]
    pub scene: Scene,
}

/// A plan expanded.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The plan file.
    pub path: PathBuf,
    /// The base scene file.
    pub scene_path: PathBuf,
    /// The varied keys, in column order (`seed` last when the plan derives it).
    pub axes: Vec<String>,
    /// Parameter points [-].
    pub points: usize,
    /// Every member, by id.
    pub members: Vec<Member>,
}

/// Reads a plan and expands it into members; errors name the plan file, the line and the key.
pub fn load_plan(path: &Path) -> Result<Plan> {
    let text = leidenfrost_model::error::read_text_limited(
        path,
        leidenfrost_model::error::MAX_TEXT_INPUT,
    )?;
    let source = path.display().to_string();
    let line_of = |key: &str| line_of_key(&text, key);
    let at = |key: &str| match line_of(key) {
        Some(l) => format!("{source} line {l}: {key}"),
        None => format!("{source}: {key}"),
    };
    let table: Table = text.parse().map_err(|e: toml::de::Error| {
        Error::invalid(
            &source,
            "(the file)",
            &format!("a TOML plan: {}", e.message()),
        )
    })?;
    for k in table.keys() {
        if !PLAN_KEYS.contains(&k.as_str()) {
            return Err(Error::invalid(
                &at(k),
                "(present)",
                &format!("one of the plan's keys {PLAN_KEYS:?}"),
            ));
        }
    }
    let scene_rel = match table.get("scene") {
        Some(Value::String(s)) => s.clone(),
        Some(v) => return Err(Error::invalid(&at("scene"), v, "a path (string)")),
        None => {
            return Err(Error::invalid(
                &source,
                "(no scene)",
                "a plan naming its base scene: scene = \"fig1a.toml\"",
            ));
        }
    };
    let scene_path = path
        .parent()
        .unwrap_or(Path::new("."))
        .join(Path::new(&scene_rel));
    let base_text = leidenfrost_model::error::read_text_limited(
        &scene_path,
        leidenfrost_model::error::MAX_TEXT_INPUT,
    )?;
    let base: Table = base_text.parse().map_err(|e: toml::de::Error| {
        Error::invalid(
            &scene_path.display().to_string(),
            "(the file)",
            &format!("a TOML scene: {}", e.message()),
        )
    })?;
    // The base must be a valid scene on its own.
    parse_scene(&base_text, &scene_path.display().to_string())?;
    let plan_seed = match table.get("seed") {
        None => 1,
        Some(Value::Integer(s)) if *s >= 0 => *s as u64,
        Some(v) => return Err(Error::invalid(&at("seed"), v, "an integer >= 0")),
    };
    let replicates = match table.get("replicates") {
        None => 1,
        Some(Value::Integer(r)) if (1..=MAX_REPLICATES as i64).contains(r) => *r as usize,
        Some(v) => {
            return Err(Error::invalid(
                &at("replicates"),
                v,
                &format!("an integer in [1, {MAX_REPLICATES}]"),
            ));
        }
    };
    let set = match table.get("set") {
        None => Vec::new(),
        Some(Value::Table(t)) => flatten(t, ""),
        Some(v) => return Err(Error::invalid(&at("set"), v, "a table of scene keys")),
    };
    // Parameter points: each a list of (key, value).
    let (axes, points): (Vec<String>, Vec<Vec<(String, Value)>>) =
        match (table.get("grid"), table.get("members")) {
            (Some(_), Some(_)) => {
                return Err(Error::invalid(
                    &at("members"),
                    "(with [grid])",
                    "either a [grid] or a list of [[members]], not both",
                ));
            }
            (Some(Value::Table(g)), None) => {
                let axes = flatten(g, "");
                if axes.is_empty() {
                    return Err(Error::invalid(&at("grid"), "{}", "at least one axis"));
                }
                let mut values = Vec::new();
                for (k, v) in &axes {
                    match v {
                        Value::Array(a) if !a.is_empty() => values.push(a.clone()),
                        Value::Array(_) => {
                            return Err(Error::invalid(
                                &at(k),
                                "[]",
                                "a non-empty array of the values to try",
                            ));
                        }
                        other => {
                            return Err(Error::invalid(
                                &at(k),
                                other,
                                "an array of the values to try",
                            ));
                        }
                    }
                }
                let count = values
                    .iter()
                    .try_fold(1usize, |n, v| n.checked_mul(v.len()))
                    .filter(|&n| n <= MAX_MEMBERS)
                    .ok_or_else(|| {
                        Error::invalid(
                            &at("grid"),
                            "(too many combinations)",
                            &format!("at most {MAX_MEMBERS} members"),
                        )
                    })?;
                let keys: Vec<String> = axes.iter().map(|(k, _)| k.clone()).collect();
                let pts = (0..count)
                    .map(|mut i| {
                        let mut p = vec![(String::new(), Value::Boolean(false)); keys.len()];
                        for a in (0..keys.len()).rev() {
                            let n = values[a].len();
                            p[a] = (keys[a].clone(), values[a][i % n].clone());
                            i /= n;
                        }
                        p
                    })
                    .collect();
                (keys, pts)
            }
            (Some(v), None) => return Err(Error::invalid(&at("grid"), v, "a table of axes")),
            (None, Some(Value::Array(list))) => {
                if list.is_empty() {
                    return Err(Error::invalid(&at("members"), "[]", "at least one member"));
                }
                let mut keys: Vec<String> = Vec::new();
                let mut pts = Vec::new();
                for (i, m) in list.iter().enumerate() {
                    let Value::Table(t) = m else {
                        return Err(Error::invalid(
                            &at("members"),
                            format!("entry {i}"),
                            "a table of scene keys",
                        ));
                    };
                    let p = flatten(t, "");
                    for (k, _) in &p {
                        if !keys.contains(k) {
                            keys.push(k.clone());
                        }
                    }
                    pts.push(p);
                }
                (keys, pts)
            }
            (None, Some(v)) => {
                return Err(Error::invalid(&at("members"), v, "a list of [[members]]"));
            }
            (None, None) => (Vec::new(), vec![Vec::new()]),
        };
    let seed_given = axes.iter().any(|k| k == "seed") || set.iter().any(|(k, _)| k == "seed");
    if seed_given && replicates > 1 {
        return Err(Error::invalid(
            &at("replicates"),
            replicates,
            "1 when the plan sets `seed` itself (replicates differ only by their derived seed)",
        ));
    }
    if points.len().saturating_mul(replicates) > MAX_MEMBERS {
        return Err(Error::invalid(
            &at("replicates"),
            replicates,
            &format!("at most {MAX_MEMBERS} members in all"),
        ));
    }
    let mut columns = axes.clone();
    if !seed_given {
        columns.push("seed".into());
    }
    let mut members = Vec::with_capacity(points.len() * replicates);
    for replicate in 0..replicates {
        for (point, params) in points.iter().enumerate() {
            let id = members.len();
            let mut scene_table = base.clone();
            for (k, v) in set.iter().chain(params) {
                set_key(&mut scene_table, k, v.clone())
                    .map_err(|why| Error::invalid(&at(k), v, &format!("a scene key ({why})")))?;
            }
            let seed = if seed_given {
                match scene_table.get("seed") {
                    Some(Value::Integer(s)) if *s >= 0 => *s as u64,
                    _ => 1,
                }
            } else {
                let s = member_seed(plan_seed, id as u64);
                // A TOML integer is an i64: the seed's top bit is dropped.
                let s = s >> 1;
                scene_table.insert("seed".into(), Value::Integer(s as i64));
                s
            };
            let scene_text = toml::to_string(&scene_table)
                .map_err(|e| Error::Internal(format!("member scene does not serialise: {e}")))?;
            // A refusal names the member's key path; report it at the plan's line.
            let scene = parse_scene(&scene_text, &format!("{source} member {id}")).map_err(
                |e| match e {
                    Error::InvalidParameter {
                        field,
                        value,
                        range,
                    } => {
                        let path = field.rsplit(": ").next().unwrap_or(&field).to_string();
                        let key = set
                            .iter()
                            .chain(params)
                            .map(|(k, _)| k.as_str())
                            .find(|k| *k == path || path.starts_with(&format!("{k}.")))
                            .unwrap_or(&path);
                        Error::invalid(
                            &at(key),
                            value,
                            &format!("{range} (member {id}'s scene key {path})"),
                        )
                    }
                    other => other,
                },
            )?;
            let mut params = params.clone();
            if !seed_given {
                params.push(("seed".into(), Value::Integer(seed as i64)));
            }
            members.push(Member {
                id,
                point,
                replicate,
                params,
                seed,
                scene_sha256: sha256_hex(scene_text.as_bytes()),
                scene_text,
                scene,
            });
        }
    }
    Ok(Plan {
        path: path.to_path_buf(),
        scene_path,
        axes: columns,
        points: points.len(),
        members,
    })
}

/// The first draw of ChaCha8 stream `id` of the plan seed: adding members leaves the others'.
pub fn member_seed(plan_seed: u64, id: u64) -> u64 {
    let mut rng = ChaCha8Rng::seed_from_u64(plan_seed);
    rng.set_stream(id);
    rng.next_u64()
}

/// SHA-256 of `bytes`, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The directory of member `id` inside an ensemble directory's `members/`.
pub fn member_dir_name(id: usize) -> String {
    format!("{id:05}")
}

/// `(key, value)` for every leaf of `t`, tables flattened to dotted keys, in sorted key order.
fn flatten(t: &Table, prefix: &str) -> Vec<(String, Value)> {
    let mut out = Vec::new();
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(sub) => out.extend(flatten(sub, &key)),
            other => out.push((key, other.clone())),
        }
    }
    out
}

/// Sets the dotted `key` of `t` to `value`, creating tables on the way.
fn set_key(t: &mut Table, key: &str, value: Value) -> std::result::Result<(), String> {
    let mut parts: Vec<&str> = key.split('.').collect();
    let leaf = parts.pop().ok_or("an empty key")?;
    let mut cur = t;
    for p in parts {
        let next = cur
            .entry(p.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        cur = match next {
            Value::Table(sub) => sub,
            _ => return Err(format!("`{p}` is not a table in the base scene")),
        };
    }
    cur.insert(leaf.to_string(), value);
    Ok(())
}

/// The first line of `text` that names `key` (its last dotted part) as a key, 1-based.
fn line_of_key(text: &str, key: &str) -> Option<usize> {
    let quoted = format!("\"{key}\"");
    let last = key.rsplit('.').next().unwrap_or(key);
    let starts_key = |line: &str, k: &str| {
        line.strip_prefix(k)
            .is_some_and(|rest| rest.trim_start().starts_with('='))
    };
    text.lines()
        .position(|l| {
            let l = l.trim_start();
            starts_key(l, &quoted)
                || starts_key(l, key)
                || starts_key(l, last)
                || l.starts_with(&format!("[{key}]"))
                || l.starts_with(&format!("[[{key}]]"))
        })
        .map(|i| i + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn member_seeds_are_per_stream_and_independent_of_the_others() {
        let a: Vec<u64> = (0..4).map(|i| member_seed(7, i)).collect();
        let b: Vec<u64> = (0..8).map(|i| member_seed(7, i)).collect();
        assert_eq!(a[..], b[..4]);
        let mut distinct = b.clone();
        distinct.sort();
        distinct.dedup();
        assert_eq!(distinct.len(), 8);
        assert_ne!(member_seed(8, 0), member_seed(7, 0));
    }

    #[test]
    fn dotted_keys_are_set_through_tables() {
        let mut t: Table = "[kicks]\nfraction = 0.1\n".parse().unwrap();
        set_key(&mut t, "kicks.fraction", Value::Float(0.3)).unwrap();
        set_key(&mut t, "model.n", Value::Integer(51)).unwrap();
        assert_eq!(t["kicks"]["fraction"].as_float(), Some(0.3));
        assert_eq!(t["model"]["n"].as_integer(), Some(51));
        let mut t: Table = "duration = 3.0\n".parse().unwrap();
        assert!(set_key(&mut t, "duration.x", Value::Integer(1)).is_err());
    }
}
