//! The files of an ensemble directory, typed and read and written with serde: `plan.json`
//! ([`PlanFile`]), and each member's `member.json` ([`Manifest`]) and `summary.json` (the run's
//! [`RunSummary`] less what depends on the machine, and its [`TrackColumns`]). The merged
//! table's columns are derived from these types' serialisation ([`SUMMARY_COLUMNS`],
//! [`TRACK_COLUMNS`]), so a field renamed is a column renamed, never a column of nulls.
//!
//! JSON files are written pretty-printed with their keys sorted (serde_json's maps), one newline
//! at the end: the bytes an older build wrote, which this one reads.

use super::{Member, Plan, member_dir_name};
use crate::scene::Fidelity;
use crate::sim::RunSummary;
use leidenfrost_model::error::Error;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::LazyLock;

/// Most bytes of an ensemble directory's `plan.json` (the plan expanded): `ensemble` refuses a
/// plan that expands to more, and `merge` reads no more.
pub const MAX_PLAN_JSON: u64 = 128 << 20;

/// Most bytes of a member's `member.json` or `summary.json` read back (the limit of scenes).
pub(crate) const MAX_MEMBER_JSON: u64 = leidenfrost_model::error::MAX_TEXT_INPUT;

/// The files of a complete member besides its manifest, each listed in `member.json` with its
/// size and SHA-256.
pub const MEMBER_FILES: [&str; 5] = [
    "scene.toml",
    "tracks.csv",
    "impacts.csv",
    "deaths.csv",
    "summary.json",
];

/// The [`RunSummary`] fields that are not merged: how the run was made, not what it found, and
/// (also left out of `summary.json`, [`MACHINE_KEYS`]) what depends on the machine.
pub(crate) const NOT_MERGED: [&str; 8] = [
    "fidelity",
    "levels",
    "map_from_cache",
    "map_extrapolated",
    "interrupted",
    "wall_seconds",
    "realtime_factor",
    "chain_wall_seconds",
];

/// The [`RunSummary`] fields that depend on the machine: kept in `member.json` only (its wall
/// time), so that a member's files are reproducible.
pub(crate) const MACHINE_KEYS: [&str; 3] =
    ["wall_seconds", "realtime_factor", "chain_wall_seconds"];

/// The merged summary fields in column order: [`RunSummary`]'s fields as serde writes them,
/// less [`NOT_MERGED`]; `tracks.*` ([`TRACK_COLUMNS`]) follow.
pub static SUMMARY_COLUMNS: LazyLock<Vec<String>> = LazyLock::new(|| {
    serialised_keys(&RunSummary::example())
        .into_iter()
        .map(|(k, _)| k)
        .filter(|k| !NOT_MERGED.contains(&k.as_str()))
        .collect()
});

/// The merged summary fields that are counts (serialised as integers), checked as such.
pub(crate) static SUMMARY_COUNTS: LazyLock<Vec<String>> = LazyLock::new(|| {
    serialised_keys(&RunSummary::example())
        .into_iter()
        .filter(|(k, integer)| *integer && SUMMARY_COLUMNS.contains(k))
        .map(|(k, _)| k)
        .collect()
});

/// The track statistics of `summary.json`'s `tracks` object, in column order: the fields of
/// [`TrackColumns`].
pub static TRACK_COLUMNS: LazyLock<Vec<String>> = LazyLock::new(|| {
    serialised_keys(&TrackColumns::default())
        .into_iter()
        .map(|(k, _)| k)
        .collect()
});

