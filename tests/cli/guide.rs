//! The guide against the tool: the scene reference's keys and defaults are the scene types',
//! the output reference lists exactly the columns and JSON fields the commands write, and every
//! quick shell block of the README and the tutorials runs and exits 0 (the slow ones, marked
//! `sh slow`, are run by docs/measure/run-doc-commands.sh).

use crate::support::{fresh_dir, run_in, s};
use leidenfrost::world::scene::{Ageing, Output, Scene, Spawn, SphereSpec};
use pulldown_cmark::{CodeBlockKind, Event, Parser, Tag, TagEnd};
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// The tables of a Markdown text, each under the last heading before it: (heading, rows of
/// cells as plain text with code spans kept in backticks), header row left out.
fn tables(markdown: &str) -> Vec<(String, Vec<Vec<String>>)> {
    let opts = pulldown_cmark::Options::ENABLE_TABLES;
    let mut out = Vec::new();
    let mut heading = String::new();
    let mut in_heading = false;
    let mut in_head_row = false;
    let mut rows: Vec<Vec<String>> = Vec::new();
    for event in Parser::new_ext(markdown, opts) {
        match event {
            Event::Start(Tag::Heading { .. }) => {
                in_heading = true;
                heading.clear();
            }
            Event::End(TagEnd::Heading(_)) => in_heading = false,
            Event::Start(Tag::Table(_)) => rows.clear(),
            Event::End(TagEnd::Table) => out.push((heading.clone(), std::mem::take(&mut rows))),
            Event::Start(Tag::TableHead) => in_head_row = true,
            Event::End(TagEnd::TableHead) => in_head_row = false,
            Event::Start(Tag::TableRow) => rows.push(Vec::new()),
            Event::Start(Tag::TableCell) if !in_head_row => {
                if let Some(r) = rows.last_mut() {
                    r.push(String::new());
                }
            }
            Event::Text(t) | Event::Code(t) if in_heading => heading.push_str(&t),
            Event::Text(t) if !in_head_row => {
                if let Some(c) = rows.last_mut().and_then(|r| r.last_mut()) {
                    c.push_str(&t);
                }
            }
            Event::Code(t) if !in_head_row => {
                if let Some(c) = rows.last_mut().and_then(|r| r.last_mut()) {
                    c.push('`');
                    c.push_str(&t);
                    c.push('`');
                }
            }
            _ => {}
        }
    }
    out
}

/// The code spans of a cell: "`x`, `y`" gives x and y.
fn codes(cell: &str) -> Vec<String> {
    cell.split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// A scene with every optional key present, to list the types' keys.
fn full_scene() -> Scene {
    let mut scene = Scene {
        spheres: vec![SphereSpec::default()],
        spawn: Some(Spawn::default()),
        ageing: Some(Ageing {
            fracture_mean_impacts: Some(1000.0),
            ..Ageing::default()
        }),
        output: Output {
            tracks: Some("t.csv".into()),
            impacts: Some("i.csv".into()),
            rrd: Some("r.rrd".into()),
            plot: Some("p.png".into()),
            deaths: Some("d.csv".into()),
            survival_plot: Some("s.png".into()),
            ..Output::default()
        },
        ..Scene::default()
    };
    scene.model.dt = Some(1e-6);
    scene
}

/// The keys of one table of a serialised scene.
fn keys_of(v: &Value) -> BTreeSet<String> {
    v.as_object()
        .unwrap()
        .iter()
        // Tables and arrays of tables are tables of their own.
        .filter(|(_, x)| !(x.is_object() || x.get(0).is_some_and(Value::is_object)))
        .map(|(k, _)| k.clone())
        .collect()
}

/// The scene table a heading of the reference documents: "Top level", "`[plate]`", ...
fn table_of(heading: &str) -> Option<&str> {
    if heading == "Top level" {
        return Some("");
    }
    heading
        .strip_prefix("[[")
        .and_then(|h| h.strip_suffix("]]"))
        .or_else(|| heading.strip_prefix('[').and_then(|h| h.strip_suffix(']')))
}

/// A documented default as a value: a number (or a/b), a string, a boolean or an array;
/// None for "required", "none", "automatic".
fn documented_default(cell: &str) -> Option<Value> {
    let t = cell.trim().trim_matches('`').trim();
    if let Some((a, b)) = t.split_once('/')
        && let (Ok(a), Ok(b)) = (a.trim().parse::<f64>(), b.trim().parse::<f64>())
    {
        return Some(Value::from(a / b));
    }
    serde_json::from_str(t).ok()
}

fn same_value(doc: &Value, typ: &Value) -> bool {
    match (doc, typ) {
        (Value::Number(a), Value::Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            (a - b).abs() <= 1e-12 * a.abs().max(b.abs())
        }
        (Value::Array(a), Value::Array(b)) => {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same_value(x, y))
        }
        _ => doc == typ,
    }
}

