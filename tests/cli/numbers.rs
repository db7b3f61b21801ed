//! The guide's numbers against the tool. A number followed by a marker,
//! `3.301<!--check sweep --json | equilibrium_height x100-->`, is what the command prints in that
//! JSON field (times the scale), to the digits quoted: the commands run in a directory holding a
//! copy of the bundled scenes (`&&` chains commands; the last one's JSON is read).

use crate::support::{fresh_dir, run_in};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const OPEN: &str = "<!--check ";

/// One marked number: where it is, what it says, and how the tool computes it.
#[derive(Debug, PartialEq)]
struct Marked {
    place: String,
    quoted: String,
    command: String,
    field: String,
    scale: f64,
}

/// The number that ends `before`: the longest suffix that reads as one (digits, a point, an
/// exponent), or None.
fn trailing_number(before: &str) -> Option<&str> {
    let start = before
        .char_indices()
        .rev()
        .take(24)
        .map(|(i, _)| i)
        .filter(|&i| {
            let t = &before[i..];
            t.starts_with(|c: char| c.is_ascii_digit() || c == '-')
                && t.parse::<f64>().is_ok()
                && !before[..i].ends_with(|c: char| c.is_ascii_alphanumeric() || c == '.')
        })
        .last()?;
    Some(&before[start..])
}

fn markers(file: &str, text: &str) -> Vec<Marked> {
    let mut out = Vec::new();
    let mut rest = text;
    let mut offset = 0;
    while let Some(i) = rest.find(OPEN) {
        let after = &rest[i + OPEN.len()..];
        let end = after.find("-->").expect("a closed marker");
        let body = after[..end].trim();
        let line = text[..offset + i].lines().count();
        let place = format!("{file}:{line}");
        let (command, target) = body
            .rsplit_once('|')
            .unwrap_or_else(|| panic!("{place}: no |"));
        let mut target = target.split_whitespace();
        let field = target.next().unwrap_or_else(|| panic!("{place}: no field"));
        let scale = target.next().map_or(1.0, |x| {
            x.strip_prefix('x')
                .and_then(|x| x.parse().ok())
                .unwrap_or_else(|| panic!("{place}: scale {x}"))
        });
        let quoted = trailing_number(&rest[..i])
            .unwrap_or_else(|| panic!("{place}: no number before the marker"));
        out.push(Marked {
            place,
            quoted: quoted.to_string(),
            command: command.trim().to_string(),
            field: field.to_string(),
            scale,
        });
        offset += i + OPEN.len() + end;
        rest = &text[offset..];
    }
    out
}

/// A field of a JSON value by a dotted path whose keys may hold dots themselves
/// (`points.0.tracks.green_kubo_diffusion_mean`): the longest key that matches first; `len` of
/// an array is its length.
fn field(v: &Value, path: &str) -> Option<Value> {
    if path.is_empty() {
        return Some(v.clone());
    }
    if path == "len" && v.is_array() {
        return v.as_array().map(|a| Value::from(a.len()));
    }
    let parts: Vec<&str> = path.split('.').collect();
    (1..=parts.len()).rev().find_map(|n| {
        let key = parts[..n].join(".");
        let rest = parts[n..].join(".");
        let next = match v {
            Value::Object(m) => m.get(&key),
            Value::Array(a) => key.parse::<usize>().ok().and_then(|i| a.get(i)),
            _ => None,
        }?;
        field(next, &rest)
    })
}

/// Half a unit of the quoted number's last digit.
fn half_unit(quoted: &str) -> f64 {
    let (mantissa, exp) = quoted
        .split_once(['e', 'E'])
        .map_or((quoted, 0), |(m, e)| (m, e.parse::<i32>().unwrap()));
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len());
    0.5 * 10f64.powi(exp - i32::try_from(decimals).unwrap())
}

fn guide_files() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "md") {
                out.push(p);
            }
        }
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("README.md")];
    walk(&root.join("docs"), &mut files);
    files.sort();
    files
}

