//! Dotted key paths into a TOML document: `leaders.stiffness`, `world.obstacles[2].radius`.
//!
//! The one parser of dotted keys of the crate. A [`KeyPath`] names a value of a scenario (or
//! of a batch file): batch sweeps and cases set scenario values through it, and the document
//! index that gives every error its line and column looks keys up by it.
//!
//! The grammar: one or more *segments* separated by `.`; a segment is a non-empty name (no
//! `.` or `[`) followed by any number of `[N]` array indices, `N` a whole number.

use std::fmt;
use std::str::FromStr;
use toml::Value;

/// One step of a [`KeyPath`]: a table key or an array index.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Segment {
    /// A key of a table (`stiffness`).
    Key(String),
    /// An index into an array (`[2]`).
    Index(usize),
}

/// A dotted key path such as `world.obstacles[2].radius`: parse it, print it, read and write
/// the value it names in a [`toml::Table`].
///
/// ```
/// use herd_sim::keypath::KeyPath;
///
/// let mut table: toml::Table = toml::from_str("[[obstacles]]\nradius = 1.0\n").unwrap();
/// let key: KeyPath = "obstacles[0].radius".parse().unwrap();
/// key.set(&mut table, &toml::Value::Integer(2)).unwrap(); // an integer into a float key
/// assert_eq!(key.get(&table), Some(&toml::Value::Float(2.0)));
///
/// let abs = key.within(&"world".parse().unwrap());
/// assert_eq!(abs.to_string(), "world.obstacles[0].radius");
/// let up: Vec<String> = abs.ancestors().map(|k| k.to_string()).collect();
/// assert_eq!(up, ["world.obstacles[0].radius", "world.obstacles[0]", "world.obstacles", "world"]);
/// assert!("world..radius".parse::<KeyPath>().is_err());
/// ```
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct KeyPath {
    /// Never empty.
    segments: Vec<Segment>,
}

/// Why a key path could not be parsed, or could not be followed through a table.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum KeyPathError {
    /// The text is not a dotted key path.
    #[error("`{key}` is not a dotted key path like `leaders.stiffness`: {problem} at byte {position}")]
    Syntax {
        /// The text as given.
        key: String,
        /// Byte offset of the problem in `key`.
        position: usize,
        /// What is wrong there.
        problem: &'static str,
    },
    /// The path goes through a value that is not a table.
    #[error("`{at}` is not a table")]
    NotATable {
        /// The whole path.
        key: KeyPath,
        /// Its prefix that names the value that is not a table.
        at: KeyPath,
    },
    /// The path indexes a value that is not an array.
    #[error("`{at}` is not an array, cannot take [{index}]")]
    NotAnArray {
        /// The whole path.
        key: KeyPath,
        /// Its prefix that names the value that is not an array.
        at: KeyPath,
        /// The index taken.
        index: usize,
    },
    /// The path indexes past the end of an array.
    #[error("`{at}` has {len} entries, no [{index}]")]
    IndexOutOfRange {
        /// The whole path.
        key: KeyPath,
        /// Its prefix that names the array.
        at: KeyPath,
        /// The index taken.
        index: usize,
        /// The array's length.
        len: usize,
    },
}

