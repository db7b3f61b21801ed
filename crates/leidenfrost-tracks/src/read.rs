//! Reading tracks: trackpy's output as it is, or this project's tracks CSV.
//!
//! - **trackpy**: a CSV whose header names `frame`, `particle`, `x` and `y` in any order (other
//!   columns, `z` and pandas' unnamed index column are ignored); positions in pixels, frames
//!   whole numbers from 0. Pixels become metres with the metres per pixel, and image rows (y
//!   down) become y up: x = (column - cx) mpp, y = (cy - row) mpp about an origin pixel
//!   (cx, cy) (default (0, 0)); frames become seconds with the frames per second.
//! - **native** (`leidenfrost run --tracks`): `t, id, x, y, z, vx, vy, vz` in seconds and
//!   metres; the frame of a row is t / frame interval rounded, the interval given or taken as the
//!   median step between successive times.
//!
//! Every refusal names the source, the line (the header is line 1) and the column.

use crate::error::{Error, Result};
use crate::{Track, Tracks};
use serde::Serialize;
use std::path::Path;

/// The format a tracks file was read as.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Format {
    /// trackpy's `frame, particle, x, y` in pixels.
    Trackpy,
    /// This project's `t, id, x, y, ...` in seconds and metres.
    Native,
}

/// How to turn a file's numbers into metres and seconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Units {
    /// Metres per pixel, for trackpy's pixels (required for them).
    pub metres_per_pixel: Option<f64>,
    /// Frames per second: required for trackpy's frames; for native files, the frame rate to
    /// bin times to (default: the median step between successive times).
    pub fps: Option<f64>,
    /// The pixel (column, row) that is the origin of metres, for trackpy's pixels.
    pub origin_px: (f64, f64),
}

/// Most frames from a dataset's first frame to its last [-]: each track's MSD and velocities
/// are arrays over its span of frames, so the span, not the rows, sizes them (a million
/// frames: 4.6 hours at 60 fps; ~0.3 GB for one track's transforms).
pub const MAX_FRAME_SPAN: i64 = 1_000_000;

/// Largest distance of a position from the origin [m]: every square, sum and difference of the
/// statistics stays finite (and the cell lists' cells countable) within it.
pub const MAX_POSITION: f64 = 1e6;

impl Units {
    /// A top-down camera's units: `origin_px` if given, else the centre pixel of an image of
    /// `size` (width, height) pixels (pixels centred at whole coordinates), else pixel (0, 0).
    pub fn of_camera(
        metres_per_pixel: Option<f64>,
        fps: Option<f64>,
        origin_px: Option<(f64, f64)>,
        size: Option<(u32, u32)>,
    ) -> Units {
        let origin_px = match (origin_px, size) {
            (Some(p), _) => p,
            (None, Some((w, h))) => (0.5 * (w as f64 - 1.0), 0.5 * (h as f64 - 1.0)),
            (None, None) => (0.0, 0.0),
        };
        Units {
            metres_per_pixel,
            fps,
            origin_px,
        }
    }

    /// Checks the units (each named by its key: `metres_per_pixel`, `fps`, `origin_px`); a
    /// front end checks them before it reads the data.
    pub fn validate(&self) -> Result<()> {
        if let Some(fps) = self.fps {
            crate::error::check_range("fps", fps, 1e-9, 1e9)?;
        }
        if let Some(mpp) = self.metres_per_pixel {
            crate::error::check_range("metres_per_pixel", mpp, 1e-12, 1e3)?;
        }
        let (cx, cy) = self.origin_px;
        crate::error::check_range("origin_px", cx, -1e12, 1e12)?;
        crate::error::check_range("origin_px", cy, -1e12, 1e12)?;
        Ok(())
    }
}

/// Reads the tracks file at `path`.
pub fn read_tracks(path: &Path, units: &Units) -> Result<(Tracks, Format)> {
    let bytes = crate::error::read_limited(path, crate::error::MAX_TABLE_INPUT)?;
    parse_tracks(&bytes, &path.display().to_string(), units)
}

