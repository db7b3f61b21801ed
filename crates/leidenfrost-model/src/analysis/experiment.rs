//! The experiments' analysis (Supplementary Text, "Experimental analysis"; Supp. Fig. 4).
//!
//! Load cells under the plate record when the sphere touches it. From the contact intervals:
//!
//! - [`flights`]: each flight between impact `i` (ending at `t_i^out`) and impact `i+1`
//!   (starting at `t_{i+1}^in`) lasts `dt = t_{i+1}^in - t_i^out`, peaks at
//!   `tbar = (t_{i+1}^in + t_i^out) / 2` and reaches the apex height `H_{i+1} = g dt^2 / 8`.
//! - [`trajectory`]: the height `y(t) = H_{i+1} - g (t - tbar)^2 / 2` in flight
//!   (Supplementary eq. 2) and `y = 0` in contact.
//! - [`RestitutionCurve`]: from a cold sequence of heights, `eps_i = sqrt(H_{i+1} / H_i)`,
//!   binned logarithmically in `H_i` and interpolated linearly in `log H`.
//! - [`energy_injection`]: from a hot sequence, `E_inj(H_i) = M g (H_{i+1} - eps(H_i)^2 H_i)`
//!   (Supplementary eq. 3), beside the cold loss `M g H_i (1 - eps(H_i)^2)`.
//! - [`intersection`]: the lowest drop height at which the (binned) injection falls below the
//!   loss: where a sphere dropped from higher settles.
//!
//! Logarithmic bins are anchored to decades: with `b` bins per decade, bin `k` holds the drop
//! heights `H` with `k <= b log10(H / 1 m) < k + 1`, so hot and cold data share the same bins.
//! Every bin reports the geometric mean of its heights and the arithmetic mean of its values.
//!
//! SI units everywhere: seconds, metres, kilograms, joules.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::grid::log_space;

/// Default number of logarithmic bins per decade of height (the command line's
/// `--bins-per-decade`).
pub const DEFAULT_BINS_PER_DECADE: f64 = 8.0;

/// One contact of the sphere with the plate, as the load cells record it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Start of the contact (the sphere touches the plate) [s].
    pub t_in: f64,
    /// End of the contact (the sphere leaves the plate) [s].
    pub t_out: f64,
}

/// Reads contact intervals from a CSV file (see [`parse_contacts`] for the format).
///
/// Errors name the file and the 1-based line (the header is line 1).
pub fn read_contacts(path: &Path) -> Result<Vec<Contact>> {
    let text = crate::error::read_text_limited(path, crate::error::MAX_TABLE_INPUT)?;
    parse_contacts(&text, &path.display().to_string())
}