#[test]
fn scene_reference_matches_the_scene_types() {
    let full = serde_json::to_value(full_scene()).unwrap();
    let default = serde_json::to_value(Scene::default()).unwrap();
    let text = read("docs/reference/scenes.md");
    let mut documented: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut bad = Vec::new();
    for (heading, rows) in tables(&text) {
        let Some(table) = table_of(&heading) else {
            continue;
        };
        let node = |v: &Value| -> Value {
            if table.is_empty() {
                v.clone()
            } else {
                v[table].clone()
            }
        };
        let default_t = node(&default);
        for row in rows {
            let key = codes(&row[0])
                .into_iter()
                .next()
                .expect("a key in backticks");
            documented
                .entry(table.to_string())
                .or_default()
                .insert(key.clone());
            let want = documented_default(&row[2]);
            // Optional tables (spawn, ageing) and the explicit sphere have no default scene's
            // entry: their defaults are the types' own.
            let own = match table {
                "spawn" => serde_json::to_value(Spawn::default()).unwrap(),
                "ageing" => serde_json::to_value(Ageing::default()).unwrap(),
                "spheres" => serde_json::to_value(SphereSpec::default()).unwrap(),
                _ => default_t.clone(),
            };
            let have = own.get(&key).cloned();
            let cell = row[2].trim();
            match (&want, &have) {
                (Some(w), Some(h)) if !same_value(w, h) => {
                    bad.push(format!("{table}.{key}: documented {cell}, the type's {h}"));
                }
                (None, Some(h)) if !matches!(cell, "required") && !h.is_null() => {
                    bad.push(format!("{table}.{key}: documented {cell}, the type's {h}"));
                }
                (Some(_), None) => bad.push(format!("{table}.{key}: documented {cell}, none")),
                _ => {}
            }
        }
    }
    // Every key of every table, both ways.
    let mut typed: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    typed.insert(String::new(), keys_of(&full));
    for (k, v) in full.as_object().unwrap() {
        if v.is_object() {
            typed.insert(k.clone(), keys_of(v));
        } else if let Some(first) = v.get(0).filter(|x| x.is_object()) {
            typed.insert(k.clone(), keys_of(first));
        }
    }
    assert_eq!(
        documented, typed,
        "docs/reference/scenes.md's tables against the scene types' keys"
    );
    assert!(bad.is_empty(), "defaults:\n{}", bad.join("\n"));
}

#[test]
fn the_default_parser_reads_the_references_forms() {
    assert_eq!(documented_default("1/120"), Some(Value::from(1.0 / 120.0)));
    assert_eq!(documented_default("`\"auto\"`"), Some(Value::from("auto")));
    assert_eq!(
        documented_default("`[0, 0, 0]`"),
        Some(serde_json::json!([0, 0, 0]))
    );
    assert_eq!(documented_default("1.5e-7"), Some(Value::from(1.5e-7)));
    assert_eq!(documented_default("required"), None);
    assert!(same_value(&Value::from(9.8), &Value::from(9.8)));
    assert!(!same_value(&Value::from(9.8), &Value::from(9.81)));
}

/// The first line of a CSV file, split.
fn header(path: &Path) -> BTreeSet<String> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .next()
        .unwrap_or_default()
        .split(',')
        .map(str::to_string)
        .collect()
}

