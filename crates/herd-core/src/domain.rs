//! The leader ladder's labelling and the seam through which layer 2 shows its domain to
//! layer 3 (MATH.md §1).
//!
//! Leaders are numbered 1..M in the paper; in code they are indices `0..M` (leader `k` is
//! index `k − 1`). Row r = 1..M/2 holds leaders (2r−1, 2r); row 1 is the head. Odd leaders
//! form the right rail, even leaders the left rail, so that mesh h,
//! `(x_{2h−1}, x_{2h}, x_{2h+2}, x_{2h+1})`, is counter-clockwise.

use crate::geom::{Vec2, right_normal, unit_from_angle};

/// One quadrilateral of the ladder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mesh {
    /// Mesh number h, 1-based as in the paper (1..M/2−1).
    pub number: usize,
    /// Corner leader indices (0-based), counter-clockwise:
    /// `[2h−1, 2h, 2h+2, 2h+1]` in the paper's 1-based numbering.
    pub corners: [usize; 4],
}

/// Number of meshes of an M-leader ladder: M/2 − 1.
pub fn mesh_count(leader_count: usize) -> usize {
    (leader_count / 2).saturating_sub(1)
}

/// The meshes of an M-leader ladder, in order from the head (h = 1) to the tail.
pub fn ladder_meshes(leader_count: usize) -> Vec<Mesh> {
    (1..=mesh_count(leader_count))
        .map(|h| Mesh { number: h, corners: [2 * h - 2, 2 * h - 1, 2 * h + 1, 2 * h] })
        .collect()
}

/// Rest positions of an M-leader ladder with head centre `head_center`, travel direction
/// `heading_rad` and spacing `spacing_m` (MATH.md §1):
/// `x_{2r−1} = c0 − (r−1) l0 τ + (l0/2) n_R(τ)`, `x_{2r} = c0 − (r−1) l0 τ − (l0/2) n_R(τ)`.
pub fn ladder_rest_positions(leader_count: usize, head_center: Vec2, heading_rad: f64, spacing_m: f64) -> Vec<Vec2> {
    let tau = unit_from_angle(heading_rad);
    let n_r = right_normal(tau);
    let mut out = Vec::with_capacity(leader_count);
    for r in 1..=leader_count / 2 {
        let row = head_center - (r as f64 - 1.0) * spacing_m * tau;
        out.push(row + 0.5 * spacing_m * n_r);
        out.push(row - 0.5 * spacing_m * n_r);
    }
    out
}

/// The time-varying domain S(t) that the leaders define, as layer 3 sees it.
///
/// Implemented by the leader network; test drivers implement it with prescribed motions
/// (see [`DomainView`]). Positions and velocities are world frame, indexed 0..M.
pub trait LeaderDomain {
    /// Leader positions x_k, world frame, metres.
    fn positions_world(&self) -> &[Vec2];
    /// Leader velocities ẋ_k, world frame, m/s.
    fn velocities_world(&self) -> &[Vec2];
    /// The meshes, head first, corners counter-clockwise.
    fn meshes(&self) -> &[Mesh];
    /// The nominal (rest) spacing l0, which sizes the virtual rectangle.
    fn spacing_m(&self) -> f64;
}

/// A borrowed snapshot of a domain: the simplest [`LeaderDomain`].
#[derive(Clone, Copy, Debug)]
pub struct DomainView<'a> {
    /// Leader positions, world frame.
    pub positions_world: &'a [Vec2],
    /// Leader velocities, world frame.
    pub velocities_world: &'a [Vec2],
    /// Meshes (see [`ladder_meshes`]).
    pub meshes: &'a [Mesh],
    /// Rest spacing l0.
    pub spacing_m: f64,
}

impl LeaderDomain for DomainView<'_> {
    fn positions_world(&self) -> &[Vec2] {
        self.positions_world
    }
    fn velocities_world(&self) -> &[Vec2] {
        self.velocities_world
    }
    fn meshes(&self) -> &[Mesh] {
        self.meshes
    }
    fn spacing_m(&self) -> f64 {
        self.spacing_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{is_strictly_convex_ccw, signed_area};

    #[test]
    fn ten_leaders_have_four_ccw_unit_meshes_at_rest() {
        let meshes = ladder_meshes(10);
        assert_eq!(meshes.len(), 4);
        assert_eq!(meshes[0].corners, [0, 1, 3, 2]);
        assert_eq!(meshes[3].corners, [6, 7, 9, 8]);
        for heading in [0.0, 1.0, -2.5] {
            let x = ladder_rest_positions(10, Vec2::new(3.0, -1.0), heading, 1.0);
            for m in &meshes {
                let quad = m.corners.map(|k| x[k]);
                assert!(is_strictly_convex_ccw(&quad));
                assert!((signed_area(&quad) - 1.0).abs() < 1e-12);
            }
            // Leader 1 (index 0) is on the right of the travel direction.
            let tau = unit_from_angle(heading);
            assert!(crate::geom::cross(tau, x[0] - Vec2::new(3.0, -1.0)) < 0.0);
        }
    }
}