/// Parses contact intervals from CSV text; `source` names the text in error messages (e.g. the
/// file name).
///
/// The first line is a header that must name the columns `t_in` and `t_out` [s] (in any order;
/// other columns are allowed and ignored). Every following row is one contact. Blank lines are
/// skipped. The rows must hold finite numbers with `t_out >= t_in`, be sorted by `t_in` and not
/// overlap (`t_in` of a row not before `t_out` of the previous row).
///
/// Every error names `source`, the 1-based line of the text (the header is line 1) and, where
/// it applies, the column and the offending value.
pub fn parse_contacts(text: &str, source: &str) -> Result<Vec<Contact>> {
    let empty = || {
        Error::invalid(
            source,
            "an empty file",
            "a header line naming the columns t_in and t_out, then one row per contact",
        )
    };
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim().is_empty() {
        return Err(empty());
    }
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| csv_error(text, source, e))?
        .clone();
    let header_line = line_of(text, header.position());
    let header_text = header.iter().collect::<Vec<_>>().join(",");
    let column = |name: &str| -> Result<usize> {
        let mut found = header.iter().enumerate().filter(|(_, h)| *h == name);
        let Some((index, _)) = found.next() else {
            return Err(Error::invalid(
                &format!("{source} line {header_line} (header)"),
                &header_text,
                &format!("a header naming the columns t_in and t_out; column {name} is missing"),
            ));
        };
        if found.next().is_some() {
            return Err(Error::invalid(
                &format!("{source} line {header_line} (header)"),
                &header_text,
                &format!(
                    "a header naming the columns t_in and t_out once each; column {name} is repeated"
                ),
            ));
        }
        Ok(index)
    };
    let i_in = column("t_in")?;
    let i_out = column("t_out")?;

    let mut contacts: Vec<Contact> = Vec::new();
    let mut previous_line = 0;
    let columns = header.len();
    // Lines counted as the records go (from the start of the file each time was quadratic).
    let mut lines = LineCounter::default();
    for record in reader.records() {
        let record = record.map_err(|e| csv_error(text, source, e))?;
        if record.iter().all(str::is_empty) {
            continue; // a line of blanks
        }
        let line = lines.line_of(text, record.position());
        // Extra fields are refused here; missing ones below, by column name.
        if record.len() > columns {
            return Err(Error::invalid(
                &format!("{source} line {line}"),
                format!("{} fields", record.len()),
                &format!("{columns} fields, as many as the header has"),
            ));
        }
        let value = |index: usize, name: &str| -> Result<f64> {
            let field = format!("{source} line {line}, column {name}");
            let Some(text) = record.get(index) else {
                return Err(Error::invalid(&field, "(missing)", "a number of seconds"));
            };
            if text.is_empty() {
                return Err(Error::invalid(&field, "(empty)", "a number of seconds"));
            }
            let x: f64 = text
                .parse()
                .map_err(|_| Error::invalid(&field, format!("{text:?}"), "a number of seconds"))?;
            if !(x.is_finite() && x.abs() <= MAX_CONTACT_TIME) {
                return Err(Error::invalid(
                    &field,
                    text,
                    &format!(
                        "a finite number of seconds in [-{MAX_CONTACT_TIME:e}, {MAX_CONTACT_TIME:e}]"
                    ),
                ));
            }
            Ok(x)
        };
        let contact = Contact {
            t_in: value(i_in, "t_in")?,
            t_out: value(i_out, "t_out")?,
        };
        if contact.t_out < contact.t_in {
            return Err(Error::invalid(
                &format!("{source} line {line}, column t_out"),
                contact.t_out,
                &format!(
                    "t_out >= t_in = {} s of the same line (a contact ends after it starts)",
                    contact.t_in
                ),
            ));
        }
        if let Some(prev) = contacts.last() {
            if contact.t_in < prev.t_in {
                return Err(Error::invalid(
                    &format!("{source} line {line}, column t_in"),
                    contact.t_in,
                    &format!(
                        "t_in >= t_in = {} s of line {previous_line} (rows must be sorted by t_in)",
                        prev.t_in
                    ),
                ));
            }
            if contact.t_in < prev.t_out {
                return Err(Error::invalid(
                    &format!("{source} line {line}, column t_in"),
                    contact.t_in,
                    &format!(
                        "t_in >= t_out = {} s of line {previous_line} (contacts must not overlap)",
                        prev.t_out
                    ),
                ));
            }
        }
        contacts.push(contact);
        previous_line = line;
    }
    if contacts.is_empty() {
        return Err(Error::invalid(
            source,
            "a header and no data rows",
            "at least one row of t_in, t_out after the header",
        ));
    }
    Ok(contacts)
}

/// Largest |t_in|, |t_out| of a contacts file [s] (about 30 years): beyond it heights
/// g dt^2 / 8 overflow nothing but mean nothing either.
pub const MAX_CONTACT_TIME: f64 = 1e9;

/// Lines of a text counted incrementally: each call counts only from the previous offset, so
/// numbering every record of a file is linear in its size. Offsets must not decrease.
#[derive(Default)]
struct LineCounter {
    offset: usize,
    line: usize,
}

impl LineCounter {
    fn line_of(&mut self, text: &str, position: Option<&csv::Position>) -> usize {
        let bytes = text.as_bytes();
        let mut at = position.map_or(0, |p| p.byte() as usize).min(bytes.len());
        while at < bytes.len() && bytes[at].is_ascii_whitespace() {
            at += 1;
        }
        if at < self.offset {
            return line_of(text, position);
        }
        self.line += bytes[self.offset..at]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        self.offset = at;
        1 + self.line
    }
}

/// The 1-based line of `text` on which the record at `position` starts.
///
/// The csv crate's own line count and byte offset may point at blank lines skipped before the
/// record, so this skips whitespace from the offset to the record's first character and counts
/// the line feeds before it.
fn line_of(text: &str, position: Option<&csv::Position>) -> usize {
    let bytes = text.as_bytes();
    let mut at = position.map_or(0, |p| p.byte() as usize).min(bytes.len());
    while at < bytes.len() && bytes[at].is_ascii_whitespace() {
        at += 1;
    }
    1 + bytes[..at].iter().filter(|&&b| b == b'\n').count()
}

/// Turns a CSV syntax error into an error naming the source and the line.
fn csv_error(text: &str, source: &str, e: csv::Error) -> Error {
    let field = match e.position() {
        Some(p) => format!("{source} line {}", line_of(text, Some(p))),
        None => source.to_string(),
    };
    Error::invalid(&field, e, "CSV text")
}

/// One flight between two contacts, reconstructed ballistically.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Flight {
    /// Index `i` of the contact the flight starts from (0-based); the flight ends at contact
    /// `i + 1`, so its apex height is the paper's `H_{i+1}`.
    pub index: usize,
    /// Take-off time, `t_i^out` [s].
    pub t_start: f64,
    /// Landing time, `t_{i+1}^in` [s].
    pub t_end: f64,
    /// Flight time, `dt = t_{i+1}^in - t_i^out` [s].
    pub duration: f64,
    /// Time of the apex, `tbar = (t_{i+1}^in + t_i^out) / 2` [s].
    pub apex_time: f64,
    /// Apex height of the flight, `H_{i+1} = g dt^2 / 8` [m].
    pub height: f64,
}