/// One row, in the file's own units.
struct Row {
    line: u64,
    particle: i64,
    /// Frame (trackpy) or time [s] (native).
    when: f64,
    x: f64,
    y: f64,
}

/// The columns a header names: the format they make and where each needed column is.
struct Columns {
    format: Format,
    /// `frame` (trackpy) or `t` (native).
    when_name: &'static str,
    /// `particle` (trackpy) or `id` (native).
    id_name: &'static str,
    when: usize,
    id: usize,
    x: usize,
    y: usize,
}

/// Parses a tracks CSV from `bytes`; `source` names it in messages.
pub fn parse_tracks(bytes: &[u8], source: &str, units: &Units) -> Result<(Tracks, Format)> {
    let bytes = bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes);
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(false)
        .trim(csv::Trim::All)
        .from_reader(bytes);
    let columns = header_columns(&mut reader, source)?;
    let format = columns.format;
    units.validate()?;
    if format == Format::Trackpy {
        require_trackpy_units(units, source)?;
    }
    let mut rows = read_rows(&mut reader, source, &columns)?;
    if rows.is_empty() {
        return Err(Error::invalid(
            source,
            "a header and no data rows",
            "one row per particle and frame after the header",
        ));
    }
    let (frame_interval, frame_of): (f64, Box<dyn Fn(f64) -> f64>) = match format {
        Format::Trackpy => {
            let fps = units.fps.unwrap_or(1.0);
            (1.0 / fps, Box::new(|f: f64| f))
        }
        Format::Native => {
            let dt = match units.fps {
                Some(fps) => 1.0 / fps,
                None => native_frame_interval(&rows, source)?,
            };
            (dt, Box::new(move |t: f64| (t / dt).round()))
        }
    };
    check_frame_span(&rows, source, &columns, frame_interval, &frame_of)?;
    rows.sort_by(|a, b| {
        (a.particle, a.when)
            .partial_cmp(&(b.particle, b.when))
            .expect("finite")
    });
    let tracks = tracks_of(&rows, source, &columns, units, &frame_of)?;
    Ok((
        Tracks {
            frame_interval,
            tracks,
        },
        format,
    ))
}

/// The header's columns: each named once, the format they name and its four columns.
fn header_columns(reader: &mut csv::Reader<&[u8]>, source: &str) -> Result<Columns> {
    let header = reader
        .byte_headers()
        .map_err(|e| csv_error(source, e))?
        .clone();
    let names: Vec<String> = header
        .iter()
        .map(|h| String::from_utf8_lossy(h).into_owned())
        .collect();
    for (i, name) in names.iter().enumerate() {
        if let Some(j) = names[..i].iter().position(|h| h == name) {
            return Err(Error::invalid(
                &format!("{source} line 1 (header), column {}", i + 1),
                format!("{name:?}"),
                &format!(
                    "a header naming each column once: {name:?} is column {} and {}",
                    j + 1,
                    i + 1
                ),
            ));
        }
    }
    let find = |name: &str| names.iter().position(|h| h == name);
    let format = if find("frame").is_some() || find("particle").is_some() {
        Format::Trackpy
    } else if find("t").is_some() || find("id").is_some() {
        Format::Native
    } else {
        return Err(Error::invalid(
            &format!("{source} line 1 (header)"),
            names.join(","),
            "a header naming frame, particle, x, y (trackpy) or t, id, x, y (leidenfrost run)",
        ));
    };
    let (when_name, id_name) = match format {
        Format::Trackpy => ("frame", "particle"),
        Format::Native => ("t", "id"),
    };
    let column = |name: &str| {
        find(name).ok_or_else(|| {
            Error::invalid(
                &format!("{source} line 1 (header)"),
                names.join(","),
                &format!(
                    "a header naming {when_name}, {id_name}, x and y; column {name} is missing"
                ),
            )
        })
    };
    Ok(Columns {
        format,
        when_name,
        id_name,
        when: column(when_name)?,
        id: column(id_name)?,
        x: column("x")?,
        y: column("y")?,
    })
}