/// The keys of `value`'s JSON serialisation in the order serde writes them (a struct's fields in
/// declaration order, which `serde_json::Value`'s sorted maps lose), each with whether its value
/// is an integer.
fn serialised_keys<T: Serialize>(value: &T) -> Vec<(String, bool)> {
    struct Keys(Vec<(String, bool)>);
    impl<'de> Deserialize<'de> for Keys {
        fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Keys, D::Error> {
            struct Visit;
            impl<'de> serde::de::Visitor<'de> for Visit {
                type Value = Keys;
                fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                    f.write_str("a JSON object")
                }
                fn visit_map<A: serde::de::MapAccess<'de>>(
                    self,
                    mut map: A,
                ) -> Result<Keys, A::Error> {
                    let mut keys = Vec::new();
                    while let Some(k) = map.next_key::<String>()? {
                        let v: serde_json::Value = map.next_value()?;
                        keys.push((k, v.is_u64() || v.is_i64()));
                    }
                    Ok(Keys(keys))
                }
            }
            d.deserialize_map(Visit)
        }
    }
    let text = serde_json::to_string(value).expect("a summary serialises");
    serde_json::from_str::<Keys>(&text)
        .expect("a struct serialises to a JSON object")
        .0
}

impl RunSummary {
    /// A summary with every field set (counts 1, numbers 0.5): the shape the merged columns
    /// are derived from.
    fn example() -> RunSummary {
        RunSummary {
            spheres: 1,
            duration: 0.5,
            impacts: 1,
            mean_bounce_height: 0.5,
            mean_horizontal_speed: 0.5,
            max_horizontal_speed: 0.5,
            fidelity: Fidelity::Auto,
            levels: [1, 0, 0],
            map_from_cache: Some(false),
            map_source: None,
            map_extrapolated: 1,
            resting: 1,
            lost: 1,
            fractured: 1,
            boiled_away: 1,
            interrupted: false,
            steps: 1,
            wall_seconds: 0.5,
            realtime_factor: 0.5,
            chain_wall_seconds: 0.5,
        }
    }
}

/// The track statistics a member's `summary.json` holds (`tracks`), each null where the run was
/// too short for it or it is not finite.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackColumns {
    /// Diffusion coefficient from the mean squared displacement's long-time slope [m^2/s].
    pub msd_diffusion: Option<f64>,
    /// Exponent of the MSD at short lag times [-].
    pub msd_short_exponent: Option<f64>,
    /// Exponent of the MSD at long lag times [-].
    pub msd_long_exponent: Option<f64>,
    /// Persistence time of the horizontal velocity [s].
    pub persistence_time: Option<f64>,
    /// Green-Kubo diffusion coefficient, from the velocity autocorrelation [m^2/s].
    pub green_kubo_diffusion: Option<f64>,
    /// Mean horizontal speed [m/s].
    pub speed_mean: Option<f64>,
    /// Median horizontal speed [m/s].
    pub speed_median: Option<f64>,
    /// 95th percentile of the horizontal speed [m/s].
    pub speed_p95: Option<f64>,
    /// Sphere-sphere contacts per sphere and second [1/s].
    pub contact_rate: Option<f64>,
    /// Fraction of the time spent near the rim [-].
    pub wall_fraction: Option<f64>,
}

/// A member's `summary.json`: `summary` without [`MACHINE_KEYS`], and `tracks` (null when its
/// statistics could not be computed).
pub fn summary_text(summary: &RunSummary, tracks: Option<TrackColumns>) -> String {
    let mut s = serde_json::to_value(summary).expect("a summary serialises");
    if let serde_json::Value::Object(o) = &mut s {
        for k in MACHINE_KEYS {
            o.remove(k);
        }
        o.insert(
            "tracks".into(),
            serde_json::to_value(tracks).expect("track statistics serialise"),
        );
    }
    json_text(&s)
}

/// `value` as an ensemble directory's JSON files are written: pretty, keys sorted, a newline
/// at the end.
fn json_text<T: Serialize>(value: &T) -> String {
    let v = serde_json::to_value(value).expect("JSON serialises");
    serde_json::to_string_pretty(&v).expect("JSON serialises") + "\n"
}

/// The plan's values of a member, by key (JSON of the plan's TOML values).
pub type Params = serde_json::Map<String, serde_json::Value>;

/// A member as `plan.json` lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanMember {
    /// The member's id [-].
    pub member: usize,
    /// Its parameter point [-].
    pub point: usize,
    /// Its replicate [-].
    pub replicate: usize,
    /// The plan's values of this member, by key.
    pub params: Params,
    /// Its scene's seed [-].
    pub seed: u64,
    /// SHA-256 of its scene text, hex.
    pub scene_sha256: String,
}

