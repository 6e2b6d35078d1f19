//! How numbers are written into the CSV files: fixed decimals with trailing zeros trimmed,
//! deterministic on every platform. Every sink and example that writes or compares CSV text
//! uses these, so the same value is always the same string.

/// Decimals written for positions, velocities and virtual coordinates (1 µm, 1 µm/s).
pub const STATE_DECIMALS: usize = 6;
/// Decimals written for times and metrics.
pub const TIME_DECIMALS: usize = 9;

/// `x` with at most `decimals` decimals, trailing zeros (and a trailing point) trimmed;
/// `-0` is written `0`, non-finite values `nan`, `inf`, `-inf`.
///
/// ```
/// use herd_sim::format::fixed;
/// assert_eq!(fixed(0.15000000000000002, 9), "0.15");
/// assert_eq!(fixed(3.0, 9), "3");
/// assert_eq!(fixed(-0.0000001, 6), "0");
/// ```
pub fn fixed(x: f64, decimals: usize) -> String {
    let mut s = String::new();
    push_fixed(&mut s, x, decimals);
    s
}

/// Appends `x` formatted as by [`fixed`] to `line` (no allocation once `line` has grown).
pub fn push_fixed(line: &mut String, x: f64, decimals: usize) {
    use std::fmt::Write as _;
    if !x.is_finite() {
        line.push_str(if x.is_nan() {
            "nan"
        } else if x > 0.0 {
            "inf"
        } else {
            "-inf"
        });
        return;
    }
    let start = line.len();
    let _ = write!(line, "{x:.decimals$}");
    if line[start..].contains('.') {
        let trimmed = line[start..].trim_end_matches('0').trim_end_matches('.').len();
        line.truncate(start + trimmed);
    }
    if &line[start..] == "-0" {
        line.truncate(start);
        line.push('0');
    }
}

/// Appends `,id,a,b,…`, each value with [`STATE_DECIMALS`].
pub fn push_row(line: &mut String, id: usize, values: &[f64]) {
    line.push(',');
    line.push_str(itoa::Buffer::new().format(id));
    for &x in values {
        line.push(',');
        push_fixed(line, x, STATE_DECIMALS);
    }
}

/// The shortest representation that round-trips (used by `path.csv`); `0` for ±0.
pub fn shortest(x: f64) -> String {
    if x == 0.0 { "0".to_owned() } else { format!("{x}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_formatting_is_exact_and_trimmed() {
        assert_eq!(fixed(0.15000000000000002, 9), "0.15");
        assert_eq!(fixed(3.0, 9), "3");
        assert_eq!(fixed(-0.0000001, 6), "0");
        assert_eq!(fixed(f64::INFINITY, 6), "inf");
        assert_eq!(fixed(12.3456789, 6), "12.345679");
        let mut line = String::from("0.05");
        push_row(&mut line, 12, &[1.5, -0.25]);
        assert_eq!(line, "0.05,12,1.5,-0.25");
        assert_eq!(shortest(-0.0), "0");
        assert_eq!(shortest(0.1), "0.1");
    }
}
