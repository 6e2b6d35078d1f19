//! A synthetic, deterministic [`RunRecording`] for examples, tests and demos: a 10-leader
//! ladder that follows a sine-shaped path between obstacles while its followers settle onto
//! a grid of the virtual rectangle. It is not a simulation (no dynamics): it only exercises
//! every renderer with plausible data.
//!
//! Not part of the public API: the unit tests of this crate compile it as a module, the
//! integration tests and the example include it with `#[path = "../src/synthetic.rs"]`.
#![allow(dead_code)]

use herd_core::{Aabb2, Obstacle, ObstacleShape, Vec2, World, geom::right_normal};

use herd_render::{MetricsSample, ObstacleTrack, PathVersion, RunRecording, Scene, VirtualSnapshot};

/// Leaders of the synthetic ladder.
const LEADERS: usize = 10;
/// Rest spacing l0 = ℓ = W, metres.
const SPACING_M: f64 = 1.0;
/// Path amplitude, metres.
const AMPLITUDE_M: f64 = 1.5;

fn path_y(x: f64) -> f64 {
    AMPLITUDE_M * (std::f64::consts::PI * x / 9.0).sin()
}

fn path_slope(x: f64) -> f64 {
    AMPLITUDE_M * std::f64::consts::PI / 9.0 * (std::f64::consts::PI * x / 9.0).cos()
}

/// A number in [−0.5, 0.5) from an index (splitmix64), for reproducible jitter.
fn jitter(i: u64) -> f64 {
    let mut z = i.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64 - 0.5
}

/// The synthetic world: bounds [−2, 22] × [−5, 5] m and four obstacles beside the path.
pub fn synthetic_world() -> World {
    let shapes = [
        ObstacleShape::Circle { center: Vec2::new(4.5, 3.3), radius: 0.7 },
        ObstacleShape::Circle { center: Vec2::new(13.5, -3.2), radius: 0.8 },
        ObstacleShape::Rectangle {
            center: Vec2::new(9.0, -1.6),
            half_extents: Vec2::new(0.8, 0.35),
            rotation_rad: 0.3,
        },
        ObstacleShape::Polygon { points: vec![Vec2::new(17.0, 1.0), Vec2::new(19.0, 1.4), Vec2::new(18.0, 2.6)] },
    ];
    let obstacles = shapes.into_iter().filter_map(|s| Obstacle::new(s).ok()).collect();
    World::new(Aabb2::new(Vec2::new(-2.0, -5.0), Vec2::new(22.0, 5.0)), obstacles)
        .expect("the synthetic bounds are a valid box")
}

/// Leader positions with the head centre at abscissa `head_x`, slightly breathing with `t_s`.
fn ladder_at(head_x: f64, t_s: f64) -> Vec<Vec2> {
    let mut x = Vec::with_capacity(LEADERS);
    for r in 0..LEADERS / 2 {
        let xr = head_x - r as f64 * SPACING_M;
        let c = Vec2::new(xr, path_y(xr));
        let tau = Vec2::new(1.0, path_slope(xr)).normalize();
        let half_width = 0.5 * SPACING_M * (1.0 - 0.08 * (1.3 * t_s + r as f64).sin());
        x.push(c + half_width * right_normal(tau)); // leader 2r+1: right rail
        x.push(c - half_width * right_normal(tau)); // leader 2r+2: left rail
    }
    x
}

/// Bilinear map of a virtual point `(u, v)` into the ladder (v = W on the right rail).
fn world_from_virtual(leaders: &[Vec2], uv: Vec2) -> Vec2 {
    let meshes = LEADERS / 2 - 1;
    let s = (uv.x / SPACING_M).clamp(0.0, meshes as f64);
    let h = (s.floor() as usize).min(meshes - 1);
    let a = s - h as f64;
    let b = (uv.y / SPACING_M).clamp(0.0, 1.0);
    let row = |r: usize| b * leaders[2 * r] + (1.0 - b) * leaders[2 * r + 1];
    (1.0 - a) * row(h) + a * row(h + 1)
}

/// Sutherland–Hodgman clip of a convex polygon to the half-plane closer to `p` than to `q`.
fn clip_closer(poly: &[Vec2], p: Vec2, q: Vec2) -> Vec<Vec2> {
    let n = q - p;
    let mid = 0.5 * (p + q);
    let side = |x: &Vec2| (x - mid).dot(&n);
    let mut out = Vec::with_capacity(poly.len() + 1);
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (sa, sb) = (side(&a), side(&b));
        if sa <= 0.0 {
            out.push(a);
        }
        if (sa < 0.0 && sb > 0.0) || (sa > 0.0 && sb < 0.0) {
            out.push(a + (b - a) * (sa / (sa - sb)));
        }
    }
    out
}

