//! `replay.html`: one self-contained page (inline CSS, JS and data, no network) that animates
//! a recorded run in a `<canvas>`.
//!
//! ## Data encoding
//! The data is embedded as JSON in a `<script type="application/json">` element. Positions
//! are rounded to whole millimetres. Per robot coordinate, frame 0 holds the value and every
//! later frame the difference to the previous frame; each frame's integers are written as one
//! string in a variable-length base-64 code (zig-zag sign, 5 data bits per character, the
//! 6th bit says "more follows", alphabet `A–Z a–z 0–9 - _`), so a typical 0.05 s step costs
//! about two characters per coordinate. Non-finite positions are listed separately (`nan`:
//! pairs of frame and robot index) and hidden by the page; the delta stream holds the last
//! finite value for them.
//!
//! ## Caps
//! [`ReplayOptions`] bounds the size: at most `max_followers` followers are shown (every k-th
//! one, k fixed for the run), at most `max_frames` frames (every s-th one, the last frame always
//! kept), and `frames × robots ≤ max_positions`, which lowers the frame count further when
//! needed. With the defaults 800 frames × 2 000 followers stay below about 8 MB.

use herd_core::Vec2;
use serde::Serialize;

use crate::RenderError;
use crate::model::RunRecording;
use crate::plot::ladder_edges;

/// The page template; `__TITLE__` and `__DATA__` are replaced.
const TEMPLATE: &str = include_str!("replay_template.html");

/// Stop recording non-finite positions past this many (the replay ends there).
const MAX_NAN_ENTRIES: usize = 200_000;

/// Size caps of the replay page.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReplayOptions {
    /// Most frames embedded (the frames are subsampled evenly, the last one is kept). ≥ 2.
    pub max_frames: usize,
    /// Most followers shown (every k-th follower).
    pub max_followers: usize,
    /// Most robot positions embedded in total, frames × (leaders + shown followers).
    pub max_positions: usize,
}

impl Default for ReplayOptions {
    /// 1 000 frames, 5 000 followers, 2 000 000 positions (≈ 8 MB at two characters per
    /// coordinate).
    fn default() -> Self {
        Self { max_frames: 1000, max_followers: 5000, max_positions: 2_000_000 }
    }
}

#[derive(Serialize)]
struct ReplayData<'a> {
    version: u32,
    name: &'a str,
    leader_count: usize,
    follower_total: usize,
    follower_stride: usize,
    follower_shown: usize,
    frames_total: usize,
    frame_stride: usize,
    /// Leader radius for drawing, mm.
    leader_radius: i64,
    bounds: [i64; 4],
    obstacles: Vec<Vec<i64>>,
    inflated: Vec<Vec<i64>>,
    path: Vec<i64>,
    start: Option<[i64; 2]>,
    goal: Option<[i64; 2]>,
    goal_radius: i64,
    edges: Vec<usize>,
    /// Frame times, ms.
    t: Vec<i64>,
    /// Per frame, the encoded positions of leaders then shown followers (see module docs).
    pos: Vec<String>,
    /// Reference point per frame, mm, or null.
    reference: Vec<Option<[i64; 2]>>,
    /// `[frame, robot, frame, robot, …]` of non-finite positions.
    nan: Vec<usize>,
    /// Set when the replay stops early, with the reason.
    truncated: Option<String>,
    metrics: Metrics,
}

#[derive(Serialize, Default)]
struct Metrics {
    /// ms
    t: Vec<i64>,
    tracking_error_m: Vec<Option<f64>>,
    coverage_error: Vec<Option<f64>>,
    max_strain: Vec<Option<f64>>,
    min_clearance_m: Vec<Option<f64>>,
    followers_outside: Vec<usize>,
}

/// Metres → whole millimetres; `None` when not finite or absurdly large.
fn mm(v: f64) -> Option<i64> {
    let r = (v * 1000.0).round();
    (r.is_finite() && r.abs() < 1e15).then_some(r as i64)
}

