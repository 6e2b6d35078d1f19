//! Where keys live in a TOML document, so every error can name a line and column.
//!
//! `toml`'s spanned document model ([`toml::de::DeTable`]) gives the byte range of every key
//! and value. We index it by [`KeyPath`] (`world.obstacles[1].radius`) once, then answer
//! "which key is at this byte?" (for serde errors) and "where is this key?" (for validation
//! errors). [`DocIndex::parse_error`] and [`DocIndex::locate`] turn both kinds of error into
//! a [`Location`] and a dotted key, for scenario files and batch files alike.

use crate::keypath::KeyPath;
use crate::scenario::{Location, ScenarioError};
use std::collections::HashMap;
use std::ops::Range;
use std::path::Path;
use toml::de::{DeTable, DeValue};

/// Key paths of a document with their byte spans (key start to value end).
#[derive(Clone, Debug, Default)]
pub(crate) struct DocIndex {
    /// Document order.
    entries: Vec<(KeyPath, Range<usize>)>,
    /// Position in `entries` of each path (the first, should a path appear twice).
    by_key: HashMap<KeyPath, usize>,
    line_starts: Vec<usize>,
    /// The document, when it did not parse (to name the key of a syntax error).
    unparsed: Option<String>,
}

impl DocIndex {
    /// Indexes `text`; a document that does not parse gives an index with line numbers only.
    pub(crate) fn new(text: &str) -> Self {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        let mut entries = Vec::new();
        let mut unparsed = None;
        match DeTable::parse(text) {
            Ok(doc) => walk_table(doc.get_ref(), None, &mut entries),
            Err(_) => unparsed = Some(text.to_owned()),
        }
        let mut by_key = HashMap::with_capacity(entries.len());
        for (i, (key, _)) in entries.iter().enumerate() {
            by_key.entry(key.clone()).or_insert(i);
        }
        Self { entries, by_key, line_starts, unparsed }
    }

    /// 1-based line and column of a byte offset.
    pub(crate) fn line_col(&self, offset: usize) -> (usize, usize) {
        let line = self.line_starts.partition_point(|&s| s <= offset).max(1);
        (line, offset - self.line_starts[line - 1] + 1)
    }

    /// Span of `key`, or of its nearest existing ancestor (`a.b[2].c` → `a.b[2]` → `a.b` → `a`).
    pub(crate) fn span_of(&self, key: &KeyPath) -> Option<Range<usize>> {
        key.ancestors().find_map(|k| self.by_key.get(&k)).map(|&i| self.entries[i].1.clone())
    }

    /// Span of exactly `key` (no ancestor).
    pub(crate) fn exact_span(&self, key: &KeyPath) -> Option<Range<usize>> {
        self.by_key.get(key).map(|&i| self.entries[i].1.clone())
    }

    /// Where a validation error about `key` points: `key` where the file sets it; else the
    /// first dotted key named in `message` that the file sets (a start-up error about a
    /// default, `sim.dt_s` above the stability limit, names the keys the file did set, e.g.
    /// `leaders.stiffness`); else `key`'s nearest ancestor. Returns the location and, when it
    /// is another key's, that key.
    pub(crate) fn locate_error(&self, path: &Path, key: &KeyPath, message: &str) -> (Location, Option<KeyPath>) {
        if self.exact_span(key).is_some() {
            return (self.locate(path, key), None);
        }
        let named = message
            .split(|c: char| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '[' | ']' | '-')))
            .map(|w| w.trim_end_matches('.'))
            .filter(|w| w.contains('.') && w.starts_with(|c: char| c.is_ascii_lowercase()))
            .filter_map(|w| KeyPath::parse(w).ok())
            .find(|k| k != key && self.exact_span(k).is_some());
        match named {
            Some(k) => (self.locate(path, &k), Some(k)),
            None => (self.locate(path, key), None),
        }
    }

    /// The deepest key whose span contains `offset`.
    pub(crate) fn key_at(&self, offset: usize) -> Option<&KeyPath> {
        self.entries
            .iter()
            .filter(|(_, s)| s.start <= offset && offset < s.end.max(s.start + 1))
            .min_by_key(|(_, s)| s.end - s.start)
            .map(|(p, _)| p)
    }

    /// Where `key` (or its nearest ancestor) is written in the document `path`.
    pub(crate) fn locate(&self, path: &Path, key: &KeyPath) -> Location {
        Location { path: path.to_owned(), line_col: self.span_of(key).map(|s| self.line_col(s.start)) }
    }

    /// A `toml` syntax or schema error of the document `path`, with the line, column and key
    /// of the byte it points at.
    pub(crate) fn parse_error(&self, path: &Path, e: &toml::de::Error) -> ScenarioError {
        let offset = e.span().map(|s| s.start);
        let key = offset
            .and_then(|o| self.key_at(o))
            .map(KeyPath::to_string)
            .or_else(|| e.span().and_then(|span| self.key_written_at(span)));
        ScenarioError::Parse {
            location: Location { path: path.to_owned(), line_col: offset.map(|o| self.line_col(o)) },
            key,
            message: shorten_numbers(e.message().trim()),
        }
    }

    /// In a document that did not parse, the dotted key written at `span` (a duplicate key,
    /// say): the table header above it joined with the key's text.
    fn key_written_at(&self, span: Range<usize>) -> Option<String> {
        let text = self.unparsed.as_deref()?;
        let written = text.get(span.clone())?.trim();
        let bare = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | '"');
        if written.is_empty() || written.len() > 200 || !written.chars().all(bare) {
            return None;
        }
        let key = written.replace('"', "");
        let header = text[..span.start]
            .lines()
            .rev()
            .map(str::trim)
            .find(|l| l.starts_with('['))
            .map(|l| l.trim_start_matches('[').split(']').next().unwrap_or("").trim().replace('"', ""));
        Some(match header {
            Some(h) if !h.is_empty() => format!("{h}.{key}"),
            _ => key,
        })
    }
}