/// The flights between consecutive `contacts` under gravity `g` [m/s^2] (one fewer than the
/// contacts; none for fewer than two).
pub fn flights(contacts: &[Contact], g: f64) -> Vec<Flight> {
    contacts
        .windows(2)
        .enumerate()
        .map(|(index, pair)| {
            let (t_start, t_end) = (pair[0].t_out, pair[1].t_in);
            let duration = t_end - t_start;
            Flight {
                index,
                t_start,
                t_end,
                duration,
                apex_time: 0.5 * (t_start + t_end),
                height: g * duration * duration / 8.0,
            }
        })
        .collect()
}

/// The apex heights `H_1, H_2, ...` [m] of the flights between consecutive `contacts`, under
/// gravity `g` [m/s^2]: the sequence of heights [`RestitutionCurve::from_heights`] and
/// [`energy_injection`] take.
pub fn flight_heights(contacts: &[Contact], g: f64) -> Vec<f64> {
    flights(contacts, g).iter().map(|f| f.height).collect()
}

/// The sphere's height `(t [s], y [m])` sampled every `interval` [s] from the first contact's
/// `t_in` to the last contact's `t_out`: `y = H_{i+1} - g (t - tbar)^2 / 2` (Supplementary eq. 2)
/// in flight, under gravity `g` [m/s^2], and `y = 0` in contact.
///
/// Empty if there are no contacts or `interval` is not a positive finite number.
pub fn trajectory(contacts: &[Contact], g: f64, interval: f64) -> Vec<(f64, f64)> {
    let (Some(first), Some(last)) = (contacts.first(), contacts.last()) else {
        return Vec::new();
    };
    if !(interval.is_finite() && interval > 0.0) {
        return Vec::new();
    }
    let (t0, t1) = (first.t_in, last.t_out);
    // A relative tolerance keeps the last sample when the span is a whole number of intervals.
    let n = ((t1 - t0) / interval * (1.0 + 1e-12)).floor() as usize + 1;
    let flights = flights(contacts, g);
    let mut out = Vec::with_capacity(n);
    let mut j = 0; // current contact
    for k in 0..n {
        let t = (t0 + k as f64 * interval).min(t1);
        while j + 1 < contacts.len() && t >= contacts[j + 1].t_in {
            j += 1;
        }
        let y = if t <= contacts[j].t_out {
            0.0
        } else {
            let f = &flights[j];
            let s = t - f.apex_time;
            (f.height - 0.5 * g * s * s).max(0.0)
        };
        out.push((t, y));
    }
    out
}

/// One logarithmic bin of values keyed by height.
struct Bin {
    /// Sum of `ln H`.
    log_sum: f64,
    /// Sum of the values.
    value_sum: f64,
    /// Number of entries.
    count: usize,
}

/// Bins `(H [m], value)` points logarithmically in `H` (bins anchored to decades, `b` per
/// decade) and returns, for each non-empty bin in order of height, (geometric mean of `H`,
/// mean value, count). Points with non-positive or non-finite `H` or non-finite values are
/// skipped; nothing is returned for a non-positive or non-finite `bins_per_decade`.
fn log_bins(
    points: impl IntoIterator<Item = (f64, f64)>,
    bins_per_decade: f64,
) -> Vec<(f64, f64, usize)> {
    if !(bins_per_decade.is_finite() && bins_per_decade > 0.0) {
        return Vec::new();
    }
    let mut bins: std::collections::BTreeMap<i64, Bin> = std::collections::BTreeMap::new();
    for (h, v) in points {
        if !(h.is_finite() && h > 0.0 && v.is_finite()) {
            continue;
        }
        let key = (h.log10() * bins_per_decade).floor() as i64;
        let bin = bins.entry(key).or_insert(Bin {
            log_sum: 0.0,
            value_sum: 0.0,
            count: 0,
        });
        bin.log_sum += h.ln();
        bin.value_sum += v;
        bin.count += 1;
    }
    bins.values()
        .map(|b| {
            let n = b.count as f64;
            ((b.log_sum / n).exp(), b.value_sum / n, b.count)
        })
        .collect()
}

/// Interpolates `ys` over `xs` (sorted, increasing, non-empty) at `x`, linearly in `ln x`, with
/// constant extrapolation outside `[xs[0], xs[last]]`.
fn interpolate_log(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    if x.is_nan() || xs.is_empty() {
        return f64::NAN;
    }
    let last = xs.len() - 1;
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[last] {
        return ys[last];
    }
    // First index with xs[k] > x; 1 <= k <= last.
    let k = xs.partition_point(|&xk| xk <= x);
    let (x0, x1) = (xs[k - 1].ln(), xs[k].ln());
    let s = (x.ln() - x0) / (x1 - x0);
    ys[k - 1] + s * (ys[k] - ys[k - 1])
}

