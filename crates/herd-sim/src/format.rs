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

/// The value a reader gets back from [`push_fixed`]`(x, decimals)`: `fixed(x, decimals)`
/// parsed, bit for bit (±0 as +0; non-finite values unchanged), without formatting in the
/// common case. The figures record what the CSV tables hold, so that `herd render` redraws
/// a run from its tables byte for byte.
pub fn quantize(x: f64, decimals: usize) -> f64 {
    if !x.is_finite() {
        return x;
    }
    let scale = 10f64.powi(decimals as i32);
    let scaled = x * scale;
    let k = scaled.round();
    // k / scale is the nearest double to the decimal k·10^-d (both exact below 2^53, the
    // division correctly rounded). The product's rounding can only pick the wrong k near a
    // tie or for large values: there, format and parse.
    if k.abs() < 1.0e9 && ((scaled - k).abs() - 0.5).abs() > 1e-6 {
        let q = k / scale;
        return if q == 0.0 { 0.0 } else { q };
    }
    let q: f64 = fixed(x, decimals).parse().unwrap_or(x);
    if q == 0.0 { 0.0 } else { q }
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
    fn quantize_is_what_the_text_reads_back_as() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for i in 0..200_000 {
            let r = next();
            let x = match i % 4 {
                0 => (r as f64 / u64::MAX as f64 - 0.5) * 200.0,
                1 => f64::from_bits(r) % 1e3,
                // Ties and near-ties of the 6th and 9th decimal.
                2 => ((r % 2_000_000) as f64 + 0.5) * 1e-6 - 1.0,
                _ => ((r % 2_000_000_000) as f64 + 0.5) * 1e-9 * (r % 7) as f64,
            };
            if !x.is_finite() {
                continue;
            }
            for d in [STATE_DECIMALS, TIME_DECIMALS] {
                let want: f64 = fixed(x, d).parse().unwrap();
                let want = if want == 0.0 { 0.0 } else { want };
                assert_eq!(quantize(x, d).to_bits(), want.to_bits(), "{x:e} at {d} decimals");
            }
        }
        assert!(quantize(f64::NAN, 6).is_nan());
        assert_eq!(quantize(f64::INFINITY, 9), f64::INFINITY);
        assert_eq!(quantize(123456.7891234567, 9), "123456.789123457".parse::<f64>().unwrap());
    }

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