/// Voronoi cells of `generators` clipped to `[0, length] × [0, width]` (brute force with a
/// neighbourhood cut-off of `reach`: for the near-grid generators made here).
fn voronoi_cells(generators: &[Vec2], length: f64, width: f64, reach: f64) -> Vec<Vec<Vec2>> {
    let rect = vec![Vec2::new(0.0, 0.0), Vec2::new(length, 0.0), Vec2::new(length, width), Vec2::new(0.0, width)];
    generators
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let mut cell = rect.clone();
            for (j, &q) in generators.iter().enumerate() {
                if i != j && (q - p).norm() < reach && !cell.is_empty() {
                    cell = clip_closer(&cell, p, q);
                }
            }
            cell
        })
        .collect()
}

/// A recording of `frames` frames `dt_s` apart with `followers` followers.
///
/// The head travels from x = 5.5 m to x = 19.5 m along `y = 1.5 sin(πx/9)`; followers start
/// jittered around a grid of the virtual rectangle and settle onto it (E_c decays like
/// e^{−t/2}). The final virtual snapshot holds exact Voronoi cells.
pub fn synthetic_recording(frames: usize, dt_s: f64, followers: usize) -> RunRecording {
    let world = synthetic_world();
    let path: Vec<Vec2> = (0..=210).map(|i| 0.1 * i as f64).map(|x| Vec2::new(x, path_y(x))).collect();
    let scene = Scene::from_world(&world, 0.5, path, Vec2::new(0.0, 0.0), Vec2::new(20.5, path_y(20.5)), 0.6);
    let meshes = LEADERS / 2 - 1;
    let (length, width) = (meshes as f64 * SPACING_M, SPACING_M);
    let mut rec = RunRecording::new("synthetic", scene, LEADERS, followers, (length, width), frames);

    // Followers: grid generators ny rows × nx columns, plus a decaying jitter.
    let ny = ((followers as f64 * width / length).sqrt().round() as usize).max(1);
    let nx = followers.div_ceil(ny).max(1);
    let (cw, ch) = (length / nx as f64, width / ny as f64);
    let grid: Vec<Vec2> =
        (0..followers).map(|i| Vec2::new((((i / ny) as f64) + 0.5) * cw, (((i % ny) as f64) + 0.5) * ch)).collect();
    let offsets: Vec<Vec2> = (0..followers)
        .map(|i| Vec2::new(0.6 * cw * jitter(2 * i as u64), 0.6 * ch * jitter(2 * i as u64 + 1)))
        .collect();
    let uv_at = |t: f64| -> Vec<Vec2> {
        let k = (-t / 2.0).exp();
        grid.iter().zip(&offsets).map(|(g, o)| g + k * o).collect()
    };

    let duration = dt_s * frames.saturating_sub(1) as f64;
    let mut followers_world = Vec::with_capacity(followers);
    for f in 0..frames {
        let t = f as f64 * dt_s;
        let progress = if duration > 0.0 { t / duration } else { 0.0 };
        let head_x = 5.5 + 14.0 * progress;
        let leaders = ladder_at(head_x, t);
        followers_world.clear();
        followers_world.extend(uv_at(t).into_iter().map(|uv| world_from_virtual(&leaders, uv)));
        let reference = Vec2::new(head_x + 0.15, path_y(head_x + 0.15));
        rec.push_frame(t, &leaders, &followers_world, Some(reference));
        let coverage = (-t / 2.0).exp() * offsets.iter().map(|o| o.norm()).sum::<f64>();
        let clearance = leaders.iter().map(|&p| world.distance(p)).fold(f64::INFINITY, f64::min);
        rec.push_metrics(MetricsSample {
            t_s: t,
            tracking_error_m: 0.02 + 0.12 * (0.7 * t).sin().abs() * (-t / 12.0).exp(),
            coverage_error: coverage,
            max_strain: 0.08 * (1.3 * t).sin().abs(),
            min_clearance_m: if clearance.is_finite() { clearance } else { 10.0 },
            followers_outside: 0,
        });
    }
    if frames > 0 {
        let t_end = duration;
        let uv = uv_at(t_end);
        let reach = 3.0 * cw.max(ch);
        let cells = voronoi_cells(&uv, length, width, reach);
        rec.final_virtual = Some(VirtualSnapshot { t_s: t_end, followers_uv: uv, cells });
    }
    rec
}

