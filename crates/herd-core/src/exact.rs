//! Exact-length arrays in scenario files: `position = [0, 0, 99]` is an error naming the key,
//! not a point whose third number is silently dropped. Used with `#[serde(deserialize_with)]`
//! on every `[x, y]` key of the scenario schema (the layers' config types use it too).

use serde::de::Error as _;
use serde::{Deserialize, Deserializer};

fn pair_from<E: serde::de::Error>(v: Vec<f64>) -> Result<[f64; 2], E> {
    let n = v.len();
    v.try_into().map_err(|_| E::invalid_length(n, &"an array of 2 numbers [x, y]"))
}

/// `[x, y]`, exactly two numbers.
pub fn pair<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    pair_from(Vec::deserialize(d)?)
}

/// An optional `[x, y]`.
pub fn opt_pair<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    Option::<Vec<f64>>::deserialize(d)?.map(pair_from).transpose()
}

/// `[[x, y], …]`, each exactly two numbers.
pub fn pairs<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<[f64; 2]>, D::Error> {
    Vec::<Vec<f64>>::deserialize(d)?.into_iter().map(pair_from).collect()
}

/// An optional `[[t, x, y], …]`, each exactly three numbers.
pub fn opt_triples<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<[f64; 3]>>, D::Error> {
    Option::<Vec<Vec<f64>>>::deserialize(d)?
        .map(|v| {
            v.into_iter()
                .map(|t| {
                    let n = t.len();
                    t.try_into().map_err(|_| D::Error::invalid_length(n, &"an array of 3 numbers [t_s, x, y]"))
                })
                .collect()
        })
        .transpose()
}

/// An optional `[[x, y], …]`.
pub fn opt_pairs<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<[f64; 2]>>, D::Error> {
    Option::<Vec<Vec<f64>>>::deserialize(d)?.map(|v| v.into_iter().map(pair_from).collect()).transpose()
}

/// `[[x, y], [x, y]]`: exactly two corners of two numbers.
pub fn corners<'de, D: Deserializer<'de>>(d: D) -> Result<[[f64; 2]; 2], D::Error> {
    let v = Vec::<Vec<f64>>::deserialize(d)?;
    let n = v.len();
    let [a, b]: [Vec<f64>; 2] =
        v.try_into().map_err(|_| D::Error::invalid_length(n, &"2 corners [[x_min, y_min], [x_max, y_max]]"))?;
    Ok([pair_from(a)?, pair_from(b)?])
}

#[cfg(test)]
mod tests {
    #[derive(Debug, serde::Deserialize)]
    struct T {
        #[serde(deserialize_with = "super::pair")]
        p: [f64; 2],
        #[serde(default, deserialize_with = "super::opt_pairs")]
        q: Option<Vec<[f64; 2]>>,
        #[serde(deserialize_with = "super::corners")]
        b: [[f64; 2]; 2],
    }

    #[test]
    fn arrays_of_the_wrong_length_are_errors() {
        let ok: T = toml::from_str("p = [1, 2]\nb = [[0, 0], [1, 1]]\n").unwrap();
        assert_eq!(ok.p, [1.0, 2.0]);
        assert!(ok.q.is_none());
        assert_eq!(ok.b, [[0.0, 0.0], [1.0, 1.0]]);
        for bad in ["p = [1, 2, 99]\nb = [[0, 0], [1, 1]]\n", "p = [1]\nb = [[0, 0], [1, 1]]\n"] {
            let e = toml::from_str::<T>(bad).unwrap_err().to_string();
            assert!(e.contains("2 numbers"), "{e}");
        }
        let e = toml::from_str::<T>("p = [1, 2]\nq = [[1, 2], [3]]\nb = [[0, 0], [1, 1]]\n").unwrap_err();
        assert!(e.to_string().contains("2 numbers"), "{e}");
        let e = toml::from_str::<T>("p = [1, 2]\nb = [[0, 0], [1, 1], [2, 2]]\n").unwrap_err();
        assert!(e.to_string().contains("2 corners"), "{e}");
    }
}