/// trackpy's pixels and frames need the metres per pixel and the frame rate.
fn require_trackpy_units(units: &Units, source: &str) -> Result<()> {
    if units.metres_per_pixel.is_none() {
        return Err(Error::key(
            "metres_per_pixel",
            "(not given)",
            &format!(
                "a positive number of metres per pixel: {source}'s positions are trackpy's, \
                 in pixels"
            ),
        ));
    }
    if units.fps.is_none() {
        return Err(Error::key(
            "fps",
            "(not given)",
            &format!("a positive frame rate [1/s]: {source}'s frames are trackpy's, video frames"),
        ));
    }
    Ok(())
}

/// The data rows, each cell a finite number, ids whole, frames whole and times not negative.
fn read_rows(reader: &mut csv::Reader<&[u8]>, source: &str, columns: &Columns) -> Result<Vec<Row>> {
    let Columns {
        format,
        when_name,
        id_name,
        ..
    } = *columns;
    let mut rows: Vec<Row> = Vec::new();
    let mut record = csv::ByteRecord::new();
    loop {
        match reader.read_byte_record(&mut record) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => return Err(csv_error(source, e)),
        }
        let line = record.position().map_or(0, |p| p.line());
        let cell = |i: usize, name: &str| -> Result<f64> {
            let field = || format!("{source} line {line}, column {name}");
            let raw = record.get(i).unwrap_or_default();
            let text = std::str::from_utf8(raw)
                .map_err(|_| Error::invalid(&field(), "(not text)", "a number"))?;
            if text.is_empty() {
                return Err(Error::invalid(&field(), "(empty)", "a number"));
            }
            let v: f64 = text
                .parse()
                .map_err(|_| Error::invalid(&field(), format!("{text:?}"), "a number"))?;
            if !v.is_finite() {
                return Err(Error::invalid(&field(), text, "a finite number"));
            }
            Ok(v)
        };
        let whole = |v: f64, name: &str, what: &str| -> Result<i64> {
            if v.fract() != 0.0 || v.abs() > 9e15 {
                return Err(Error::invalid(
                    &format!("{source} line {line}, column {name}"),
                    v,
                    what,
                ));
            }
            Ok(v as i64)
        };
        let when = cell(columns.when, when_name)?;
        let particle = whole(
            cell(columns.id, id_name)?,
            id_name,
            "a whole-number particle id",
        )?;
        if format == Format::Trackpy {
            whole(when, "frame", "a whole frame number >= 0")?;
        }
        if when < 0.0 {
            return Err(Error::invalid(
                &format!("{source} line {line}, column {when_name}"),
                when,
                if format == Format::Trackpy {
                    "a whole frame number >= 0"
                } else {
                    "a time >= 0 [s]"
                },
            ));
        }
        rows.push(Row {
            line,
            particle,
            when,
            x: cell(columns.x, "x")?,
            y: cell(columns.y, "y")?,
        });
    }
    Ok(rows)
}

/// A native file's frame interval when none is given: the median step between successive
/// times [s], within 1e-9 s to 1e9 s.
fn native_frame_interval(rows: &[Row], source: &str) -> Result<f64> {
    let step = median_step(rows).ok_or_else(|| {
        Error::invalid(
            &format!("{source}: column t"),
            "a single time",
            "at least two distinct times (frames)",
        )
    })?;
    if !(1e-9..=1e9).contains(&step) {
        return Err(Error::invalid(
            &format!("{source}: column t"),
            format!("a median step of {step:e} s between successive times"),
            "successive times (frames) 1e-9 s to 1e9 s apart",
        ));
    }
    Ok(step)
}