impl PlanMember {
    /// Member `m` as `plan.json` lists it.
    pub fn of(m: &Member) -> PlanMember {
        PlanMember {
            member: m.id,
            point: m.point,
            replicate: m.replicate,
            params: params_of(m),
            seed: m.seed,
            scene_sha256: m.scene_sha256.clone(),
        }
    }
}

/// The plan's values of member `m` as JSON, by key.
pub fn params_of(m: &Member) -> Params {
    m.params
        .iter()
        .map(|(k, v)| {
            (
                k.clone(),
                serde_json::to_value(v).unwrap_or(serde_json::Value::Null),
            )
        })
        .collect()
}

/// An ensemble directory's `plan.json`: the plan as expanded, the reference `merge` checks
/// members against.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanFile {
    /// The plan file, as given.
    pub plan: String,
    /// Its base scene file.
    pub scene: String,
    /// Crate version that expanded it.
    pub version: String,
    /// The varied keys, in column order.
    pub axes: Vec<String>,
    /// Parameter points [-].
    pub points: usize,
    /// Every member, by id.
    pub members: Vec<PlanMember>,
}

impl PlanFile {
    /// `plan` expanded by crate `version`.
    pub fn of(plan: &Plan, version: &str) -> PlanFile {
        PlanFile {
            plan: plan.path.display().to_string(),
            scene: plan.scene_path.display().to_string(),
            version: version.to_string(),
            axes: plan.axes.clone(),
            points: plan.points,
            members: plan.members.iter().map(PlanMember::of).collect(),
        }
    }

    /// The file's text.
    pub fn to_text(&self) -> String {
        json_text(self)
    }

    /// Reads and checks `plan.json` at `path` (at most [`MAX_PLAN_JSON`] bytes): every field
    /// present and of its type, members in order of their ids.
    pub fn read(path: &Path) -> std::result::Result<PlanFile, String> {
        let o = read_json_object(path, MAX_PLAN_JSON)?;
        let plan = PlanFile::deserialize(serde_json::Value::Object(o)).map_err(|e| {
            format!(
                "{}: {e} (expected the plan.json of `leidenfrost ensemble`)",
                path.display()
            )
        })?;
        for (i, m) in plan.members.iter().enumerate() {
            if m.member != i {
                return Err(format!(
                    "{}: members[{i}].member = {}: expected {i} (members in order)",
                    path.display(),
                    m.member
                ));
            }
        }
        Ok(plan)
    }
}

/// A file as a member's manifest records it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileRecord {
    /// Size [bytes].
    pub bytes: u64,
    /// SHA-256 of the contents, hex.
    pub sha256: String,
}

/// The size and SHA-256 of the file at `path`, read in pieces.
pub fn file_record(path: &Path) -> std::io::Result<FileRecord> {
    use std::io::Read;
    let mut file = std::fs::File::open(path)?;
    let mut hasher = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut bytes = 0u64;
    loop {
        let n = file.read(&mut buf)?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
        bytes += n as u64;
    }
    let sha256 = hasher
        .finalize()
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    Ok(FileRecord { bytes, sha256 })
}

/// A member's manifest, `member.json`, written last into its directory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The member's id [-].
    pub member: usize,
    /// Its parameter point [-].
    pub point: usize,
    /// Its replicate [-].
    pub replicate: usize,
    /// The plan's values of this member, by key.
    pub params: serde_json::Map<String, serde_json::Value>,
    /// Its scene's seed [-].
    pub seed: u64,
    /// SHA-256 of its scene text, hex.
    pub scene_sha256: String,
    /// Crate version that ran it.
    pub version: String,
    /// `complete`.
    pub status: String,
    /// Wall time of its run [s].
    pub wall_seconds: f64,
    /// Every file of [`MEMBER_FILES`] by name, as written.
    pub files: BTreeMap<String, FileRecord>,
}