/// The coefficient of restitution as a function of drop height, `eps(H)`, measured on a cold
/// plate (Supp. Fig. 4): `eps_i = sqrt(H_{i+1} / H_i)` binned logarithmically in `H_i`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RestitutionCurve {
    /// Geometric mean of the drop heights `H_i` in each non-empty bin, increasing [m].
    pub heights: Vec<f64>,
    /// Mean coefficient of restitution `eps_i = sqrt(H_{i+1} / H_i)` in each bin
    /// [dimensionless].
    pub eps: Vec<f64>,
    /// Number of bounces (pairs `(H_i, H_{i+1})`) in each bin.
    pub counts: Vec<usize>,
}

impl RestitutionCurve {
    /// The curve from one sequence of consecutive apex heights `H_1, H_2, ...` [m] (e.g.
    /// [`flight_heights`]), with `bins_per_decade` logarithmic bins per decade of height.
    ///
    /// Errors for fewer than two heights, a non-positive or non-finite height, or a
    /// non-positive or non-finite `bins_per_decade`.
    pub fn from_heights(heights: &[f64], bins_per_decade: f64) -> Result<Self> {
        Self::from_sequences(&[heights], bins_per_decade)
    }

    /// The curve from several sequences of consecutive apex heights [m] (e.g. several cold
    /// drops); pairs are formed within each sequence only.
    ///
    /// Errors as [`RestitutionCurve::from_heights`], for fewer than two heights in all.
    pub fn from_sequences(sequences: &[&[f64]], bins_per_decade: f64) -> Result<Self> {
        let pairs: Vec<(f64, f64)> = sequences
            .iter()
            .flat_map(|s| s.windows(2).map(|w| (w[0], w[1])))
            .collect();
        Self::from_pairs(&pairs, bins_per_decade)
    }

    /// The curve from pairs `(H_i, H_{i+1})` of a drop height and the next apex height [m].
    ///
    /// Errors for no pairs, a non-positive or non-finite height, or a non-positive or
    /// non-finite `bins_per_decade`.
    pub fn from_pairs(pairs: &[(f64, f64)], bins_per_decade: f64) -> Result<Self> {
        if !(bins_per_decade.is_finite() && bins_per_decade > 0.0) {
            return Err(Error::invalid(
                "bins per decade",
                bins_per_decade,
                "a positive finite number",
            ));
        }
        if pairs.is_empty() {
            return Err(Error::invalid(
                "restitution heights",
                "no pair of consecutive heights",
                "at least two consecutive apex heights (one bounce)",
            ));
        }
        for (i, &(h0, h1)) in pairs.iter().enumerate() {
            for (h, which) in [(h0, "drop height"), (h1, "next height")] {
                if !(h.is_finite() && h > 0.0) {
                    return Err(Error::invalid(
                        &format!("restitution {which} of bounce {}", i + 1),
                        h,
                        "a positive finite height in metres",
                    ));
                }
            }
        }
        let bins = log_bins(
            pairs.iter().map(|&(h0, h1)| (h0, (h1 / h0).sqrt())),
            bins_per_decade,
        );
        Ok(RestitutionCurve {
            heights: bins.iter().map(|b| b.0).collect(),
            eps: bins.iter().map(|b| b.1).collect(),
            counts: bins.iter().map(|b| b.2).collect(),
        })
    }

    /// The coefficient of restitution at drop height `h` [m]: linear in `log h` between the
    /// binned points, constant outside their range (also for `h <= 0`); NaN for NaN `h`.
    pub fn eps(&self, h: f64) -> f64 {
        interpolate_log(&self.heights, &self.eps, h)
    }

    /// The energy a cold bounce from drop height `h` [m] loses, `M g h (1 - eps(h)^2)` [J], for
    /// a sphere of mass `mass` [kg] under gravity `g` [m/s^2].
    pub fn energy_loss(&self, h: f64, mass: f64, g: f64) -> f64 {
        let e = self.eps(h);
        mass * g * h * (1.0 - e * e)
    }

    /// The loss curve of Fig. 2c: (H [m], [`RestitutionCurve::energy_loss`] [J]) at `points`
    /// heights log-spaced from `from` to `to` [m] (a single point if `to <= from`).
    pub fn loss_curve(
        &self,
        from: f64,
        to: f64,
        points: usize,
        mass: f64,
        g: f64,
    ) -> Result<Vec<(f64, f64)>> {
        Ok(log_space(from, to.max(from * 1.01), points)?
            .into_iter()
            .map(|h| (h, self.energy_loss(h, mass, g)))
            .collect())
    }
}

/// One bounce of a hot sequence and the energy it gained (Supplementary eq. 3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct InjectionPoint {
    /// Drop height of the bounce, `H_i` [m].
    pub drop_height: f64,
    /// Apex height after the bounce, `H_{i+1}` [m].
    pub next_height: f64,
    /// Energy injected by the hot plate, `M g (H_{i+1} - eps(H_i)^2 H_i)` [J].
    pub energy_injection: f64,
    /// Energy a cold bounce from the same height loses, `M g H_i (1 - eps(H_i)^2)` [J].
    pub energy_loss: f64,
}