/// The non-convex U-shaped obstacle of [`synthetic_online_recording`] (counter-clockwise;
/// its notch `[11, 12] × [2.4, 3.6]` opens downwards).
pub const U_SHAPE: [(f64, f64); 8] =
    [(10.0, 2.4), (11.0, 2.4), (11.0, 3.6), (12.0, 3.6), (12.0, 2.4), (13.0, 2.4), (13.0, 4.2), (10.0, 4.2)];

/// The speed of the moving obstacle of [`synthetic_online_recording`], m/s along x.
pub const MOVER_SPEED_MPS: f64 = 0.3;

/// [`synthetic_recording`] as if planned online in a partly unknown world with traffic: two
/// more obstacles (5: the non-convex [`U_SHAPE`], 6: a disc of radius 0.5 starting at
/// (6, −3.8) and moving along +x at [`MOVER_SPEED_MPS`]); discovery times 0 → 0 s, 1 → 9 s,
/// 2 → 2 s, 3 → never, 4 → 12 s, 5 → 0 s; three path versions (planned at 0, ⅓ and ⅔ of the
/// run, each bent 0.3 m further down after its planning point); and the Lemma's e*.
pub fn synthetic_online_recording(frames: usize, dt_s: f64, followers: usize) -> RunRecording {
    let mut rec = synthetic_recording(frames, dt_s, followers);
    let u: Vec<Vec2> = U_SHAPE.iter().map(|&(x, y)| Vec2::new(x, y)).collect();
    let mover = ObstacleShape::Circle { center: Vec2::new(6.0, -3.8), radius: 0.5 };
    let mut obstacles: Vec<Obstacle> = synthetic_world().obstacles().to_vec();
    obstacles.push(Obstacle::new(ObstacleShape::Polygon { points: u }).expect("a simple polygon"));
    obstacles.push(Obstacle::new(mover).expect("a disc"));
    let world = World::new(rec.scene.bounds, obstacles).expect("valid bounds");
    let old = rec.scene.clone();
    rec.scene = Scene::from_world(&world, 0.5, old.reference_path, old.start, old.goal, old.goal_radius_m);
    rec.scene.obstacle_discovered_s = vec![Some(0.0), Some(9.0), Some(2.0), None, Some(12.0), Some(0.0)];
    let duration = dt_s * frames.saturating_sub(1) as f64;
    rec.scene.path_versions = (0..3)
        .map(|v| {
            let planned_at_s = duration * v as f64 / 3.0;
            let from_x = 5.5 + 14.0 * v as f64 / 3.0;
            let path = rec
                .scene
                .reference_path
                .iter()
                .map(|p| if v > 0 && p.x > from_x { Vec2::new(p.x, p.y - 0.3 * v as f64) } else { *p })
                .collect();
            PathVersion { version: v, planned_at_s, path }
        })
        .collect();
    let offsets = rec.frames.iter().map(|f| (f.t_s, Vec2::new(MOVER_SPEED_MPS * f.t_s, 0.0))).collect();
    rec.obstacle_tracks = vec![ObstacleTrack { obstacle: 5, offsets }];
    rec.strain_bound = Some(3.0 - 2.0 * std::f64::consts::SQRT_2);
    rec
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn synthetic_cells_tile_the_virtual_rectangle() {
        let rec = synthetic_recording(20, 0.1, 37);
        rec.validate().unwrap();
        let snap = rec.final_virtual.as_ref().unwrap();
        let area: f64 = snap.cells.iter().map(|c| herd_core::geom::signed_area(c)).sum();
        let (l, w) = rec.virtual_size;
        approx::assert_relative_eq!(area, l * w, epsilon = 1e-9);
        // Every generator lies in its own cell's bounding box.
        for (p, c) in snap.followers_uv.iter().zip(&snap.cells) {
            let (lo, hi) =
                c.iter().fold((Vec2::repeat(f64::INFINITY), Vec2::repeat(f64::NEG_INFINITY)), |(lo, hi), q| {
                    (lo.inf(q), hi.sup(q))
                });
            assert!(p.x >= lo.x - 1e-12 && p.x <= hi.x + 1e-12 && p.y >= lo.y - 1e-12 && p.y <= hi.y + 1e-12);
        }
    }

    #[test]
    fn synthetic_meshes_stay_ccw_convex() {
        let rec = synthetic_recording(50, 0.2, 5);
        for f in &rec.frames {
            for m in herd_core::ladder_meshes(rec.leader_count) {
                let quad = m.corners.map(|k| f.leaders[k]);
                assert!(herd_core::geom::is_strictly_convex_ccw(&quad), "t = {}", f.t_s);
            }
        }
    }
}