/// Reads the JSON object at `path` (at most `limit` bytes); errors name the file.
pub(crate) fn read_json_object(
    path: &Path,
    limit: u64,
) -> std::result::Result<serde_json::Map<String, serde_json::Value>, String> {
    let text = leidenfrost_model::error::read_text_limited(path, limit).map_err(|e| match e {
        Error::Input { source, .. } => format!("{}: {source}", path.display()),
        Error::InvalidParameter { value, range, .. } => {
            format!("{}: {value} (expected {range})", path.display())
        }
        other => format!("{}: {other}", path.display()),
    })?;
    match serde_json::from_str::<serde_json::Value>(&text) {
        Ok(serde_json::Value::Object(o)) => Ok(o),
        Ok(_) => Err(format!("{}: not a JSON object", path.display())),
        Err(e) => Err(format!("{}: {e}", path.display())),
    }
}

/// Field `key` of the object `o` read from `path`, of type `T` (`what` says which); errors
/// name the file and the field.
fn field<T: serde::de::DeserializeOwned>(
    o: &serde_json::Map<String, serde_json::Value>,
    path: &Path,
    key: &str,
    what: &str,
) -> std::result::Result<T, String> {
    field_named(o, path, key, key, what)
}

/// [`field`], the field named `shown` in messages (`members[3].member`).
fn field_named<T: serde::de::DeserializeOwned>(
    o: &serde_json::Map<String, serde_json::Value>,
    path: &Path,
    key: &str,
    shown: &str,
    what: &str,
) -> std::result::Result<T, String> {
    let v = o
        .get(key)
        .ok_or_else(|| format!("{}: {shown} (not given): expected {what}", path.display()))?;
    serde_json::from_value(v.clone())
        .map_err(|_| format!("{}: {shown} = {v}: expected {what}", path.display()))
}

impl Manifest {
    /// The file's text.
    pub fn to_text(&self) -> String {
        json_text(self)
    }

    /// Reads and checks `member.json` at `path`: every field present and of its type.
    pub fn read(path: &Path) -> std::result::Result<Manifest, String> {
        let o = read_json_object(path, MAX_MEMBER_JSON)?;
        let wall_seconds: f64 = field(&o, path, "wall_seconds", "a number of seconds >= 0")?;
        if !(wall_seconds.is_finite() && wall_seconds >= 0.0) {
            return Err(format!(
                "{}: wall_seconds = {wall_seconds}: expected a number of seconds >= 0",
                path.display()
            ));
        }
        Ok(Manifest {
            member: field(&o, path, "member", "a member id (an integer >= 0)")?,
            point: field(&o, path, "point", "a point (an integer >= 0)")?,
            replicate: field(&o, path, "replicate", "a replicate (an integer >= 0)")?,
            params: field(&o, path, "params", "an object of the member's values")?,
            seed: field(&o, path, "seed", "a seed (an integer >= 0)")?,
            scene_sha256: field(&o, path, "scene_sha256", "a SHA-256 (a string)")?,
            version: field(&o, path, "version", "a crate version (a string)")?,
            status: field(&o, path, "status", "\"complete\"")?,
            wall_seconds,
            files: field(
                &o,
                path,
                "files",
                "an object of the member's files, each {\"bytes\", \"sha256\"}",
            )?,
        })
    }
}

/// The numbers `merge` takes from a member's `summary.json`, checked: in column order
/// ([`SUMMARY_COLUMNS`], then `tracks.` and [`TRACK_COLUMNS`]), each a JSON number or null
/// (no value: a float that was not finite, or track statistics the run was too short for).
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// (column, value).
    pub columns: Vec<(String, serde_json::Value)>,
}