/// The energy injected in each bounce of a hot sequence of consecutive apex heights
/// `hot_heights` [m] (Supplementary eq. 3), with the cold restitution `curve`, mass `mass` [kg]
/// and gravity `g` [m/s^2]. One point per consecutive pair (none for fewer than two heights).
pub fn energy_injection(
    hot_heights: &[f64],
    curve: &RestitutionCurve,
    mass: f64,
    g: f64,
) -> Vec<InjectionPoint> {
    let pairs: Vec<(f64, f64)> = hot_heights.windows(2).map(|w| (w[0], w[1])).collect();
    energy_injection_pairs(&pairs, curve, mass, g)
}

/// As [`energy_injection`], from pairs `(H_i, H_{i+1})` [m] (e.g. gathered from several hot
/// sequences).
pub fn energy_injection_pairs(
    pairs: &[(f64, f64)],
    curve: &RestitutionCurve,
    mass: f64,
    g: f64,
) -> Vec<InjectionPoint> {
    pairs
        .iter()
        .map(|&(h0, h1)| {
            let e = curve.eps(h0);
            InjectionPoint {
                drop_height: h0,
                next_height: h1,
                energy_injection: mass * g * (h1 - e * e * h0),
                energy_loss: mass * g * h0 * (1.0 - e * e),
            }
        })
        .collect()
}

/// The injected energy binned logarithmically in drop height, `bins_per_decade` bins per
/// decade (the same bins as [`RestitutionCurve`]): (geometric mean drop height [m], mean
/// injected energy [J]) for each non-empty bin, by increasing height.
///
/// Points with a non-positive or non-finite drop height or a non-finite energy are skipped;
/// empty for a non-positive or non-finite `bins_per_decade`.
pub fn binned_injection(points: &[InjectionPoint], bins_per_decade: f64) -> Vec<(f64, f64)> {
    log_bins(
        points.iter().map(|p| (p.drop_height, p.energy_injection)),
        bins_per_decade,
    )
    .into_iter()
    .map(|(h, e, _)| (h, e))
    .collect()
}

