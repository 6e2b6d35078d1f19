//! Where keys live in a TOML document, so every error can name a line and column.
//!
//! `toml`'s spanned document model ([`toml::de::DeTable`]) gives the byte range of every key
//! and value. We flatten it into dotted key paths (`world.obstacles[1].radius`) once, then
//! answer "which key is at this byte?" (for serde errors) and "where is this key?" (for
//! validation errors).

use std::ops::Range;
use toml::de::{DeTable, DeValue};

/// Dotted key paths of a document with their byte spans (key start to value end).
#[derive(Clone, Debug, Default)]
pub(crate) struct DocIndex {
    entries: Vec<(String, Range<usize>)>,
    line_starts: Vec<usize>,
}

impl DocIndex {
    /// Indexes `text`; a document that does not parse gives an index with line numbers only.
    pub(crate) fn new(text: &str) -> Self {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        let mut entries = Vec::new();
        if let Ok(doc) = DeTable::parse(text) {
            walk_table(doc.get_ref(), "", &mut entries);
        }
        Self { entries, line_starts }
    }

    /// 1-based line and column of a byte offset.
    pub(crate) fn line_col(&self, offset: usize) -> (usize, usize) {
        let line = self.line_starts.partition_point(|&s| s <= offset).max(1);
        (line, offset - self.line_starts[line - 1] + 1)
    }

    /// Span of `key`, or of its nearest existing ancestor (`a.b[2].c` → `a.b[2]` → `a.b` → `a`).
    pub(crate) fn span_of(&self, key: &str) -> Option<Range<usize>> {
        let mut k = key.to_owned();
        loop {
            if let Some((_, span)) = self.entries.iter().find(|(p, _)| *p == k) {
                return Some(span.clone());
            }
            let cut = k.rfind(['.', '['])?;
            k.truncate(cut);
            if k.is_empty() {
                return None;
            }
        }
    }

    /// The deepest key whose span contains `offset`.
    pub(crate) fn key_at(&self, offset: usize) -> Option<&str> {
        self.entries
            .iter()
            .filter(|(_, s)| s.start <= offset && offset < s.end.max(s.start + 1))
            .min_by_key(|(_, s)| s.end - s.start)
            .map(|(p, _)| p.as_str())
    }
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() { key.to_owned() } else { format!("{prefix}.{key}") }
}

fn walk_table(table: &DeTable<'_>, prefix: &str, out: &mut Vec<(String, Range<usize>)>) {
    for (key, value) in table {
        let path = join(prefix, key.get_ref());
        let span = key.span().start..value.span().end.max(key.span().end);
        out.push((path.clone(), span));
        walk_value(value.get_ref(), &path, out);
    }
}

fn walk_value(value: &DeValue<'_>, path: &str, out: &mut Vec<(String, Range<usize>)>) {
    match value {
        DeValue::Table(t) => walk_table(t, path, out),
        DeValue::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                let p = format!("{path}[{i}]");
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

    const DOC: &str = "name = \"x\"\n[world]\nbounds = [[0.0, 0.0], [1.0, 1.0]]\n[[world.obstacles]]\nshape = \"circle\"\nradius = 2.0\n[[world.obstacles]]\nshape = \"polygon\"\n";

    #[test]
    fn finds_keys_and_lines() {
        let ix = DocIndex::new(DOC);
        let span = ix.span_of("world.obstacles[0].radius").unwrap();
        assert_eq!(ix.line_col(span.start), (6, 1));
        // Missing key falls back to the nearest ancestor.
        let span = ix.span_of("world.obstacles[1].points").unwrap();
        assert_eq!(ix.line_col(span.start).0, 7);
        let at = DOC.find("2.0").unwrap();
        assert_eq!(ix.key_at(at), Some("world.obstacles[0].radius"));
        assert_eq!(ix.span_of("nothing.here"), None);
    }
}