impl KeyPath {
    /// Parses `a.b[2].c`.
    pub fn parse(text: &str) -> Result<Self, KeyPathError> {
        let err = |position, problem| KeyPathError::Syntax { key: text.to_owned(), position, problem };
        let mut segments = vec![];
        let mut start = 0;
        for part in text.split('.') {
            let name_len = part.find('[').unwrap_or(part.len());
            if name_len == 0 {
                return Err(err(start, "empty key name"));
            }
            segments.push(Segment::Key(part[..name_len].to_owned()));
            let mut at = name_len;
            while at < part.len() {
                // `part[at..]` starts with `[` (the name ends at one, and so does each index).
                let close = part[at..].find(']').ok_or_else(|| err(start + at, "`[` without `]`"))?;
                let digits = &part[at + 1..at + close];
                if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
                    return Err(err(start + at + 1, "an array index must be a whole number"));
                }
                let index = digits.parse().map_err(|_| err(start + at + 1, "array index too large"))?;
                segments.push(Segment::Index(index));
                at += close + 1;
                if at < part.len() && !part[at..].starts_with('[') {
                    return Err(err(start + at, "expected `.` or `[` after `]`"));
                }
            }
            start += part.len() + 1;
        }
        Ok(Self { segments })
    }

    /// A key of a document as a path: the dotted path it spells if it parses as one (a quoted
    /// key `"leaders.stiffness"` means `leaders` → `stiffness`), else one segment holding it
    /// verbatim. Such a verbatim segment prints as written; see [`KeyPath::check`].
    pub fn from_document_key(key: &str) -> Self {
        Self::parse(key).unwrap_or_else(|_| Self { segments: vec![Segment::Key(key.to_owned())] })
    }

    /// A path of one table key, taken verbatim.
    pub fn key(name: &str) -> Self {
        Self { segments: vec![Segment::Key(name.to_owned())] }
    }

    /// That this path is what its text parses to (false only for a verbatim segment of
    /// [`KeyPath::from_document_key`] that is not a key name).
    pub fn check(&self) -> Result<(), KeyPathError> {
        Self::parse(&self.to_string()).map(|_| ())
    }

    /// The segments, outermost first (never empty).
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// This path followed by `tail`.
    #[must_use]
    pub fn join(&self, tail: &KeyPath) -> KeyPath {
        let mut segments = self.segments.clone();
        segments.extend(tail.segments.iter().cloned());
        Self { segments }
    }

    /// This path followed by array index `index`.
    #[must_use]
    pub fn index(&self, index: usize) -> KeyPath {
        let mut segments = self.segments.clone();
        segments.push(Segment::Index(index));
        Self { segments }
    }

    /// This path, relative to `section`, made absolute: `radius` within `world.obstacles[1]`
    /// is `world.obstacles[1].radius`.
    #[must_use]
    pub fn within(&self, section: &KeyPath) -> KeyPath {
        section.join(self)
    }

    /// Whether `prefix` is this path or one of its ancestors.
    pub fn starts_with(&self, prefix: &KeyPath) -> bool {
        self.segments.starts_with(&prefix.segments)
    }

    /// This path, then each ancestor, longest first: `a.b[2].c`, `a.b[2]`, `a.b`, `a`.
    pub fn ancestors(&self) -> impl Iterator<Item = KeyPath> + '_ {
        (1..=self.segments.len()).rev().map(|n| Self { segments: self.segments[..n].to_vec() })
    }

    /// The value this path names in `table`, if there is one.
    pub fn get<'a>(&self, table: &'a toml::Table) -> Option<&'a Value> {
        let mut cur: Option<&Value> = None;
        for segment in &self.segments {
            cur = match (cur, segment) {
                (None, Segment::Key(k)) => table.get(k),
                (Some(Value::Table(t)), Segment::Key(k)) => t.get(k),
                (Some(Value::Array(a)), Segment::Index(i)) => a.get(*i),
                _ => None,
            };
            cur?;
        }
        cur
    }

    /// Sets the value this path names in `table` to `value`; an integer becomes a float where
    /// the table holds a float. Missing tables on the way are created; a path through a value
    /// that is not a table, or past the end of an array, is an error.
    pub fn set(&self, table: &mut toml::Table, value: &Value) -> Result<(), KeyPathError> {
        let mut slot: Option<&mut Value> = None;
        for (n, segment) in self.segments.iter().enumerate() {
            let at = || Self { segments: self.segments[..n].to_vec() };
            let new_table = || Value::Table(toml::Table::new());
            let next = match (slot.take(), segment) {
                (None, Segment::Key(k)) => table.entry(k.clone()).or_insert_with(new_table),
                (Some(Value::Table(t)), Segment::Key(k)) => t.entry(k.clone()).or_insert_with(new_table),
                (Some(Value::Array(a)), Segment::Index(i)) => {
                    let len = a.len();
                    a.get_mut(*i).ok_or_else(|| KeyPathError::IndexOutOfRange {
                        key: self.clone(),
                        at: at(),
                        index: *i,
                        len,
                    })?
                }
                (_, Segment::Index(i)) => {
                    return Err(KeyPathError::NotAnArray { key: self.clone(), at: at(), index: *i });
                }
                (_, Segment::Key(_)) => return Err(KeyPathError::NotATable { key: self.clone(), at: at() }),
            };
            slot = Some(next);
        }
        let slot = slot.expect("a key path has at least one segment");
        *slot = match (&*slot, value) {
            (Value::Float(_), Value::Integer(i)) => Value::Float(*i as f64),
            _ => value.clone(),
        };
        Ok(())
    }

    /// Every leaf of `table` with its path, in table order. Nested tables are walked (an empty
    /// table is a leaf); a key is read with [`KeyPath::from_document_key`], so
    /// `[leaders] stiffness = …` and `"leaders.stiffness" = …` give the same path. Arrays are
    /// leaves.
    pub fn flatten(table: &toml::Table) -> Vec<(KeyPath, &Value)> {
        fn walk<'a>(prefix: Option<&KeyPath>, table: &'a toml::Table, out: &mut Vec<(KeyPath, &'a Value)>) {
            for (k, v) in table {
                let key = KeyPath::from_document_key(k);
                let key = prefix.map_or(key.clone(), |p| p.join(&key));
                match v {
                    Value::Table(t) if !t.is_empty() => walk(Some(&key), t, out),
                    _ => out.push((key, v)),
                }
            }
        }
        let mut out = vec![];
        walk(None, table, &mut out);
        out
    }
}

