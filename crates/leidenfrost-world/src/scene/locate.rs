//! Where a key is written: the line and key path of every scene message.

use super::SCHEMA;
use leidenfrost_model::error::{Error, Result};
use std::ops::Range;
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// Finds the line of a key path in the scene's text and builds the messages' field names.
pub(super) struct Locator<'a> {
    source: &'a str,
    text: &'a str,
    /// The parsed document with spans; `None` when the text did not parse (or there is none).
    tree: Option<DeTable<'a>>,
}

/// One segment of a key path: a key and an optional array index (`spheres[2]`).
fn segment(seg: &str) -> (&str, Option<usize>) {
    if let Some(open) = seg.find('[')
        && let Some(index) = seg[open + 1..]
            .strip_suffix(']')
            .and_then(|i| i.parse().ok())
    {
        return (&seg[..open], Some(index));
    }
    (seg, None)
}

impl<'a> Locator<'a> {
    pub(super) fn new(source: &'a str, text: &'a str, tree: Option<DeTable<'a>>) -> Self {
        Locator { source, text, tree }
    }

    /// 1-based line of byte `offset`.
    fn line(&self, offset: usize) -> usize {
        let end = offset.min(self.text.len());
        self.text.as_bytes()[..end]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1
    }

    /// Where `path` (`plate.radius`, `spheres[2].position`, `output.trace_spheres[1]`) is
    /// written: the offset of its key (an array element's own offset), and whether the whole
    /// path was found (if not, the offset of its deepest written ancestor).
    fn find(&self, path: &str) -> Option<(usize, bool)> {
        let tree = self.tree.as_ref()?;
        let mut table = tree;
        let mut best = None;
        let segs: Vec<&str> = path.split('.').collect();
        for (n, seg) in segs.iter().enumerate() {
            let (name, index) = segment(seg);
            let Some((key, mut value)) = table.get_key_value(name) else {
                return best.map(|b| (b, false));
            };
            best = Some(key.span().start);
            if let Some(i) = index {
                let Some(element) = value.get_ref().as_array().and_then(|a| a.get(i)) else {
                    return best.map(|b| (b, false));
                };
                best = Some(element_start(self.text, name, i, element));
                value = element;
            }
            if n + 1 == segs.len() {
                return best.map(|b| (b, true));
            }
            let Some(t) = value.get_ref().as_table() else {
                return best.map(|b| (b, false));
            };
            table = t;
        }
        best.map(|b| (b, true))
    }

    /// The field name for messages: `source line L: path`; a key left out is named at its
    /// deepest written table (or line 1) with "(not given)".
    pub(super) fn field(&self, path: &str) -> String {
        if self.tree.is_none() {
            return format!("{}: {path}", self.source);
        }
        match self.find(path) {
            Some((offset, true)) => format!("{} line {}: {path}", self.source, self.line(offset)),
            Some((offset, false)) => format!(
                "{} line {}: {path} (not given)",
                self.source,
                self.line(offset)
            ),
            None => format!("{} line 1: {path} (not given)", self.source),
        }
    }

    /// The array written at `path`, if any, has `len` elements; else an error naming `path`.
    pub(super) fn array_len(&self, path: &str, len: usize) -> Result<()> {
        let Some(tree) = self.tree.as_ref() else {
            return Ok(());
        };
        let mut value: Option<&Spanned<DeValue>> = None;
        let mut table = tree;
        for seg in path.split('.') {
            let (name, index) = segment(seg);
            let Some(v) = table.get(name) else {
                return Ok(());
            };
            let v = match index {
                Some(i) => match v.get_ref().as_array().and_then(|a| a.get(i)) {
                    Some(e) => e,
                    None => return Ok(()),
                },
                None => v,
            };
            value = Some(v);
            if let Some(t) = v.get_ref().as_table() {
                table = t;
            }
        }
        match value.and_then(|v| v.get_ref().as_array()) {
            Some(a) if a.len() != len => Err(Error::invalid(
                &self.field(path),
                format!("an array of {}", a.len()),
                &format!("an array of exactly {len} numbers"),
            )),
            _ => Ok(()),
        }
    }

    /// `value` in [lo, hi], else an error naming `path` and its line.
    pub(super) fn range(&self, path: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
        if value.is_finite() && value >= lo && value <= hi {
            Ok(())
        } else {
            Err(Error::invalid(
                &self.field(path),
                value,
                &format!("[{lo:e}, {hi:e}]"),
            ))
        }
    }

    /// `value` in [lo, hi] (a count), else an error naming `path` and its line.
    pub(super) fn count(&self, path: &str, value: u64, lo: u64, hi: u64) -> Result<()> {
        leidenfrost_model::error::check_count(path, value, lo, hi)
            .map_err(|e| self.locate(e, |f| f.to_string()))
    }