fn ok_in(dir: &Path, args: &[&str]) -> String {
    let o = run_in(dir, args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

fn json_keys(stdout: &str) -> BTreeSet<String> {
    let v: Value = serde_json::from_str(stdout).expect("one JSON object");
    v.as_object().unwrap().keys().cloned().collect()
}

#[test]
fn output_reference_lists_every_column_and_field() {
    let dir = fresh_dir("outputs");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/fig1a.toml");
    let run_json = ok_in(
        &dir,
        &[
            "run",
            scene,
            "--fidelity",
            "map",
            "--duration",
            "0.5",
            "--no-scene-outputs",
            "--tracks",
            "tracks.csv",
            "--impacts",
            "impacts.csv",
            "--deaths",
            "deaths.csv",
            "--json",
        ],
    );
    ok_in(
        &dir,
        &[
            "run",
            scene,
            "--fidelity",
            "map",
            "--duration",
            "0.5",
            "--no-scene-outputs",
            "--tracks",
            "trackpy.csv",
            "--tracks-format",
            "trackpy",
            "--fps",
            "100",
        ],
    );
    let impact_json = ok_in(&dir, &["impact", "--trace", "trace.csv", "--json"]);
    ok_in(&dir, &["sweep", "--points", "4", "--out", "sweep.csv"]);
    ok_in(
        &dir,
        &[
            "bounce",
            "--bounces",
            "3",
            "--out",
            "bounce.csv",
            "--trajectory",
            "traj.csv",
        ],
    );
    // The reference's tables in their order, each against what the tool writes.
    let actual = [
        header(&dir.join("tracks.csv")),
        header(&dir.join("trackpy.csv")),
        header(&dir.join("impacts.csv")),
        header(&dir.join("deaths.csv")),
        json_keys(&run_json),
        json_keys(&impact_json),
        header(&dir.join("trace.csv")),
        header(&dir.join("sweep.csv")),
        header(&dir.join("bounce.csv")),
    ];
    let text = read("docs/reference/outputs.md");
    let documented: Vec<BTreeSet<String>> = tables(&text)
        .into_iter()
        .map(|(_, rows)| rows.iter().flat_map(|r| codes(&r[0])).collect())
        .collect();
    assert_eq!(
        documented.len(),
        actual.len(),
        "tables in docs/reference/outputs.md"
    );
    for (i, (d, a)) in documented.iter().zip(&actual).enumerate() {
        assert_eq!(
            d, a,
            "table {i} of docs/reference/outputs.md against the tool's"
        );
    }
    // The trajectory, described in a sentence.
    assert_eq!(
        header(&dir.join("traj.csv")),
        ["t", "height"].map(String::from).into()
    );
    assert!(text.contains("`t` [s] and `height` [m]"));
}

/// The fenced blocks of a Markdown text: (info string, body).
fn blocks(markdown: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut cur: Option<(String, String)> = None;
    for event in Parser::new(markdown) {
        match event {
            Event::Start(Tag::CodeBlock(CodeBlockKind::Fenced(info))) => {
                cur = Some((info.to_string(), String::new()));
            }
            Event::Start(Tag::CodeBlock(CodeBlockKind::Indented)) => {
                cur = Some((String::new(), String::new()));
            }
            Event::Text(t) => {
                if let Some((_, body)) = cur.as_mut() {
                    body.push_str(&t);
                }
            }
            Event::End(TagEnd::CodeBlock) => out.extend(cur.take()),
            _ => {}
        }
    }
    out
}

/// The pages whose shell blocks are commands a reader runs.
fn command_pages() -> Vec<String> {
    let mut pages = vec![
        "README.md".to_string(),
        "docs/getting-started.md".to_string(),
    ];
    let mut tutorials: Vec<String> = std::fs::read_dir(root().join("docs/tutorials"))
        .unwrap()
        .map(|e| {
            format!(
                "docs/tutorials/{}",
                e.unwrap().file_name().to_string_lossy()
            )
        })
        .filter(|p| p.ends_with(".md"))
        .collect();
    tutorials.sort();
    pages.extend(tutorials);
    pages
}

/// A copy of the bundled scenes in `dir/scenes`.
fn copy_scenes(dir: &Path) {
    let to = dir.join("scenes");
    std::fs::create_dir_all(&to).unwrap();
    for e in std::fs::read_dir(root().join("scenes")).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
    }
}

#[test]
fn every_block_says_what_it_is() {
    let mut bad = Vec::new();
    for page in command_pages() {
        for (info, body) in blocks(&read(&page)) {
            if info.trim().is_empty() {
                bad.push(format!("{page}: a block without a language: {body:.60}"));
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}

#[test]
fn quick_shell_blocks_run_and_exit_0() {
    let bin = PathBuf::from(env!("CARGO_BIN_EXE_leidenfrost"));
    let path = format!(
        "{}:{}",
        bin.parent().unwrap().display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut ran = 0;
    for page in command_pages() {
        let dir = fresh_dir(&page.replace('/', "-"));
        copy_scenes(&dir);
        for (info, body) in blocks(&read(&page)) {
            if info.trim() != "sh" {
                continue;
            }
            let script = body.replace("cargo run --release -- ", "leidenfrost ");
            assert!(
                !script.contains("cargo "),
                "{page}: a quick block runs cargo: {script}"
            );
            let out = Command::new("bash")
                .args(["-euo", "pipefail", "-c", &script])
                .current_dir(&dir)
                .env("PATH", &path)
                .env("LEIDENFROST_CACHE", dir.join("cache"))
                .env_remove("SLURM_ARRAY_TASK_ID")
                .env_remove("SLURM_ARRAY_TASK_COUNT")
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{page}, in {}:\n{script}\nexit {:?}: {}",
                s(&dir),
                out.status.code(),
                String::from_utf8_lossy(&out.stderr)
            );
            ran += 1;
        }
    }
    assert!(ran >= 8, "only {ran} quick blocks found");
}

#[test]
fn exit_codes_page_lists_the_codes_help_gives() {
    let help = crate::support::ok_stdout(&["--help"]);
    let page = read("docs/reference/exit-codes.md");
    let listed: BTreeSet<String> = tables(&page)
        .into_iter()
        .next()
        .expect("the codes' table")
        .1
        .iter()
        .flat_map(|r| {
            r[0].split(',')
                .map(|c| c.trim().to_string())
                .collect::<Vec<_>>()
        })
        .collect();
    // The numbers of --help's "Exit codes:" paragraph.
    let (_, codes) = help
        .split_once("Exit codes:")
        .expect("--help lists the exit codes");
    let from_help: BTreeSet<String> = codes
        .split(|c: char| !c.is_ascii_digit())
        .filter(|t| !t.is_empty())
        .map(String::from)
        .collect();
    assert_eq!(
        listed, from_help,
        "docs/reference/exit-codes.md against --help"
    );
    assert!(
        listed.contains("143") && listed.contains("141"),
        "{listed:?}"
    );
}