impl FromStr for KeyPath {
    type Err = KeyPathError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s)
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (n, segment) in self.segments.iter().enumerate() {
            match segment {
                Segment::Key(k) if n == 0 => f.write_str(k)?,
                Segment::Key(k) => write!(f, ".{k}")?,
                Segment::Index(i) => write!(f, "[{i}]")?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(s: &str) -> KeyPath {
        s.parse().unwrap()
    }

    #[test]
    fn key_paths_parse_with_indices_and_print_back() {
        let k = key("a.b[2][0].c");
        let parts = [
            Segment::Key("a".into()),
            Segment::Key("b".into()),
            Segment::Index(2),
            Segment::Index(0),
            Segment::Key("c".into()),
        ];
        assert_eq!(k.segments(), parts);
        assert_eq!(k.to_string(), "a.b[2][0].c");
        for bad in ["", "a..b", ".a", "a.", "a[x]", "a[1", "a]1[", "a[]", "a[1]x", "[0]", "a[+1]"] {
            assert!(matches!(KeyPath::parse(bad), Err(KeyPathError::Syntax { .. })), "{bad}");
        }
        let Err(KeyPathError::Syntax { position, .. }) = KeyPath::parse("ab.cd[x]") else { panic!() };
        assert_eq!(position, 6);
    }

    #[test]
    fn set_coerces_integers_into_float_keys_and_creates_tables() {
        let mut t: toml::Table = toml::from_str("[leaders]\nstiffness = 1.5\ncount = 4\n[[w]]\nr = 1.0\n").unwrap();
        key("leaders.stiffness").set(&mut t, &Value::Integer(3)).unwrap();
        key("leaders.count").set(&mut t, &Value::Integer(6)).unwrap();
        key("followers.law").set(&mut t, &Value::String("lloyd".into())).unwrap();
        key("w[0].r").set(&mut t, &Value::Integer(2)).unwrap();
        assert_eq!(key("leaders.stiffness").get(&t), Some(&Value::Float(3.0)));
        assert_eq!(key("leaders.count").get(&t), Some(&Value::Integer(6)));
        assert_eq!(key("followers.law").get(&t), Some(&Value::String("lloyd".into())));
        assert_eq!(key("w[0].r").get(&t), Some(&Value::Float(2.0)));
        assert_eq!(key("w[1].r").get(&t), None);
        let e = key("w[3].r").set(&mut t, &Value::Integer(2)).unwrap_err();
        assert_eq!(e.to_string(), "`w` has 1 entries, no [3]");
        let e = key("leaders.count.x").set(&mut t, &Value::Integer(2)).unwrap_err();
        assert_eq!(e.to_string(), "`leaders.count` is not a table");
        let e = key("leaders[0]").set(&mut t, &Value::Integer(2)).unwrap_err();
        assert_eq!(e.to_string(), "`leaders` is not an array, cannot take [0]");
    }

    #[test]
    fn flatten_reads_nested_tables_and_dotted_keys_alike() {
        let t: toml::Table = toml::from_str("\"a.b\" = 1\n\"x..y\" = 4\n[c]\nd = [2]\n\"e[0]\" = 3\nf = {}\n").unwrap();
        let flat: Vec<String> = KeyPath::flatten(&t).iter().map(|(k, _)| k.to_string()).collect();
        assert_eq!(flat, ["a.b", "c.d", "c.e[0]", "c.f", "x..y"], "table order (sorted keys)");
        let checks: Vec<bool> = KeyPath::flatten(&t).iter().map(|(k, _)| k.check().is_ok()).collect();
        assert_eq!(checks, [true, true, true, true, false]);
    }

    #[test]
    fn ancestors_and_prefixes() {
        let k = key("world.obstacles[1].radius");
        assert!(k.starts_with(&key("world.obstacles")));
        assert!(k.starts_with(&k));
        assert!(!k.starts_with(&key("world.obstacle")));
        assert_eq!(k.ancestors().count(), 4);
        assert_eq!(key("radius").within(&key("world.obstacles").index(1)), k);
    }
}