fn mm_pt(p: &Vec2) -> Option<[i64; 2]> {
    Some([mm(p.x)?, mm(p.y)?])
}

fn flat_mm(points: &[Vec2]) -> Vec<i64> {
    points.iter().filter_map(mm_pt).flatten().collect()
}

/// Rounds to 5 significant digits (keeps the JSON short; `None` for non-finite).
fn sig5(v: f64) -> Option<f64> {
    if !v.is_finite() {
        return None;
    }
    if v == 0.0 {
        return Some(0.0);
    }
    let digits = 4 - v.abs().log10().floor() as i32;
    let scale = 10f64.powi(digits.clamp(-300, 300));
    Some((v * scale).round() / scale)
}

/// The base-64 alphabet of the varint code (JSON- and HTML-safe).
const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

/// Appends `v` in the zig-zag base-64 varint code.
fn push_varint(out: &mut String, v: i64) {
    let mut z = ((v << 1) ^ (v >> 63)) as u64;
    loop {
        let chunk = (z & 0x1f) as usize;
        z >>= 5;
        if z == 0 {
            out.push(ALPHABET[chunk] as char);
            break;
        }
        out.push(ALPHABET[chunk | 0x20] as char);
    }
}

/// Decodes a string of the varint code (used by the tests; the page has the same in JS).
#[cfg(test)]
fn decode_varints(s: &str) -> Vec<i64> {
    let mut out = Vec::new();
    let (mut z, mut shift) = (0u64, 0u32);
    for b in s.bytes() {
        let d = ALPHABET.iter().position(|&a| a == b).unwrap() as u64;
        z |= (d & 0x1f) << shift;
        if d & 0x20 != 0 {
            shift += 5;
        } else {
            out.push(((z >> 1) as i64) ^ -((z & 1) as i64));
            z = 0;
            shift = 0;
        }
    }
    out
}

/// Indices `0, s, 2s, …` below `n`, plus `n − 1`.
fn strided(n: usize, stride: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).step_by(stride.max(1)).collect();
    if n > 0 && v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