impl Summary {
    /// Reads and checks `summary.json` at `path`: counts are integers >= 0, the other run
    /// numbers finite and >= 0 or null, `tracks` null or an object of finite numbers or nulls.
    pub fn read(path: &Path) -> std::result::Result<Summary, String> {
        use serde_json::Value as J;
        let o = read_json_object(path, MAX_MEMBER_JSON)?;
        let bad = |key: &str, v: &J, what: &str| {
            format!("{}: {key} = {v}: expected {what}", path.display())
        };
        let mut columns = Vec::new();
        for key in SUMMARY_COLUMNS.iter().map(String::as_str) {
            let v = o
                .get(key)
                .ok_or_else(|| format!("{}: {key} (not given)", path.display()))?;
            if SUMMARY_COUNTS.iter().any(|c| c == key) {
                if v.as_u64().is_none() {
                    return Err(bad(key, v, "a count (an integer >= 0)"));
                }
            } else if !(v.is_null() || v.as_f64().is_some_and(|x| x.is_finite() && x >= 0.0)) {
                return Err(bad(key, v, "a finite number >= 0 (or null)"));
            }
            columns.push((key.to_string(), v.clone()));
        }
        let tracks = o
            .get("tracks")
            .ok_or_else(|| format!("{}: tracks (not given)", path.display()))?;
        for key in TRACK_COLUMNS.iter() {
            let v = match tracks {
                J::Null => &J::Null,
                J::Object(t) => t
                    .get(key)
                    .ok_or_else(|| format!("{}: tracks.{key} (not given)", path.display()))?,
                other => {
                    return Err(bad(
                        "tracks",
                        other,
                        "an object of track statistics or null",
                    ));
                }
            };
            if !(v.is_null() || v.as_f64().is_some_and(f64::is_finite)) {
                return Err(bad(
                    &format!("tracks.{key}"),
                    v,
                    "a finite number (or null)",
                ));
            }
            columns.push((format!("tracks.{key}"), v.clone()));
        }
        Ok(Summary { columns })
    }
}

/// What a member's directory in `members/` holds.
#[derive(Debug)]
pub enum MemberState {
    /// Not there (not run, or a run was killed before it completed).
    Pending,
    /// Complete: its manifest and summary, checked.
    Complete(Box<(Manifest, Summary)>),
    /// Run from another scene than the plan's member (the plan changed).
    Foreign(String),
    /// There but not complete as the manifest says (a file missing, changed or cut short).
    Corrupt(String),
}

/// The state of member `id` of a plan (its scene's SHA-256 `scene_sha256`) in the ensemble
/// directory `members`: the one definition of a complete member, for `ensemble` (which skips
/// it) and `merge` (which merges it). Complete: `NNNNN/member.json` reads, names member `id` and
/// the plan's scene hash, says `complete`, `summary.json` holds the numbers merged, and every
/// file of [`MEMBER_FILES`] is listed in the manifest with the size and SHA-256 it has now.
pub fn member_state(members: &Path, id: usize, scene_sha256: &str) -> MemberState {
    let dir = members.join(member_dir_name(id));
    if std::fs::symlink_metadata(&dir).is_err() {
        return MemberState::Pending;
    }
    let path = dir.join("member.json");
    let m = match Manifest::read(&path) {
        Ok(m) => m,
        Err(why) => return MemberState::Corrupt(why),
    };
    if m.scene_sha256 != scene_sha256 {
        return MemberState::Foreign(format!(
            "{} was run from a scene with SHA-256 {}, the plan's member {id} has {scene_sha256}",
            dir.display(),
            m.scene_sha256
        ));
    }
    if m.member != id {
        return MemberState::Corrupt(format!(
            "{}: member = {}: expected {id}, the directory's member",
            path.display(),
            m.member
        ));
    }
    if m.status != "complete" {
        return MemberState::Corrupt(format!(
            "{}: status = {:?}: expected \"complete\"",
            path.display(),
            m.status
        ));
    }
    let summary = match Summary::read(&dir.join("summary.json")) {
        Ok(s) => s,
        Err(why) => return MemberState::Corrupt(why),
    };
    for name in MEMBER_FILES {
        let file = dir.join(name);
        let Some(want) = m.files.get(name) else {
            return MemberState::Corrupt(format!(
                "{}: files.{name} (not given): expected the record of {}",
                path.display(),
                file.display()
            ));
        };
        match file_record(&file) {
            Ok(got) if got == *want => {}
            Ok(got) if got.bytes != want.bytes => {
                return MemberState::Corrupt(format!(
                    "{}: {} bytes, its manifest says {} (cut short or changed after the member \
                     completed)",
                    file.display(),
                    got.bytes,
                    want.bytes
                ));
            }
            Ok(_) => {
                return MemberState::Corrupt(format!(
                    "{}: its SHA-256 is not the one its manifest records (changed after the \
                     member completed)",
                    file.display()
                ));
            }
            Err(e) => return MemberState::Corrupt(format!("{}: {e}", file.display())),
        }
    }
    MemberState::Complete(Box::new((m, summary)))
}