    /// Places the error of a library check of a parameter at its scene key: the key path
    /// `key(field)` (the library names the parameter as the scene does) with its line.
    pub(super) fn locate(&self, e: Error, key: impl Fn(&str) -> String) -> Error {
        match e {
            Error::InvalidParameter {
                field,
                value,
                range,
            }
            | Error::InvalidKey {
                key: field,
                value,
                range,
            } => Error::InvalidParameter {
                field: self.field(&key(&field)),
                value,
                range,
            },
            other => other,
        }
    }

    /// A TOML syntax or type error as an [`Error::InvalidParameter`] naming the line and, where
    /// the error's position is inside a key or its value, the key path.
    pub(super) fn toml_error(&self, e: &toml::de::Error) -> Error {
        let message = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
        let field = match e.span() {
            Some(span) => {
                let line = self.line(span.start);
                let path = match &self.tree {
                    Some(t) => path_at(t, &span),
                    // The text did not parse (a duplicate key, a syntax error): the key is
                    // read from the line the error is on.
                    None => key_on_line(self.text, span.start),
                };
                match path {
                    Some(path) => format!("{} line {line}: {path}", self.source),
                    None => format!("{} line {line}", self.source),
                }
            }
            None => self.source.to_string(),
        };
        Error::invalid(&field, message, SCHEMA)
    }
}

/// Start of element `i` of the array `name`. An array of tables' element starts at its `[[name]]`
/// header: the `i`-th such header in the text when the element's own span does not say.
fn element_start(text: &str, name: &str, i: usize, element: &Spanned<DeValue>) -> usize {
    let span = element.span();
    if element.get_ref().is_table() && span.is_empty() {
        let mut seen = 0;
        let mut offset = 0;
        for line in text.split_inclusive('\n') {
            let t = line.trim_start();
            if let Some(rest) = t.strip_prefix("[[")
                && rest.split("]]").next().map(str::trim) == Some(name)
            {
                if seen == i {
                    return offset + (line.len() - t.len());
                }
                seen += 1;
            }
            offset += line.len();
        }
    }
    span.start
}

/// The key path written on the line holding byte `at` of `text`, read from the text itself
/// (for text that did not parse): a table header's name, or the key before `=` prefixed by
/// the header above it. `None` on a line with neither.
fn key_on_line(text: &str, at: usize) -> Option<String> {
    let at = at.min(text.len());
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let end = text[at..].find('\n').map_or(text.len(), |i| at + i);
    let header = |line: &str| -> Option<String> {
        let t = line.trim();
        let inner = t.strip_prefix("[[").and_then(|r| r.split("]]").next());
        let inner = inner.or_else(|| t.strip_prefix('[').and_then(|r| r.split(']').next()))?;
        Some(inner.trim().to_string()).filter(|n| !n.is_empty())
    };
    let line = &text[start..end];
    if line.trim_start().starts_with('[') {
        return header(line);
    }
    let key = line.split('=').next()?.trim();
    let bare = |k: &str| {
        !k.is_empty()
            && k.chars().all(|c| {
                c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '"' | '\'' | ' ')
            })
    };
    if !line.contains('=') || !bare(key) {
        return None;
    }
    let key: String = key
        .split('.')
        .map(|p| p.trim().trim_matches(|c| c == '"' || c == '\''))
        .collect::<Vec<_>>()
        .join(".");
    let table = text[..start]
        .lines()
        .rev()
        .find(|l| l.trim_start().starts_with('['))
        .and_then(header);
    Some(match table {
        Some(t) => format!("{t}.{key}"),
        None => key,
    })
}

/// The deepest key path whose key or value span holds `span.start`.
fn path_at(table: &DeTable, span: &Range<usize>) -> Option<String> {
    let at = span.start;
    let holds = |r: Range<usize>| r.start <= at && (at < r.end || (r.is_empty() && at == r.start));
    for (key, value) in table.iter() {
        let name = key.get_ref().to_string();
        if holds(key.span()) {
            return Some(name);
        }
        match value.get_ref() {
            DeValue::Table(t) => {
                if let Some(inner) = path_at(t, span) {
                    return Some(format!("{name}.{inner}"));
                }
            }
            DeValue::Array(a) => {
                for (i, element) in a.iter().enumerate() {
                    if let DeValue::Table(t) = element.get_ref()
                        && let Some(inner) = path_at(t, span)
                    {
                        return Some(format!("{name}[{i}].{inner}"));
                    }
                    if holds(element.span()) {
                        return Some(format!("{name}[{i}]"));
                    }
                }
                if holds(value.span()) {
                    return Some(name);
                }
            }
            _ => {
                if holds(value.span()) {
                    return Some(name);
                }
            }
        }
    }
    None
}