/// Builds the self-contained replay page for a recording.
///
/// Errors on a recording that fails [`RunRecording::validate`], and when the first frame has
/// no finite leader position at all. Zero followers, one frame and missing metrics are fine.
pub fn render_replay_html(rec: &RunRecording, opts: &ReplayOptions) -> Result<String, RenderError> {
    rec.validate()?;
    if !rec.frames[0].leaders.iter().any(|p| p.x.is_finite() && p.y.is_finite()) {
        return Err(RenderError::NoFiniteData { what: "the leaders of the first frame" });
    }
    let follower_stride =
        if rec.follower_count == 0 { 1 } else { rec.follower_count.div_ceil(opts.max_followers.max(1)) };
    let shown: Vec<usize> = (0..rec.follower_count).step_by(follower_stride).collect();
    let robots = rec.leader_count + shown.len();
    let max_frames = opts.max_frames.max(2).min(opts.max_positions / robots.max(1)).max(2);
    let n = rec.frames.len();
    let frame_stride = n.div_ceil(max_frames).max(1);
    let picked = strided(n, frame_stride);

    let mut prev = vec![0i64; 2 * robots];
    let mut pos = Vec::with_capacity(picked.len());
    let mut t = Vec::with_capacity(picked.len());
    let mut reference = Vec::with_capacity(picked.len());
    let mut nan = Vec::new();
    let mut truncated = None;
    let mut buf = String::new();
    for (out_idx, &fi) in picked.iter().enumerate() {
        let f = &rec.frames[fi];
        let robot_points = f.leaders.iter().chain(shown.iter().map(|&i| &f.followers[i]));
        let nan_before = nan.len();
        buf.clear();
        for (r, p) in robot_points.enumerate() {
            match mm_pt(p) {
                Some(q) => {
                    push_varint(&mut buf, q[0] - prev[2 * r]);
                    push_varint(&mut buf, q[1] - prev[2 * r + 1]);
                    prev[2 * r] = q[0];
                    prev[2 * r + 1] = q[1];
                }
                None => {
                    push_varint(&mut buf, 0);
                    push_varint(&mut buf, 0);
                    nan.push(out_idx);
                    nan.push(r);
                }
            }
        }
        if nan.len() / 2 > MAX_NAN_ENTRIES {
            nan.truncate(nan_before);
            truncated = Some(format!("replay ends at t = {:.2} s: too many non-finite positions after it", f.t_s));
            break;
        }
        pos.push(buf.clone());
        t.push(mm(f.t_s).unwrap_or(0));
        reference.push(f.reference_point.as_ref().and_then(mm_pt));
    }

    let mut metrics = Metrics::default();
    for m in &rec.metrics {
        metrics.t.push(mm(m.t_s).unwrap_or(0));
        metrics.tracking_error_m.push(sig5(m.tracking_error_m));
        metrics.coverage_error.push(sig5(m.coverage_error));
        metrics.max_strain.push(sig5(m.max_strain));
        metrics.min_clearance_m.push(sig5(m.min_clearance_m));
        metrics.followers_outside.push(m.followers_outside);
    }

    let scene = &rec.scene;
    let b = scene.bounds;
    let meshes = herd_core::mesh_count(rec.leader_count).max(1);
    let ell = rec.virtual_size.0 / meshes as f64;
    let leader_radius = mm(0.08 * ell).filter(|&r| r > 0).unwrap_or(0);
    let data = ReplayData {
        version: 1,
        name: &rec.name,
        leader_count: rec.leader_count,
        follower_total: rec.follower_count,
        follower_stride,
        follower_shown: shown.len(),
        frames_total: n,
        frame_stride,
        leader_radius,
        bounds: [
            mm(b.min.x).unwrap_or(0),
            mm(b.min.y).unwrap_or(0),
            mm(b.max.x).unwrap_or(1000),
            mm(b.max.y).unwrap_or(1000),
        ],
        obstacles: scene.obstacles.iter().map(|o| flat_mm(o)).collect(),
        inflated: scene.inflated_obstacles.iter().map(|o| flat_mm(o)).collect(),
        path: flat_mm(&scene.reference_path),
        start: mm_pt(&scene.start),
        goal: mm_pt(&scene.goal),
        goal_radius: mm(scene.goal_radius_m).filter(|&r| r > 0).unwrap_or(0),
        edges: ladder_edges(rec.leader_count).into_iter().flat_map(|(a, b)| [a, b]).collect(),
        t,
        pos,
        reference,
        nan,
        truncated,
        metrics,
    };
    let json = serde_json::to_string(&data)?;
    // Keep the JSON inert inside <script>: no "</script>", no "<!--".
    let json = json.replace('<', "\\u003c").replace('>', "\\u003e").replace('&', "\\u0026");
    // Split first, so that a name containing a placeholder cannot move the data.
    let (head, tail) = TEMPLATE.split_once("__DATA__").expect("the template holds the __DATA__ placeholder");
    let mut page = head.replace("__TITLE__", &html_escape(&rec.name));
    page.reserve(json.len() + tail.len());
    page.push_str(&json);
    page.push_str(tail);
    Ok(page)
}