/// What `merge` takes from `plan.json`: the axes and each member's scene hash, by id.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRecord {
    /// The varied keys, in column order.
    pub axes: Vec<String>,
    /// Each member's scene SHA-256, by id.
    pub scene_sha256: Vec<String>,
}

impl PlanRecord {
    /// Reads and checks `plan.json` at `path` ([`PlanFile::read`]).
    pub fn read(path: &Path) -> std::result::Result<PlanRecord, String> {
        let plan = PlanFile::read(path)?;
        Ok(PlanRecord {
            axes: plan.axes,
            scene_sha256: plan.members.into_iter().map(|m| m.scene_sha256).collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The merged columns are the run summary's fields as serialised, less those not merged,
    /// in their order; each name left out is one of the summary's (a renamed one would be a
    /// column again, not a silent gap).
    #[test]
    fn merged_columns_are_the_run_summary_s_and_the_track_statistics_fields() {
        let keys: Vec<String> = serialised_keys(&RunSummary::example())
            .into_iter()
            .map(|(k, _)| k)
            .collect();
        for k in NOT_MERGED.iter().chain(&MACHINE_KEYS) {
            assert!(keys.iter().any(|x| x == k), "{k} is not a RunSummary field");
        }
        assert_eq!(
            *SUMMARY_COLUMNS,
            [
                "spheres",
                "duration",
                "impacts",
                "mean_bounce_height",
                "mean_horizontal_speed",
                "max_horizontal_speed",
                "resting",
                "lost",
                "fractured",
                "boiled_away",
                "steps",
            ]
        );
        assert_eq!(
            *SUMMARY_COUNTS,
            [
                "spheres",
                "impacts",
                "resting",
                "lost",
                "fractured",
                "boiled_away",
                "steps"
            ]
        );
        assert_eq!(TRACK_COLUMNS.len(), 10);
        assert_eq!(TRACK_COLUMNS[0], "msd_diffusion");
        assert_eq!(TRACK_COLUMNS[9], "wall_fraction");
    }

    /// A summary.json as written reads back with a value in every merged column: the columns
    /// and the written keys cannot drift apart (a column missing from the file is refused, one
    /// null where the run had a number would show here).
    #[test]
    fn a_summary_written_reads_back_with_every_column_set() {
        let dir = std::env::temp_dir().join(format!("lf-summary-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("summary.json");
        let tracks = TrackColumns {
            msd_diffusion: Some(1e-4),
            msd_short_exponent: Some(2.0),
            msd_long_exponent: Some(1.0),
            persistence_time: Some(0.2),
            green_kubo_diffusion: Some(1e-4),
            speed_mean: Some(0.1),
            speed_median: Some(0.08),
            speed_p95: Some(0.3),
            contact_rate: Some(0.5),
            wall_fraction: Some(0.25),
        };
        let text = summary_text(&RunSummary::example(), Some(tracks));
        for k in MACHINE_KEYS {
            assert!(!text.contains(&format!("\"{k}\"")), "{k} in {text}");
        }
        std::fs::write(&path, &text).unwrap();
        let s = Summary::read(&path).unwrap();
        assert_eq!(s.columns.len(), SUMMARY_COLUMNS.len() + TRACK_COLUMNS.len());
        for (k, v) in &s.columns {
            assert!(v.is_number(), "column {k} = {v}");
        }
        // No track statistics: their columns are null, the run's are not.
        std::fs::write(&path, summary_text(&RunSummary::example(), None)).unwrap();
        let s = Summary::read(&path).unwrap();
        for (k, v) in &s.columns {
            assert_eq!(v.is_null(), k.starts_with("tracks."), "column {k} = {v}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