/// The span of frames sizes the statistics' arrays: bounded before any is made.
fn check_frame_span(
    rows: &[Row],
    source: &str,
    columns: &Columns,
    frame_interval: f64,
    frame_of: &dyn Fn(f64) -> f64,
) -> Result<()> {
    let (format, when_name) = (columns.format, columns.when_name);
    let (first, last) = rows.iter().fold((&rows[0], &rows[0]), |(a, b), r| {
        (
            if r.when < a.when { r } else { a },
            if r.when > b.when { r } else { b },
        )
    });
    if format == Format::Native && frame_of(last.when) > 9e15 {
        return Err(Error::invalid(
            &format!("{source} line {}, column t", last.line),
            last.when,
            &format!("a time of at most 9e15 frames (of {frame_interval:e} s)"),
        ));
    }
    let span = frame_of(last.when) - frame_of(first.when);
    if span > MAX_FRAME_SPAN as f64 {
        return Err(Error::invalid(
            &format!("{source} line {}, column {when_name}", last.line),
            last.when,
            &format!(
                "frames at most {MAX_FRAME_SPAN} frames after the first ({} on line {}){}",
                first.when,
                first.line,
                if format == Format::Native {
                    format!(" at {frame_interval:e} s per frame")
                } else {
                    String::new()
                }
            ),
        ));
    }
    Ok(())
}

/// The tracks of `rows` sorted by particle and time, positions in metres (trackpy's pixels
/// about the origin pixel, y up), each particle at most once a frame.
fn tracks_of(
    rows: &[Row],
    source: &str,
    columns: &Columns,
    units: &Units,
    frame_of: &dyn Fn(f64) -> f64,
) -> Result<Vec<Track>> {
    let (format, when_name) = (columns.format, columns.when_name);
    let (scale, origin) = match format {
        Format::Trackpy => (units.metres_per_pixel.unwrap_or(1.0), units.origin_px),
        Format::Native => (1.0, (0.0, 0.0)),
    };
    let mut tracks: Vec<Track> = Vec::new();
    let mut last_line = 0;
    for r in rows {
        let f = frame_of(r.when) as i64;
        let (x, y) = match format {
            Format::Trackpy => ((r.x - origin.0) * scale, (origin.1 - r.y) * scale),
            Format::Native => (r.x, r.y),
        };
        for (v, raw, name) in [(x, r.x, "x"), (y, r.y, "y")] {
            if v.is_nan() || v.abs() > MAX_POSITION {
                return Err(Error::invalid(
                    &format!("{source} line {}, column {name}", r.line),
                    raw,
                    &format!(
                        "a position within {MAX_POSITION:e} m of the origin{}",
                        if format == Format::Trackpy {
                            " (pixels from the origin pixel times the metres per pixel)"
                        } else {
                            ""
                        }
                    ),
                ));
            }
        }
        match tracks.last_mut() {
            Some(t) if t.id == r.particle => {
                if t.frames.last() == Some(&f) {
                    return Err(Error::invalid(
                        &format!("{source} line {}, column {when_name}", r.line),
                        r.when,
                        &format!(
                            "one row per particle and frame: particle {} is already at frame {f} \
                             on line {last_line}",
                            r.particle
                        ),
                    ));
                }
                t.frames.push(f);
                t.x.push(x);
                t.y.push(y);
            }
            _ => tracks.push(Track {
                id: r.particle,
                frames: vec![f],
                x: vec![x],
                y: vec![y],
            }),
        }
        last_line = r.line;
    }
    Ok(tracks)
}

/// The median positive step between successive distinct times [s].
fn median_step(rows: &[Row]) -> Option<f64> {
    let mut times: Vec<f64> = rows.iter().map(|r| r.when).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    let mut steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    if steps.is_empty() {
        return None;
    }
    steps.sort_by(f64::total_cmp);
    Some(steps[steps.len() / 2])
}

