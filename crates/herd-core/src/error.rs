//! The validation error every config section returns.

use std::fmt;

/// A configuration value that failed validation.
///
/// `key` is a dotted key path (`world.obstacles[2].radius`). Each layer validates its own
/// section with paths relative to that section; the caller that knows the section's name
/// prefixes it with [`InvalidKey::within`], and the binary adds the file name.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct InvalidKey {
    /// Dotted path of the offending key, e.g. `leaders.count`.
    pub key: String,
    /// What is wrong with it, including the offending value.
    pub message: String,
}

impl InvalidKey {
    /// A new validation error for `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self { key: key.into(), message: message.into() }
    }

    /// The same error with `section.` put in front of the key path.
    #[must_use]
    pub fn within(mut self, section: &str) -> Self {
        if section.is_empty() {
            return self;
        }
        self.key = if self.key.is_empty() {
            section.to_owned()
        } else if self.key.starts_with('[') {
            format!("{section}{}", self.key)
        } else {
            format!("{section}.{}", self.key)
        };
        self
    }
}

impl fmt::Display for InvalidKey {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "key `{}`: {}", self.key, self.message)
    }
}

/// A number as a message prints it: at most 4 decimals from 1e-3 to 1e6 and 4 significant
/// digits outside, trailing zeros trimmed (`0.0391`, `5`, `2.689e-5`, `1e308`), never the 300
/// digits of `{}` on a huge value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Short(pub f64);

impl fmt::Display for Short {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fn trim(s: &str) -> &str {
            if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.') } else { s }
        }
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() || (1e-3..1e6).contains(&a) {
            let s = format!("{:.4}", self.0);
            let s = trim(&s);
            f.write_str(if s == "-0" { "0" } else { s })
        } else {
            let s = format!("{:.3e}", self.0);
            let (mantissa, exponent) = s.split_once('e').expect("`{:e}` has an exponent");
            write!(f, "{}e{exponent}", trim(mantissa))
        }
    }
}

/// A count held in an `f64` as a message prints it: the whole number up to 10¹⁵
/// (`6000000000`), [`Short`] beyond (`1.845e19`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Count(pub f64);

impl fmt::Display for Count {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_finite() && self.0.abs() < 1e15 { write!(f, "{:.0}", self.0) } else { Short(self.0).fmt(f) }
    }
}

/// Fails with an [`InvalidKey`] unless `value` is finite.
pub fn require_finite(key: &str, value: f64) -> Result<(), InvalidKey> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(InvalidKey::new(key, format!("must be a finite number, got {}", Short(value))))
    }
}

/// Fails unless `value` is finite and strictly positive.
pub fn require_positive(key: &str, value: f64) -> Result<(), InvalidKey> {
    require_finite(key, value)?;
    if value > 0.0 { Ok(()) } else { Err(InvalidKey::new(key, format!("must be > 0, got {}", Short(value)))) }
}

/// The largest magnitude of a coordinate or a length in a scenario, metres. Beyond it the
/// rounding of `f64` (about 1e-10 m at 1e6 m) starts to show in the metre-scale geometry of
/// the ladder and the meshes (a world offset by 1e9 m makes every mesh degenerate).
pub const MAX_COORDINATE_M: f64 = 1e6;

/// Fails unless `value` is finite and within ±[`MAX_COORDINATE_M`].
pub fn require_coordinate(key: &str, value: f64) -> Result<(), InvalidKey> {
    require_finite(key, value)?;
    if value.abs() <= MAX_COORDINATE_M {
        Ok(())
    } else {
        Err(InvalidKey::new(
            key,
            format!(
                "must be within ±{} m (coordinates and lengths are limited to that so that rounding stays far \
                 below the ladder's scale; move the scenario nearer the origin), got {}",
                Short(MAX_COORDINATE_M),
                Short(value)
            ),
        ))
    }
}

/// Fails unless `value` is finite, strictly positive and at most [`MAX_COORDINATE_M`].
pub fn require_length(key: &str, value: f64) -> Result<(), InvalidKey> {
    require_positive(key, value)?;
    require_coordinate(key, value)
}

/// Fails unless `value` is finite and not negative.
pub fn require_non_negative(key: &str, value: f64) -> Result<(), InvalidKey> {
    require_finite(key, value)?;
    if value >= 0.0 { Ok(()) } else { Err(InvalidKey::new(key, format!("must be >= 0, got {}", Short(value)))) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn within_prefixes_key_paths() {
        let e = InvalidKey::new("radius", "must be > 0").within("obstacles[1]").within("world");
        assert_eq!(e.key, "world.obstacles[1].radius");
        let e = InvalidKey::new("[3]", "bad").within("obstacles");
        assert_eq!(e.key, "obstacles[3]");
        assert_eq!(e.to_string(), "key `obstacles[3]`: bad");
    }

    #[test]
    fn short_numbers_are_short() {
        let s = |x: f64| Short(x).to_string();
        assert_eq!(s(0.039063), "0.0391");
        assert_eq!(s(5.0), "5");
        assert_eq!(s(2.6894e-5), "2.689e-5");
        assert_eq!(s(1e308), "1e308");
        assert_eq!(s(f64::NAN), "NaN");
        assert_eq!(s(-0.00001), "-1e-5");
        assert_eq!(s(0.0), "0");
    }

    #[test]
    fn numeric_checks_name_the_value() {
        assert!(require_positive("k", 0.0).unwrap_err().message.contains("got 0"));
        assert!(require_finite("k", f64::NAN).is_err());
        assert!(require_non_negative("k", 0.0).is_ok());
    }
}