fn html_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::synthetic_recording;

    #[test]
    fn varint_code_round_trips() {
        let values = [0, 1, -1, 15, -16, 16, 31, 32, -33, 50, -50, 1000, -123_456, 987_654_321, i64::MAX / 4];
        let mut s = String::new();
        for v in values {
            push_varint(&mut s, v);
        }
        assert_eq!(decode_varints(&s), values);
        // Small steps cost one character, a 5 cm step two.
        let mut s = String::new();
        push_varint(&mut s, -7);
        assert_eq!(s.len(), 1);
        s.clear();
        push_varint(&mut s, 50);
        assert_eq!(s.len(), 2);
    }

    #[test]
    fn replay_embeds_decodable_positions_of_every_frame() {
        let rec = synthetic_recording(30, 0.1, 12);
        let html = render_replay_html(&rec, &ReplayOptions::default()).unwrap();
        let start = html.find("id=\"replay-data\">").unwrap() + "id=\"replay-data\">".len();
        let end = start + html[start..].find("</script>").unwrap();
        let v: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
        let pos = v["pos"].as_array().unwrap();
        assert_eq!(pos.len(), 30);
        let robots = rec.leader_count + 12;
        let mut acc = vec![0i64; 2 * robots];
        for (k, s) in pos.iter().enumerate() {
            let d = decode_varints(s.as_str().unwrap());
            assert_eq!(d.len(), 2 * robots);
            for (a, x) in acc.iter_mut().zip(d) {
                *a += x;
            }
            let f = &rec.frames[k];
            assert_eq!(acc[0], (f.leaders[0].x * 1000.0).round() as i64);
            let last = f.followers[11];
            assert_eq!(acc[2 * robots - 1], (last.y * 1000.0).round() as i64);
        }
    }

    #[test]
    fn caps_subsample_frames_and_followers_but_keep_the_last_frame() {
        let rec = synthetic_recording(101, 0.05, 40);
        let opts = ReplayOptions { max_frames: 1000, max_followers: 10, max_positions: 700 };
        let html = render_replay_html(&rec, &opts).unwrap();
        let start = html.find("id=\"replay-data\">").unwrap() + "id=\"replay-data\">".len();
        let end = start + html[start..].find("</script>").unwrap();
        let v: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
        assert_eq!(v["follower_stride"], 4);
        assert_eq!(v["follower_shown"], 10);
        // 10 leaders + 10 followers = 20 robots, 700 positions → 35 frames → stride 3.
        assert_eq!(v["frame_stride"], 3);
        let t = v["t"].as_array().unwrap();
        assert_eq!(t.last().unwrap().as_i64().unwrap(), 5000);
        assert_eq!(t.len(), 35);
    }

    #[test]
    fn non_finite_positions_are_listed_not_fatal() {
        let mut rec = synthetic_recording(5, 0.1, 3);
        rec.frames[2].followers[1].x = f64::NAN;
        rec.frames[3].leaders[4].y = f64::INFINITY;
        rec.metrics[1].coverage_error = f64::NAN;
        let html = render_replay_html(&rec, &ReplayOptions::default()).unwrap();
        // follower 1 is robot 10 + 1 = 11; leader 5 is robot 4.
        assert!(html.contains("\"nan\":[2,11,3,4]"), "{}", &html[html.find("\"nan\"").unwrap()..][..40]);
        assert!(html.contains("\"coverage_error\":[") && html.contains("null"));
        rec.frames[0].leaders.iter_mut().for_each(|p| p.x = f64::NAN);
        assert!(matches!(render_replay_html(&rec, &ReplayOptions::default()), Err(RenderError::NoFiniteData { .. })));
    }

    #[test]
    fn name_cannot_break_out_of_the_page() {
        let mut rec = synthetic_recording(3, 0.1, 2);
        rec.name = "</script><script>alert(1)</script> & \"x\"".into();
        let html = render_replay_html(&rec, &ReplayOptions::default()).unwrap();
        assert_eq!(html.matches("</script>").count(), 2, "only the page's own two script elements close");
        assert!(html.contains("&lt;/script&gt;"));
    }

    #[test]
    fn sig5_rounds_to_five_significant_digits() {
        assert_eq!(sig5(0.123456789), Some(0.12346));
        assert_eq!(sig5(12345.678), Some(12346.0));
        assert_eq!(sig5(f64::NAN), None);
        assert_eq!(sig5(0.0), Some(0.0));
    }
}
