//! Ensemble plans: a base scene and the scene keys to vary, expanded into members.
//!
//! A plan file (TOML, documented in `docs/reference/scenes.md`) names a base `scene`, values `[set]`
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

mod files;
mod keys;

pub use files::*;
pub use keys::scene_with;

use crate::scene::{Scene, parse_scene};
use leidenfrost_model::error::{Error, Result};
pub use leidenfrost_model::grid::Shard;
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use toml::de::DeTable;
use toml::{Table, Value};

/// Most members a plan may expand to.
pub(crate) const MAX_MEMBERS: usize = 100_000;

/// Most replicates per parameter point.
pub(crate) const MAX_REPLICATES: u64 = 10_000;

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
#[allow(
    clippy::too_many_lines,
    reason = "one pass over the plan: every check names the plan's line through the same locator, and each member's scene is refused at the line that set its key"
)]
pub fn load_plan(path: &Path) -> Result<Plan> {
    let text = leidenfrost_model::error::read_text_limited(
        path,
        leidenfrost_model::error::MAX_TEXT_INPUT,
    )?;
    let source = path.display().to_string();
    let tree = DeTable::parse(&text)
        .map_err(|e| toml_error(&source, &text, &e, "a TOML plan"))?
        .into_inner();
    let table: Table =
        toml::from_str(&text).map_err(|e| toml_error(&source, &text, &e, "a TOML plan"))?;
    let pt = PlanText {
        source: &source,
        text: &text,
        tree: &tree,
    };
    let top = |key: &str| pt.at(pt.top_line(key), key);
    for k in table.keys() {
        if !PLAN_KEYS.contains(&k.as_str()) {
            return Err(Error::invalid(
                &top(k),
                "(present)",
                &format!("one of the plan's keys {PLAN_KEYS:?}"),
            ));
        }
    }
    let scene_rel = match table.get("scene") {
        Some(Value::String(s)) => s.clone(),
        Some(v) => return Err(Error::invalid(&top("scene"), v, "a path (string)")),
        None => {
            return Err(Error::invalid(
                &format!("{source} line 1: scene (not given)"),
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
    )
    .map_err(|e| match e {
        Error::Input { path, source } => Error::invalid(
            &top("scene"),
            format!("{scene_rel:?}"),
            &format!("a readable scene file (cannot read {path}: {source})"),
        ),
        other => other,
    })?;
    let scene_source = scene_path.display().to_string();
    // The base must be a valid scene on its own (its messages name its own lines).
    parse_scene(&base_text, &scene_source)?;
    let base: Table = toml::from_str(&base_text)
        .map_err(|e| toml_error(&scene_source, &base_text, &e, "a TOML scene"))?;
    let base_tree = DeTable::parse(&base_text).ok().map(|t| t.into_inner());
    let plan_seed = match table.get("seed") {
        None => 1,
        Some(Value::Integer(s)) if *s >= 0 => *s as u64,
        Some(v) => return Err(Error::invalid(&top("seed"), v, "an integer >= 0")),
    };
    let replicates = match table.get("replicates") {
        None => 1,
        Some(Value::Integer(r)) if (1..=MAX_REPLICATES as i64).contains(r) => *r as usize,
        Some(v) => {
            return Err(Error::invalid(
                &top("replicates"),
                v,
                &format!("an integer in [1, {MAX_REPLICATES}]"),
            ));
        }
    };
    let set = match table.get("set") {
        None => Section::default(),
        Some(Value::Table(t)) => pt.section("[set]", pt.top_line("set"), t, pt.top_table("set")),
        Some(v) => return Err(Error::invalid(&top("set"), v, "a table of scene keys")),
    };
    let mut set_keys = Keys::default();
    set_keys.add(&pt, None, &set)?;
    // Parameter points: each a list of (key, value, line).
    let (axes, points): (Vec<String>, Vec<Vec<Entry>>) =
        match (table.get("grid"), table.get("members")) {
            (Some(_), Some(_)) => {
                return Err(Error::invalid(
                    &top("members"),
                    "(with [grid])",
                    "either a [grid] or a list of [[members]], not both",
                ));
            }
            (Some(Value::Table(g)), None) => {
                let grid = pt.section("[grid]", pt.top_line("grid"), g, pt.top_table("grid"));
                Keys::default().add(&pt, Some(&set_keys), &grid)?;
                if grid.entries.is_empty() {
                    return Err(Error::invalid(&top("grid"), "{}", "at least one axis"));
                }
                let mut values = Vec::new();
                for (k, v, line) in &grid.entries {
                    match v {
                        Value::Array(a) if !a.is_empty() => values.push(a.clone()),
                        Value::Array(_) => {
                            return Err(Error::invalid(
                                &pt.at(*line, k),
                                "[]",
                                "a non-empty array of the values to try",
                            ));
                        }
                        other => {
                            return Err(Error::invalid(
                                &pt.at(*line, k),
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
                            &top("grid"),
                            "(too many combinations)",
                            &format!("at most {MAX_MEMBERS} members"),
                        )
                    })?;
                let keys: Vec<String> = grid.entries.iter().map(|(k, _, _)| k.clone()).collect();
                let pts = (0..count)
                    .map(|mut i| {
                        let mut p = vec![(String::new(), Value::Boolean(false), 0); keys.len()];
                        for a in (0..keys.len()).rev() {
                            let n = values[a].len();
                            p[a] = (keys[a].clone(), values[a][i % n].clone(), grid.entries[a].2);
                            i /= n;
                        }
                        p
                    })
                    .collect();
                (keys, pts)
            }
            (Some(v), None) => return Err(Error::invalid(&top("grid"), v, "a table of axes")),
            (None, Some(Value::Array(list))) => {
                if list.is_empty() {
                    return Err(Error::invalid(&top("members"), "[]", "at least one member"));
                }
                let mut keys: Vec<String> = Vec::new();
                let mut known = std::collections::HashSet::new();
                let mut pts = Vec::new();
                for (i, m) in list.iter().enumerate() {
                    let (line, de) = pt.member_entry(i);
                    let Value::Table(t) = m else {
                        return Err(Error::invalid(
                            &pt.at(line, "members"),
                            format!("entry {i} ({m})"),
                            "a table of scene keys",
                        ));
                    };
                    let entry = pt.section(&format!("[[members]] entry {i}"), line, t, de);
                    Keys::default().add(&pt, Some(&set_keys), &entry)?;
                    for (k, _, _) in &entry.entries {
                        if known.insert(k.clone()) {
                            keys.push(k.clone());
                        }
                    }
                    pts.push(entry.entries);
                }
                (keys, pts)
            }
            (None, Some(v)) => {
                return Err(Error::invalid(&top("members"), v, "a list of [[members]]"));
            }
            (None, None) => (Vec::new(), vec![Vec::new()]),
        };
    let seed_given =
        axes.iter().any(|k| k == "seed") || set.entries.iter().any(|(k, _, _)| k == "seed");
    if seed_given && replicates > 1 {
        return Err(Error::invalid(
            &top("replicates"),
            replicates,
            "1 when the plan sets `seed` itself (replicates differ only by their derived seed)",
        ));
    }
    if points.len().saturating_mul(replicates) > MAX_MEMBERS {
        return Err(Error::invalid(
            &top("replicates"),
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
            for (k, v, line) in set.entries.iter().chain(params) {
                set_key(&mut scene_table, k, v.clone()).map_err(|why| {
                    Error::invalid(&pt.at(*line, k), v, &format!("a scene key ({why})"))
                })?;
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
            if scene_text.len() as u64 > leidenfrost_model::error::MAX_TEXT_INPUT {
                return Err(Error::invalid(
                    &format!("{source}: member {id}"),
                    format!("a scene of {} bytes", scene_text.len()),
                    &format!(
                        "member scenes of at most {} bytes (what `run` reads)",
                        leidenfrost_model::error::MAX_TEXT_INPUT
                    ),
                ));
            }
            // A refusal names the member's key path: report it at the plan's line that sets it,
            // else at the base scene's line.
            let member_source = format!("{source} member {id}");
            let relocate = |field: String| -> String {
                let path = field
                    .strip_prefix(&member_source)
                    .and_then(|rest| rest.split_once(": "))
                    .map_or(field.as_str(), |(_, p)| p);
                let path = path.strip_suffix(" (not given)").unwrap_or(path);
                let inside = |outer: &str, inner: &str| {
                    inner
                        .strip_prefix(outer)
                        .is_some_and(|r| r.starts_with('.') || r.starts_with('['))
                };
                let written = set
                    .entries
                    .iter()
                    .chain(params)
                    .find(|(k, _, _)| path == k || inside(k, path) || inside(path, k));
                match written {
                    Some((k, _, line)) if k == path => pt.at(*line, k),
                    Some((k, _, line)) => format!("{} ({path})", pt.at(*line, k)),
                    None => match base_tree.as_ref().map(|t| find_line(&base_text, t, path)) {
                        Some((line, true)) => format!("{scene_source} line {line}: {path}"),
                        Some((line, false)) => {
                            format!("{scene_source} line {line}: {path} (not given)")
                        }
                        None => format!("{scene_source} line 1: {path} (not given)"),
                    },
                }
            };
            let scene = parse_scene(&scene_text, &member_source).map_err(|e| match e {
                Error::InvalidParameter {
                    field,
                    value,
                    range,
                } => Error::InvalidParameter {
                    field: relocate(field),
                    value,
                    range: format!(
                        "{range} (in member {id}'s scene: the base scene with the plan's values)"
                    ),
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
                    context: format!("{context} (in member {id}'s scene)"),
                },
                other => other,
            })?;
            let mut params: Vec<(String, Value)> = params
                .iter()
                .map(|(k, v, _)| (k.clone(), v.clone()))
                .collect();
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

/// A scene key of a plan: (dotted key, value, line of its key).
type Entry = (String, Value, usize);

/// A table of scene keys in a plan (`[set]`, `[grid]`, an entry of `[[members]]`), flattened.
#[derive(Default)]
struct Section {
    /// How messages name it: `[set]`, `[grid]`, `[[members]] entry 2`.
    name: String,
    /// Every leaf, tables flattened to dotted keys, in sorted key order.
    entries: Vec<Entry>,
}

/// A plan's text and its parsed tree (with spans), for messages naming a line and a key.
struct PlanText<'a> {
    source: &'a str,
    text: &'a str,
    tree: &'a DeTable<'a>,
}

impl<'a> PlanText<'a> {
    /// `plan.toml line 7: kicks.fraction`.
    fn at(&self, line: usize, key: &str) -> String {
        format!("{} line {line}: {key}", self.source)
    }

    /// Line of the top-level key `key` (1 if it is not written).
    fn top_line(&self, key: &str) -> usize {
        self.tree
            .get_key_value(key)
            .map_or(1, |(k, _)| line_at(self.text, k.span().start))
    }

    fn top_table(&self, key: &str) -> Option<&'a DeTable<'a>> {
        self.tree.get(key).and_then(|v| v.get_ref().as_table())
    }

    /// Line and tree of entry `i` of `[[members]]` (or of `members = [...]`).
    fn member_entry(&self, i: usize) -> (usize, Option<&'a DeTable<'a>>) {
        let Some(element) = self
            .tree
            .get("members")
            .and_then(|v| v.get_ref().as_array())
            .and_then(|a| a.get(i))
        else {
            return (self.top_line("members"), None);
        };
        let mut offset = element.span().start;
        if element.get_ref().is_table() && element.span().is_empty() {
            // An array of tables' element starts at its `[[members]]` header: the i-th one.
            let mut at = 0;
            let mut seen = 0;
            for line in self.text.split_inclusive('\n') {
                let t = line.trim_start();
                if let Some(rest) = t.strip_prefix("[[")
                    && rest.split("]]").next().map(str::trim) == Some("members")
                {
                    if seen == i {
                        offset = at + (line.len() - t.len());
                        break;
                    }
                    seen += 1;
                }
                at += line.len();
            }
        }
        (line_at(self.text, offset), element.get_ref().as_table())
    }

    /// The section `name` of table `t` (written at `line`, its tree `de`), flattened.
    fn section(&self, name: &str, line: usize, t: &Table, de: Option<&DeTable<'_>>) -> Section {
        let mut entries = Vec::new();
        self.walk(t, de, "", line, &mut entries);
        Section {
            name: name.to_string(),
            entries,
        }
    }

    fn walk(
        &self,
        t: &Table,
        de: Option<&DeTable<'_>>,
        prefix: &str,
        line: usize,
        out: &mut Vec<Entry>,
    ) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            let (line, sub) = match de.and_then(|d| d.get_key_value(k.as_str())) {
                Some((dk, dv)) => (line_at(self.text, dk.span().start), dv.get_ref().as_table()),
                None => (line, None),
            };
            match v {
                Value::Table(sub_table) => self.walk(sub_table, sub, &key, line, out),
                other => out.push((key, other.clone(), line)),
            }
        }
    }
}

/// The keys of a section (and the prefixes of dotted ones), to refuse a scene key written twice.
#[derive(Default)]
struct Keys<'s> {
    /// Key -> its line.
    written: HashMap<&'s str, usize>,
    /// Each proper dotted prefix of a key (`kicks` of `kicks.fraction`) -> that key and its line.
    inside: HashMap<&'s str, (&'s str, usize)>,
}

impl<'s> Keys<'s> {
    /// Adds the keys of `section`, refusing a key written twice in it (`"kicks.fraction"` and
    /// `[set.kicks] fraction` are the same key), a key inside another's value (`kicks = 1` and
    /// `"kicks.fraction"`), a key with an empty part, and any of those against `base` (the
    /// plan's `[set]` when `section` is a parameter point).
    fn add(&mut self, pt: &PlanText, base: Option<&Keys<'s>>, section: &'s Section) -> Result<()> {
        let same = |line: usize, key: &str, other: &str, other_line: usize, in_set: bool| {
            let range = match (other == key, in_set) {
                (true, false) => format!(
                    "a scene key written once in {} (line {other_line} writes it too: a dotted \
                     key and a table name the same scene key)",
                    section.name
                ),
                (true, true) => format!(
                    "a scene key of either [set] or {}, not both (line {other_line} writes it \
                     in [set])",
                    section.name
                ),
                (false, _) => format!(
                    "keys apart from each other ({other} at line {other_line}{} overlaps {key}: \
                     one is inside the other; set the table or its keys, not both)",
                    if in_set { " in [set]" } else { "" }
                ),
            };
            let value = if other == key {
                "(written twice)"
            } else {
                "(a key inside another's value)"
            };
            Error::invalid(&pt.at(line, key), value, &range)
        };
        for (key, _, line) in &section.entries {
            let key = key.as_str();
            if key.split('.').any(str::is_empty) {
                return Err(Error::invalid(
                    &pt.at(*line, key),
                    "(an empty part)",
                    "a dotted scene key of non-empty names (`\"kicks.fraction\"`)",
                ));
            }
            let prefixes = || key.match_indices('.').map(|(i, _)| &key[..i]);
            let mut against: Vec<(&Keys, bool)> = vec![(&*self, false)];
            if let Some(b) = base {
                against.push((b, true));
            }
            for &(keys, in_set) in &against {
                if let Some(&l) = keys.written.get(key) {
                    return Err(same(*line, key, key, l, in_set));
                }
                if let Some(&(other, l)) = keys.inside.get(key) {
                    return Err(same(*line, key, other, l, in_set));
                }
                for p in prefixes() {
                    if let Some(&l) = keys.written.get(p) {
                        return Err(same(*line, key, p, l, in_set));
                    }
                }
            }
            self.written.insert(key, *line);
            for p in prefixes() {
                self.inside.entry(p).or_insert((key, *line));
            }
        }
        Ok(())
    }
}

/// 1-based line of byte `offset` of `text`.
fn line_at(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Where the key path `path` (`plate.radius`, `spheres[1].position`) is written in a scene's
/// tree: its line and whether the whole path is written (else the line of its deepest written
/// ancestor, or 1).
fn find_line(text: &str, tree: &DeTable, path: &str) -> (usize, bool) {
    let mut table = tree;
    let mut line = 1;
    let segs: Vec<&str> = path.split('.').collect();
    for (n, seg) in segs.iter().enumerate() {
        let (name, index) = match seg.split_once('[') {
            Some((n, i)) => (n, i.strip_suffix(']').and_then(|i| i.parse::<usize>().ok())),
            None => (*seg, None),
        };
        let Some((k, mut v)) = table.get_key_value(name) else {
            return (line, false);
        };
        line = line_at(text, k.span().start);
        if let Some(i) = index {
            let Some(e) = v.get_ref().as_array().and_then(|a| a.get(i)) else {
                return (line, false);
            };
            v = e;
            if !v.span().is_empty() {
                line = line_at(text, v.span().start);
            }
        }
        if n + 1 == segs.len() {
            return (line, true);
        }
        match v.get_ref().as_table() {
            Some(t) => table = t,
            None => return (line, false),
        }
    }
    (line, true)
}

/// A TOML error of `text` (from `source`) as bad input naming the line and what is there.
fn toml_error(source: &str, text: &str, e: &toml::de::Error, what: &str) -> Error {
    let message = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
    let field = match e.span() {
        Some(span) => {
            let line = line_at(text, span.start);
            // The key written on that line (`"kicks.fraction" = = 1`), else the text at the error.
            let key = text
                .lines()
                .nth(line - 1)
                .and_then(|l| l.split_once('='))
                .map(|(k, _)| k.trim().trim_matches('"'))
                .filter(|k| !k.is_empty() && !k.starts_with('['));
            let culprit = key
                .or_else(|| text.get(span).map(str::trim))
                .filter(|s| !s.is_empty() && s.len() <= 80 && !s.contains('\n'));
            match culprit {
                Some(c) => format!("{source} line {line}: {c}"),
                None => format!("{source} line {line}"),
            }
        }
        None => source.to_string(),
    };
    Error::invalid(&field, message, what)
}

/// The first draw of ChaCha8 stream `id` of the plan seed: adding members leaves the others'.
pub(crate) fn member_seed(plan_seed: u64, id: u64) -> u64 {
    let mut rng = ChaCha8Rng::seed_from_u64(plan_seed);
    rng.set_stream(id);
    rng.next_u64()
}

/// SHA-256 of `bytes`, lower-case hex.
pub(crate) fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The directory of member `id` inside an ensemble directory's `members/`.
pub fn member_dir_name(id: usize) -> String {
    format!("{id:05}")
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
