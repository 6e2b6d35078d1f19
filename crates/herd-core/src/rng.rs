//! Seeded random streams.
//!
//! Every random draw in the project comes from [`seeded_stream`]: one ChaCha8 generator per
//! (scenario seed, purpose). Different purposes get independent streams, so adding draws to
//! one component never shifts the numbers another component sees.

use rand::SeedableRng;
pub use rand_chacha::ChaCha8Rng;

/// Named purposes, so two components never share a stream by accident.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// Initial perturbation of the leaders.
    LeaderInit = 1,
    /// Initial placement of the followers.
    FollowerInit = 2,
    /// Anything a test or planner needs.
    Misc = 3,
}

/// A deterministic generator for `seed` and `stream`.
pub fn seeded_stream(seed: u64, stream: Stream) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream as u64);
    rng
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    #[test]
    fn same_seed_same_numbers_different_streams_differ() {
        let a: Vec<u64> =
            (0..4).map(|_| 0).scan(seeded_stream(7, Stream::LeaderInit), |r, _: u64| Some(r.random())).collect();
        let b: Vec<u64> =
            (0..4).map(|_| 0).scan(seeded_stream(7, Stream::LeaderInit), |r, _: u64| Some(r.random())).collect();
        let c: Vec<u64> =
            (0..4).map(|_| 0).scan(seeded_stream(7, Stream::FollowerInit), |r, _: u64| Some(r.random())).collect();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