/// The lowest drop height [m] at which the injected energy falls below the cold loss: the
/// points are binned with [`binned_injection`], and in order of height the first pair of
/// consecutive bins at which `E_inj(H) - M g H (1 - eps(H)^2)` changes from positive to
/// non-positive is interpolated linearly in `H` to its zero. `mass` [kg], `g` [m/s^2].
///
/// `None` if there is no such change (e.g. injection exceeds loss everywhere, or never does).
pub fn intersection(
    points: &[InjectionPoint],
    curve: &RestitutionCurve,
    mass: f64,
    g: f64,
    bins_per_decade: f64,
) -> Option<f64> {
    let binned = binned_injection(points, bins_per_decade);
    let diff: Vec<(f64, f64)> = binned
        .iter()
        .map(|&(h, e)| (h, e - curve.energy_loss(h, mass, g)))
        .collect();
    diff.windows(2).find_map(|w| {
        let ((h0, d0), (h1, d1)) = (w[0], w[1]);
        (d0 > 0.0 && d1 <= 0.0).then(|| h0 + (h1 - h0) * d0 / (d0 - d1))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = crate::material::STANDARD_GRAVITY;
    const DEFAULT_MASS: f64 = 1.75e-3;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    /// Contacts of a ballistic bouncer: each take-off at speed `speeds[i]`, contacts of
    /// `contact` s.
    fn ballistic(speeds: &[f64], contact: f64, g: f64) -> Vec<Contact> {
        let mut t = 0.1;
        let mut out = vec![Contact {
            t_in: t,
            t_out: t + contact,
        }];
        for &v in speeds {
            t = out.last().unwrap().t_out + 2.0 * v / g;
            out.push(Contact {
                t_in: t,
                t_out: t + contact,
            });
        }
        out
    }

    #[test]
    fn eq2_recovers_a_ballistic_parabola() {
        let g = G;
        let speeds = [0.9, 0.7, 0.5];
        let contact = 5e-3;
        let contacts = ballistic(&speeds, contact, g);
        let fl = flights(&contacts, g);
        assert_eq!(fl.len(), speeds.len());
        for (f, &v) in fl.iter().zip(&speeds) {
            let h = v * v / (2.0 * g);
            assert!(rel(f.height, h) < 1e-12, "{} vs {h}", f.height);
            assert!(rel(f.duration, 2.0 * v / g) < 1e-12);
            assert!(rel(f.apex_time, f.t_start + v / g) < 1e-12);
        }
        let dt = 1e-4;
        let samples = trajectory(&contacts, g, dt);
        let span = contacts.last().unwrap().t_out - contacts[0].t_in;
        assert_eq!(samples.len(), (span / dt).floor() as usize + 1);
        let mut in_flight = 0;
        let mut in_contact = 0;
        for &(t, y) in &samples {
            // The parabola of the flight holding t, launched at speed v from the take-off.
            let expected = contacts
                .windows(2)
                .zip(&speeds)
                .find(|(w, _)| t > w[0].t_out && t < w[1].t_in)
                .map(|(w, &v)| {
                    let s = t - w[0].t_out;
                    v * s - 0.5 * g * s * s
                });
            match expected {
                Some(y_exp) => {
                    in_flight += 1;
                    assert!((y - y_exp).abs() < 1e-12, "t = {t}: {y} vs {y_exp}");
                }
                None => {
                    in_contact += 1;
                    assert_eq!(y, 0.0, "t = {t} is in contact");
                }
            }
        }
        assert!(in_flight > 1000 && in_contact > 100);
        // The apex of the first flight is reached.
        let ymax = samples.iter().map(|s| s.1).fold(0.0, f64::max);
        assert!(rel(ymax, speeds[0].powi(2) / (2.0 * g)) < 1e-3);
        assert!(trajectory(&contacts, g, 0.0).is_empty());
        assert!(trajectory(&[], g, dt).is_empty());
    }

    fn geometric(h0: f64, ratio: f64, n: usize) -> Vec<f64> {
        std::iter::successors(Some(h0), |h| Some(h * ratio))
            .take(n)
            .collect()
    }

    #[test]
    fn constant_restitution_is_recovered_everywhere() {
        let heights = geometric(0.06, 0.8f64.powi(2), 31); // 30 bounces from 6 cm
        let curve = RestitutionCurve::from_heights(&heights, 10.0).unwrap();
        assert!(curve.heights.len() > 5);
        assert_eq!(curve.counts.iter().sum::<usize>(), 30);
        assert!(curve.heights.windows(2).all(|w| w[0] < w[1]));
        for &e in &curve.eps {
            assert!((e - 0.8).abs() < 1e-12);
        }
        let lo = heights[29];
        let hi = heights[0];
        for h in geometric(lo, 1.1, 100).into_iter().take_while(|&h| h <= hi) {
            assert!(
                (curve.eps(h) - 0.8).abs() < 1e-12,
                "eps({h}) = {}",
                curve.eps(h)
            );
        }
        for h in [1e-9, lo * 0.5, hi * 2.0, 10.0, 0.0, -1.0] {
            assert!(
                (curve.eps(h) - 0.8).abs() < 1e-12,
                "eps({h}) = {}",
                curve.eps(h)
            );
        }
        // Several sequences pool their bounces.
        let two = RestitutionCurve::from_sequences(&[&heights, &heights[..10]], 10.0).unwrap();
        assert_eq!(two.counts.iter().sum::<usize>(), 39);
    }

    /// A cold curve with `eps = a + b ln H`, one bounce per bin at the bins' centres, so the
    /// interpolation linear in `ln H` is exact between the binned points.
    fn log_linear_curve(a: f64, b: f64) -> RestitutionCurve {
        let pairs: Vec<(f64, f64)> = (-40..=0)
            .map(|k| {
                let h = 10f64.powf((k as f64 + 0.5) / 10.0);
                let e = a + b * h.ln();
                (h, e * e * h)
            })
            .collect();
        RestitutionCurve::from_pairs(&pairs, 10.0).unwrap()
    }

    #[test]
    fn restitution_interpolates_linearly_in_log_h() {
        let (a, b) = (0.9, 0.02);
        let curve = log_linear_curve(a, b);
        assert_eq!(curve.heights.len(), 41);
        assert!(curve.counts.iter().all(|&c| c == 1));
        for h in geometric(2e-4, 1.07, 200).into_iter().filter(|&h| h < 0.89) {
            let expected = a + b * h.ln();
            assert!((curve.eps(h) - expected).abs() < 1e-12, "eps({h})");
        }
        // Constant outside.
        assert_eq!(curve.eps(1e-6), curve.eps[0]);
        assert_eq!(curve.eps(5.0), *curve.eps.last().unwrap());
        // Geometric mean within a bin.
        let c = RestitutionCurve::from_pairs(&[(0.011, 0.005), (0.0125, 0.006)], 10.0).unwrap();
        assert_eq!(c.counts, vec![2]);
        assert!(rel(c.heights[0], (0.011f64 * 0.0125).sqrt()) < 1e-14);
        let mean = 0.5 * ((0.005f64 / 0.011).sqrt() + (0.006f64 / 0.0125).sqrt());
        assert!((c.eps[0] - mean).abs() < 1e-14);
    }

    #[test]
    fn restitution_rejects_bad_input() {
        assert!(RestitutionCurve::from_heights(&[], 10.0).is_err());
        assert!(RestitutionCurve::from_heights(&[0.05], 10.0).is_err());
        assert!(RestitutionCurve::from_pairs(&[], 10.0).is_err());
        let e = RestitutionCurve::from_heights(&[0.05, 0.03, 0.0], 10.0).unwrap_err();
        assert!(e.to_string().contains("bounce 2"), "{e}");
        assert!(RestitutionCurve::from_heights(&[0.05, -0.03], 10.0).is_err());
        assert!(RestitutionCurve::from_heights(&[0.05, f64::NAN], 10.0).is_err());
        assert!(RestitutionCurve::from_heights(&[0.05, 0.03], 0.0).is_err());
    }

    /// A hot sequence with injection `energy(H)` per bounce: `H' = eps(H)^2 H + E(H) / (M g)`.
    fn hot_sequence(
        h0: f64,
        n: usize,
        curve: &RestitutionCurve,
        energy: impl Fn(f64) -> f64,
    ) -> Vec<f64> {
        std::iter::successors(Some(h0), |&h| {
            let e = curve.eps(h);
            Some(e * e * h + energy(h) / (DEFAULT_MASS * G))
        })
        .take(n)
        .collect()
    }

    #[test]
    fn energy_injection_is_recovered() {
        let curve = log_linear_curve(0.9, 0.02);
        let energy = |h: f64| 2e-6 * (1.0 + 0.5 * (100.0 * h).sin());
        let hot = hot_sequence(0.06, 40, &curve, energy);
        let points = energy_injection(&hot, &curve, DEFAULT_MASS, G);
        assert_eq!(points.len(), 39);
        for (p, w) in points.iter().zip(hot.windows(2)) {
            let scale = DEFAULT_MASS * G * p.drop_height;
            assert!((p.energy_injection - energy(p.drop_height)).abs() < 1e-12 * scale);
            let e = curve.eps(w[0]);
            let loss = DEFAULT_MASS * G * w[0] * (1.0 - e * e);
            assert!((p.energy_loss - loss).abs() < 1e-15 * scale);
            assert_eq!((p.drop_height, p.next_height), (w[0], w[1]));
        }
        // Sanity: the injection is not simply the height gain.
        assert!(points.iter().any(|p| p.next_height < p.drop_height));
    }

    #[test]
    fn intersection_finds_the_known_crossing() {
        // Constant eps = 0.8 and constant injection E: loss M g H (1 - 0.64) equals E at
        // H* = E / (0.36 M g), the fixed point the hot sequences approach from both sides.
        let cold = geometric(0.2, 0.64, 40);
        let curve = RestitutionCurve::from_heights(&cold, 10.0).unwrap();
        let e = 5e-5;
        let h_star = e / (0.36 * DEFAULT_MASS * G);
        let mut points = Vec::new();
        for h0 in [0.1, 0.001, 0.002] {
            let hot = hot_sequence(h0, 12, &curve, |_| e);
            points.extend(energy_injection(&hot, &curve, DEFAULT_MASS, G));
        }
        let binned = binned_injection(&points, 10.0);
        assert!(binned.iter().any(|b| b.0 < h_star) && binned.iter().any(|b| b.0 > h_star));
        assert!(binned.iter().all(|b| rel(b.1, e) < 1e-9));
        let h = intersection(&points, &curve, DEFAULT_MASS, G, 10.0).unwrap();
        assert!(rel(h, h_star) < 1e-9, "{h} vs {h_star}");

        // A nonlinear case: injection E(H) = 2 k H - c H^2 above the loss k H below
        // H* = k / c = 2 cm, below it above; the interpolation between bins is approximate.
        let k = 0.36 * DEFAULT_MASS * G;
        let c = k / 0.02;
        let points: Vec<InjectionPoint> = geometric(1e-3, 1.05, 100)
            .into_iter()
            .map(|h| InjectionPoint {
                drop_height: h,
                next_height: f64::NAN,
                energy_injection: 2.0 * k * h - c * h * h,
                energy_loss: k * h,
            })
            .collect();
        let h = intersection(&points, &curve, DEFAULT_MASS, G, 10.0).unwrap();
        assert!(rel(h, 0.02) < 0.05, "{h}");

        // No crossing: injection above the loss everywhere, or below it everywhere.
        let above: Vec<_> = points
            .iter()
            .map(|p| InjectionPoint {
                energy_injection: 2.0 * p.energy_loss,
                ..*p
            })
            .collect();
        assert_eq!(intersection(&above, &curve, DEFAULT_MASS, G, 10.0), None);
        let below: Vec<_> = points
            .iter()
            .map(|p| InjectionPoint {
                energy_injection: 0.5 * p.energy_loss,
                ..*p
            })
            .collect();
        assert_eq!(intersection(&below, &curve, DEFAULT_MASS, G, 10.0), None);
        assert_eq!(intersection(&[], &curve, DEFAULT_MASS, G, 10.0), None);
    }

    fn parse_err(text: &str) -> String {
        match parse_contacts(text, "contacts.csv") {
            Ok(c) => panic!("accepted {text:?}: {c:?}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn contacts_parse_with_extra_columns_in_any_order() {
        let text = "\u{feff}force, t_out ,t_in\n1.0, 0.02, 0.01\n\n2.0,0.30,0.25\n";
        let c = parse_contacts(text, "x.csv").unwrap();
        assert_eq!(
            c,
            vec![
                Contact {
                    t_in: 0.01,
                    t_out: 0.02
                },
                Contact {
                    t_in: 0.25,
                    t_out: 0.30
                }
            ]
        );
        // Touching intervals and zero-length contacts are allowed.
        let c = parse_contacts("t_in,t_out\n0,1\n1,1\n1,2\n", "x.csv").unwrap();
        assert_eq!(c.len(), 3);
    }

    #[test]
    fn bad_contact_files_name_the_line() {
        let cases: [(&str, &[&str]); 11] = [
            ("", &["contacts.csv", "empty"]),
            ("  \n\n", &["empty"]),
            ("t_in,t_out\n", &["no data rows"]),
            ("t_in,force\n0,1\n", &["line 1", "column t_out is missing"]),
            ("time,t_out\n0,1\n", &["line 1", "column t_in is missing"]),
            (
                "t_in,t_out\n0,0.01\n0.1,abc\n",
                &["line 3, column t_out", "\"abc\""],
            ),
            ("t_in,t_out\n0,0.01\n,0.2\n", &["line 3, column t_in"]),
            (
                "t_in,t_out\n0,0.01\n0.2,0.1\n",
                &["line 3, column t_out", "t_out >= t_in"],
            ),
            (
                "t_in,t_out\n0,0.01\n0.5,0.51\n0.2,0.21\n",
                &["line 4, column t_in", "sorted", "line 3"],
            ),
            (
                "t_in,t_out\n0,0.01\n0.2,0.3\n0.25,0.31\n",
                &["line 4, column t_in", "overlap", "line 3"],
            ),
            (
                "t_in,t_out\n0,0.01\n0.2,NaN\n",
                &["line 3, column t_out", "NaN", "finite"],
            ),
        ];
        for (text, needles) in cases {
            let msg = parse_err(text);
            for needle in needles {
                assert!(msg.contains(needle), "{text:?}: {msg:?} lacks {needle:?}");
            }
        }
        let msg = parse_err("t_in,t_out\n0,0.01\n0.2,inf\n");
        assert!(msg.contains("line 3") && msg.contains("finite"), "{msg}");
        let msg = parse_err("t_in,t_out\n0,0.01\n0.2\n");
        assert!(
            msg.contains("line 3, column t_out") && msg.contains("missing"),
            "{msg}"
        );
        // Blank lines count in the line numbers, with either line ending and a BOM.
        let msg = parse_err("t_in,t_out\n\n0,0.01\n\n0.2,x\n");
        assert!(msg.contains("line 5, column t_out"), "{msg}");
        let msg = parse_err("\u{feff}t_in,t_out\r\n\r\n0,0.01\r\n \r\n\r\n0.2,x\r\n");
        assert!(msg.contains("line 6, column t_out"), "{msg}");
        let msg = parse_err("\n\nt_in,t_out\n0,0.01\n0.2,x\n");
        assert!(msg.contains("line 5, column t_out"), "{msg}");
        let msg = parse_err("\n\nt_in,force\n0,0.01\n");
        assert!(msg.contains("line 3 (header)"), "{msg}");
        let msg = parse_err("t_in,t_out,t_in\n0,1,2\n");
        assert!(msg.contains("repeated"), "{msg}");
    }

    #[test]
    fn read_contacts_names_a_missing_file() {
        let path = Path::new("/nonexistent/leidenfrost/contacts.csv");
        let msg = read_contacts(path).unwrap_err().to_string();
        assert!(
            msg.contains("/nonexistent/leidenfrost/contacts.csv"),
            "{msg}"
        );
        let dir = std::env::temp_dir().join(format!("leidenfrost-exp-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("contacts.csv");
        std::fs::write(&file, "t_in,t_out\n0,0.01\n0.2,0.1\n").unwrap();
        let msg = read_contacts(&file).unwrap_err().to_string();
        assert!(msg.contains("contacts.csv line 3"), "{msg}");
        std::fs::write(&file, "t_in,t_out\n0,0.01\n0.2,0.21\n").unwrap();
        assert_eq!(read_contacts(&file).unwrap().len(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn results_serialize_to_json() {
        let contacts = ballistic(&[0.5], 5e-3, G);
        let f = flights(&contacts, G);
        let json = serde_json::to_string(&f).unwrap();
        assert!(json.contains("\"height\""), "{json}");
        let curve = RestitutionCurve::from_heights(&[0.05, 0.03, 0.02], 10.0).unwrap();
        let json = serde_json::to_string(&curve).unwrap();
        assert!(json.contains("\"counts\""), "{json}");
    }
}