/// `s` with every decimal number of more than 17 digits (serde prints `1e308` as 309 of them)
/// written short ([`herd_core::error::Short`]).
pub(crate) fn shorten_numbers(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        out.push_str(&rest[..start]);
        let tail = &rest[start..];
        let end = tail.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(tail.len());
        let number = tail[..end].trim_end_matches('.');
        let digits = number.chars().filter(char::is_ascii_digit).count();
        match number.parse::<f64>() {
            Ok(x) if digits > 17 => out.push_str(&herd_core::error::Short(x).to_string()),
            _ => out.push_str(number),
        }
        rest = &tail[number.len()..];
    }
    out.push_str(rest);
    out
}

fn walk_table(table: &DeTable<'_>, prefix: Option<&KeyPath>, out: &mut Vec<(KeyPath, Range<usize>)>) {
    for (key, value) in table {
        let name = KeyPath::from_document_key(key.get_ref());
        let path = prefix.map_or(name.clone(), |p| p.join(&name));
        let span = key.span().start..value.span().end.max(key.span().end);
        out.push((path.clone(), span));
        walk_value(value.get_ref(), &path, out);
    }
}

fn walk_value(value: &DeValue<'_>, path: &KeyPath, out: &mut Vec<(KeyPath, Range<usize>)>) {
    match value {
        DeValue::Table(t) => walk_table(t, Some(path), out),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let p = path.index(i);
                out.push((p.clone(), item.span()));
                walk_value(item.get_ref(), &p, out);
            }
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "name = \"x\"\n[world]\nbounds = [[0.0, 0.0], [1.0, 1.0]]\n[[world.obstacles]]\nshape = \"circle\"\nradius = 2.0\n[[world.obstacles]]\nshape = \"polygon\"\n[sweep]\n\"leaders.stiffness\" = [1.0, 2.0]\n";

    fn key(s: &str) -> KeyPath {
        s.parse().unwrap()
    }

    #[test]
    fn long_numbers_are_shortened() {
        let huge = format!("invalid type: floating point `{}`, expected usize", 1e308);
        assert_eq!(shorten_numbers(&huge), "invalid type: floating point `1e308`, expected usize");
        let tiny = format!("got {} at 3:14", 1e-300);
        assert_eq!(shorten_numbers(&tiny), "got 1e-300 at 3:14");
        assert_eq!(shorten_numbers("line 12, 0.25 m, 18446744073709551615."), "line 12, 0.25 m, 1.845e19.");
        assert_eq!(shorten_numbers("no digits"), "no digits");
    }

    #[test]
    fn finds_keys_and_lines() {
        let ix = DocIndex::new(DOC);
        let span = ix.span_of(&key("world.obstacles[0].radius")).unwrap();
        assert_eq!(ix.line_col(span.start), (6, 1));
        // Missing key falls back to the nearest ancestor.
        let span = ix.span_of(&key("world.obstacles[1].points")).unwrap();
        assert_eq!(ix.line_col(span.start).0, 7);
        let at = DOC.find("2.0").unwrap();
        assert_eq!(ix.key_at(at).map(KeyPath::to_string).as_deref(), Some("world.obstacles[0].radius"));
        assert_eq!(ix.span_of(&key("nothing.here")), None);
        // A quoted dotted key is the path it spells.
        let span = ix.span_of(&key("sweep.leaders.stiffness[1]")).unwrap();
        assert_eq!(ix.line_col(span.start), (10, 29));
    }
}