/// What a marker's command prints: its commands run in order in a fresh directory.
fn json_of(command: &str, dir: &Path) -> Value {
    let mut last = String::new();
    for part in command.split("&&") {
        let args: Vec<&str> = part.split_whitespace().collect();
        let o = run_in(dir, &args);
        assert!(
            o.status.success(),
            "{command}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        last = String::from_utf8(o.stdout).unwrap();
    }
    serde_json::from_str(&last).unwrap_or_else(|e| panic!("{command}: no JSON ({e})"))
}

#[test]
fn the_marker_reader_finds_number_command_and_field() {
    let m = markers(
        "a.md",
        "at 3.301<!--check sweep --json | equilibrium_height x100--> cm, D 1.89e-3<!--check \
         merge runs --json | points.0.tracks.green_kubo_diffusion_mean--> and 16<!--check \
         impact --json | gap_cycles-->",
    );
    assert_eq!(m.len(), 3);
    assert_eq!(m[0].quoted, "3.301");
    assert_eq!(m[0].command, "sweep --json");
    assert_eq!(m[0].field, "equilibrium_height");
    assert!((m[0].scale - 100.0).abs() < 1e-12);
    assert_eq!(m[1].quoted, "1.89e-3");
    assert_eq!(m[2].quoted, "16");
    assert!((half_unit("3.301") - 5e-4).abs() < 1e-15);
    assert!((half_unit("1.89e-3") - 5e-6).abs() < 1e-18);
    assert!((half_unit("16") - 0.5).abs() < 1e-15);
    let v = serde_json::json!({"points": [{"tracks.green_kubo_diffusion_mean": 2.0}]});
    assert_eq!(
        field(&v, "points.0.tracks.green_kubo_diffusion_mean"),
        Some(Value::from(2.0))
    );
    assert_eq!(field(&v, "points.len"), Some(Value::from(1)));
    assert_eq!(field(&v, "points.1.x"), None);
    // A number the tool does not print is caught: 3.31 is not 3.301 to its digits.
    let (q, value) = (3.31_f64, 3.301_f64);
    assert!((q - value).abs() > half_unit("3.31"));
}

#[test]
fn the_guides_marked_numbers_are_the_tools() {
    let mut all = Vec::new();
    for file in guide_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        let name = file.strip_prefix(env!("CARGO_MANIFEST_DIR")).unwrap();
        all.extend(markers(&name.display().to_string(), &text));
    }
    assert!(all.len() >= 20, "only {} marked numbers", all.len());
    let mut outputs: BTreeMap<String, Value> = BTreeMap::new();
    let mut bad = Vec::new();
    for m in &all {
        let json = outputs.entry(m.command.clone()).or_insert_with(|| {
            let dir = fresh_dir("numbers");
            let scenes = dir.join("scenes");
            std::fs::create_dir_all(&scenes).unwrap();
            let bundled = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
            for e in std::fs::read_dir(bundled).unwrap() {
                let p = e.unwrap().path();
                std::fs::copy(&p, scenes.join(p.file_name().unwrap())).unwrap();
            }
            json_of(&m.command, &dir)
        });
        let Some(value) = field(json, &m.field).as_ref().and_then(Value::as_f64) else {
            bad.push(format!(
                "{}: {} has no number {}",
                m.place, m.command, m.field
            ));
            continue;
        };
        let quoted: f64 = m.quoted.parse().unwrap();
        let tool = value * m.scale;
        if (quoted - tool).abs() > half_unit(&m.quoted) * (1.0 + 1e-9) {
            bad.push(format!(
                "{}: the guide says {}, `leidenfrost {}` gives {tool} ({} x {})",
                m.place, m.quoted, m.command, m.field, m.scale
            ));
        }
    }
    assert!(bad.is_empty(), "numbers that drifted:\n{}", bad.join("\n"));
}