fn csv_error(source: &str, e: csv::Error) -> Error {
    let field = match e.position() {
        Some(p) => format!("{source} line {}", p.line()),
        None => source.to_string(),
    };
    let message = match e.kind() {
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => format!("{len} fields where the header has {expected_len}"),
        _ => e.to_string(),
    };
    Error::invalid(&field, message, "CSV rows with one field per header column")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn units() -> Units {
        Units {
            metres_per_pixel: Some(1e-3),
            fps: Some(100.0),
            origin_px: (0.0, 0.0),
        }
    }

    #[test]
    fn trackpy_output_is_read_as_pandas_writes_it() {
        // pandas' to_csv: a leading unnamed index column; trackpy's column order.
        let text = ",y,x,mass,size,ecc,signal,raw_mass,ep,frame,particle\n\
                    0,10.0,20.0,1,1,0,1,1,0,0,7\n1,5.0,8.0,1,1,0,1,1,0,0,3\n\
                    2,11.0,22.0,1,1,0,1,1,0,1,7\n3,6.0,9.0,1,1,0,1,1,0,2,3\n";
        let (t, f) = parse_tracks(text.as_bytes(), "tp.csv", &units()).unwrap();
        assert_eq!(f, Format::Trackpy);
        assert_eq!(t.frame_interval, 0.01);
        assert_eq!(t.tracks.len(), 2);
        let p3 = &t.tracks[0];
        assert_eq!((p3.id, p3.frames.clone()), (3, vec![0, 2]), "gaps kept");
        assert!(
            (p3.x[0] - 8e-3).abs() < 1e-15 && (p3.y[0] + 5e-3).abs() < 1e-15,
            "y up"
        );
        // Extra and reordered columns, z ignored.
        let text = "particle,z,x,frame,y\n1,0.5,1,0,2\n1,0.5,2,1,2\n";
        let (t, _) = parse_tracks(text.as_bytes(), "b.csv", &units()).unwrap();
        assert_eq!(t.tracks[0].frames, vec![0, 1]);
    }

    #[test]
    fn native_tracks_bin_their_times_to_frames() {
        // Times sampled at the first world step at or after each 1/120 s frame.
        let text = "t,id,x,y,z,vx,vy,vz\n0,0,0,0,0,0,0,0\n0,1,1,1,0,0,0,0\n\
                    0.009,0,0.01,0,0,0,0,0\n0.009,1,1,1,0,0,0,0\n0.017,0,0.02,0,0,0,0,0\n";
        let (t, f) = parse_tracks(text.as_bytes(), "n.csv", &Units::default()).unwrap();
        assert_eq!(f, Format::Native);
        assert_eq!(t.tracks[0].frames, vec![0, 1, 2]);
        let given = Units {
            fps: Some(120.0),
            ..Units::default()
        };
        let (t, _) = parse_tracks(text.as_bytes(), "n.csv", &given).unwrap();
        assert!((t.frame_interval - 1.0 / 120.0).abs() < 1e-15);
        assert_eq!(t.tracks[0].frames, vec![0, 1, 2]);
    }

    #[test]
    fn bad_tracks_files_name_the_line_and_column() {
        let err = |text: &str| {
            parse_tracks(text.as_bytes(), "v.csv", &units())
                .unwrap_err()
                .to_string()
        };
        let cases: [(&str, &[&str]); 8] = [
            (
                "frame,particle,x\n0,0,1\n",
                &["line 1", "column y is missing"],
            ),
            (
                "frame,particle,x,y\n0,0,1,2\n1,0,abc,2\n",
                &["line 3, column x", "\"abc\""],
            ),
            (
                "frame,particle,x,y\n0,0,1,2\n-1,0,1,2\n",
                &["line 3, column frame", ">= 0"],
            ),
            (
                "frame,particle,x,y\n0,0,1,2\n1.5,0,1,2\n",
                &["line 3, column frame", "whole"],
            ),
            (
                "frame,particle,x,y\n0,0,1,2\n0,0,3,4\n",
                &["line 3, column frame", "line 2"],
            ),
            (
                "frame,particle,x,y\n0,0,1,2\n1,0,1\n",
                &["line 3", "3 fields"],
            ),
            ("frame,particle,x,y\n", &["no data rows"]),
            ("a,b\n1,2\n", &["line 1 (header)", "frame, particle"]),
        ];
        for (text, needles) in cases {
            let m = err(text);
            for n in needles {
                assert!(m.contains(n), "{text:?}: {m:?} lacks {n:?}");
            }
        }
        let no_scale = Units {
            metres_per_pixel: None,
            ..units()
        };
        let m = parse_tracks(b"frame,particle,x,y\n0,0,1,2\n", "v.csv", &no_scale)
            .unwrap_err()
            .to_string();
        assert!(m.contains("metres per pixel"), "{m}");
    }
}
