//! The load cells' contact files: reading and checking `t_in,t_out` rows, errors by line.

use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::error::{Error, Result};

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
/// it applies, the column and the offending value. The checks of a row come in the order of the
/// rules above, each with its own message.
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
    let i_in = header_column(&header, "t_in", source, header_line)?;
    let i_out = header_column(&header, "t_out", source, header_line)?;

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
        let field = |name: &str| format!("{source} line {line}, column {name}");
        let contact = Contact {
            t_in: seconds(record.get(i_in), &field("t_in"))?,
            t_out: seconds(record.get(i_out), &field("t_out"))?,
        };
        if contact.t_out < contact.t_in {
            return Err(Error::invalid(
                &field("t_out"),
                contact.t_out,
                &format!(
                    "t_out >= t_in = {} s of the same line (a contact ends after it starts)",
                    contact.t_in
                ),
            ));
        }
        if let Some(prev) = contacts.last() {
            check_follows(&contact, prev, &field("t_in"), previous_line)?;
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

/// The index of the header's column `name`, which must be there once (the header is on
/// `header_line` of `source`).
fn header_column(
    header: &csv::StringRecord,
    name: &str,
    source: &str,
    header_line: usize,
) -> Result<usize> {
    let header_text = header.iter().collect::<Vec<_>>().join(",");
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
}

/// A cell's time [s]: present, a number, finite and within ±[`MAX_CONTACT_TIME`]; `field` names
/// the cell in messages.
fn seconds(cell: Option<&str>, field: &str) -> Result<f64> {
    let Some(text) = cell else {
        return Err(Error::invalid(field, "(missing)", "a number of seconds"));
    };
    if text.is_empty() {
        return Err(Error::invalid(field, "(empty)", "a number of seconds"));
    }
    let x: f64 = text
        .parse()
        .map_err(|_| Error::invalid(field, format!("{text:?}"), "a number of seconds"))?;
    if !(x.is_finite() && x.abs() <= MAX_CONTACT_TIME) {
        return Err(Error::invalid(
            field,
            text,
            &format!("a finite number of seconds in [-{MAX_CONTACT_TIME:e}, {MAX_CONTACT_TIME:e}]"),
        ));
    }
    Ok(x)
}

/// A contact starts after the previous one (on `previous_line`) started and ended; `field`
/// names its t_in cell in messages.
fn check_follows(
    contact: &Contact,
    prev: &Contact,
    field: &str,
    previous_line: usize,
) -> Result<()> {
    if contact.t_in < prev.t_in {
        return Err(Error::invalid(
            field,
            contact.t_in,
            &format!(
                "t_in >= t_in = {} s of line {previous_line} (rows must be sorted by t_in)",
                prev.t_in
            ),
        ));
    }
    if contact.t_in < prev.t_out {
        return Err(Error::invalid(
            field,
            contact.t_in,
            &format!(
                "t_in >= t_out = {} s of line {previous_line} (contacts must not overlap)",
                prev.t_out
            ),
        ));
    }
    Ok(())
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
