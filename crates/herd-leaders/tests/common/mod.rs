//! Shared helpers for the integration tests.
#![allow(dead_code)]

use herd_core::{
    Aabb2, Obstacle, ObstacleShape, Pose2, ReferencePath, ReferenceSample, ReferenceTrajectory, Vec2, World,
};
use herd_leaders::{LeaderNetwork, LeadersConfig};

pub fn v(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

pub fn bounds() -> Aabb2 {
    Aabb2::new(v(-100.0, -100.0), v(200.0, 100.0))
}

pub fn empty_world() -> World {
    World::new(bounds(), vec![]).unwrap()
}

pub fn circle(x: f64, y: f64, r: f64) -> Obstacle {
    Obstacle::new(ObstacleShape::Circle { center: v(x, y), radius: r }).unwrap()
}

/// MATH.md §7's gate: two r = 0.6 m disks centred ±`offset` m off the x axis at x = `at`.
pub fn gate_world(at: f64, offset: f64) -> World {
    World::new(bounds(), vec![circle(at, offset, 0.6), circle(at, -offset, 0.6)]).unwrap()
}

/// A rest sample: Γ fixed at `p`, tangent `tau`, no motion.
pub fn still_reference(p: Vec2, tau: Vec2) -> ReferenceSample {
    ReferenceSample {
        t_s: 0.0,
        s_m: 0.0,
        position: p,
        velocity: Vec2::zeros(),
        acceleration: Vec2::zeros(),
        tangent: tau,
    }
}

/// Circles on both sides of the x axis, like `scenarios/paper.toml`, within sensing range of
/// the ladder's rails (the leader-step benchmark and the allocation test).
pub fn paper_like_world() -> World {
    World::new(
        Aabb2::new(v(-600.0, -10.0), v(60.0, 10.0)),
        vec![
            circle(3.0, 1.9, 0.8),
            circle(6.5, -1.7, 0.7),
            circle(10.0, 2.0, 0.9),
            circle(13.5, -1.8, 0.6),
            circle(17.0, 1.8, 0.6),
        ],
    )
    .unwrap()
}

/// A gently bent 40 m reference through `paper_like_world`.
pub fn paper_like_reference() -> ReferenceTrajectory {
    ReferenceTrajectory::new(ReferencePath::through(&[v(0.0, 0.0), v(10.0, 0.3), v(40.0, 0.0)]).unwrap(), 1.0, 2.0)
}

pub fn straight(length: f64) -> ReferenceTrajectory {
    ReferenceTrajectory::new(ReferencePath::through(&[v(0.0, 0.0), v(length, 0.0)]).unwrap(), 1.0, 2.0)
}

/// A smooth S-curve: heading 0 at the start.
pub fn curved() -> ReferenceTrajectory {
    ReferenceTrajectory::new(
        ReferencePath::through(&[v(0.0, 0.0), v(4.0, 0.0), v(9.0, 2.0), v(14.0, 5.0), v(20.0, 5.0)]).unwrap(),
        1.0,
        2.0,
    )
}

/// The network at rest on the start of `traj`, oriented along its initial tangent.
pub fn network_on(cfg: &LeadersConfig, traj: &ReferenceTrajectory) -> LeaderNetwork {
    let s = traj.sample(0.0);
    let start = Pose2 { position: s.position, heading_rad: s.tangent.y.atan2(s.tangent.x) };
    let mut rng = herd_core::rng::seeded_stream(7, herd_core::rng::Stream::LeaderInit);
    LeaderNetwork::new(cfg, start, &mut rng).unwrap()
}

/// |(x1 − x2)·τ| / ‖x1 − x2‖: the cosine between the head rung and the path tangent.
pub fn rung_cosine(net: &LeaderNetwork, tau: Vec2) -> f64 {
    let d = net.positions()[0] - net.positions()[1];
    (d.dot(&tau) / (d.norm() * tau.norm())).abs()
}
