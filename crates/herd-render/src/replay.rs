//! `replay.html`: one self-contained page (inline CSS, JS and data, no network) that animates
//! a recorded run in a `<canvas>`.
//!
//! ## Data encoding
//! The data is embedded as JSON in a `<script type="application/json">` element. Positions
//! are quantised to whole millimetres. Per robot coordinate, frame 0 holds the value, frame 1
//! the difference to frame 0, and every later frame the residual of a constant-velocity
//! prediction, `q_k − (2 q_{k−1} − q_{k−2})`: for smooth motion a few millimetres. Each
//! residual is zig-zag coded in 4-bit units (3 data bits, the 4th says "more follows"), two
//! units per byte (high nibble first), frame after frame, leaders then shown followers, x then
//! y; the bytes are one standard base-64 string (`pos`, decoded with `atob`). A smooth run
//! costs about 0.7 characters per coordinate. Non-finite positions are listed separately
//! (`nan`: pairs of frame and robot index) and hidden by the page; the stream holds the last
//! finite value for them.
//!
//! ## Caps
//! [`ReplayOptions`] bounds the size: at most `max_followers` followers are shown (every k-th
//! one, k fixed for the run), at most `max_frames` frames (every s-th one, the last frame always
//! kept), and `frames × robots ≤ max_positions`, which lowers the frame count further when
//! needed.

use herd_core::Vec2;
use serde::Serialize;

use crate::RenderError;
use crate::model::RunRecording;
use crate::plot::{ladder_edges, ladder_rest_lengths};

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
    /// 1 000 frames, 20 000 followers, 4 000 000 positions (≈ 6 MB for smooth motion).
    fn default() -> Self {
        Self { max_frames: 1000, max_followers: 20_000, max_positions: 4_000_000 }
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
    /// The followed reference path, mm.
    path: Vec<i64>,
    /// Planned path versions: version, planning time (ms), path (mm).
    versions: Vec<Version>,
    /// Per obstacle, the time it was first sensed (ms) or null (never); empty: all known.
    discovered: Vec<Option<i64>>,
    /// Moving obstacles: their offsets (mm) at every embedded frame.
    tracks: Vec<Track>,
    start: Option<[i64; 2]>,
    goal: Option<[i64; 2]>,
    goal_radius: i64,
    edges: Vec<usize>,
    /// Rest length of every edge (mm), or empty without a valid virtual size.
    rest: Vec<i64>,
    /// The Lemma's e*, when given.
    strain_bound: Option<f64>,
    /// Virtual rectangle `(length, width)`, mm.
    virtual_size: [i64; 2],
    /// Frame times, ms.
    t: Vec<i64>,
    /// Every frame's positions, base 64 (see the module docs).
    pos: String,
    /// Reference point per frame, mm, or null.
    reference: Vec<Option<[i64; 2]>>,
    /// `[frame, robot, frame, robot, …]` of non-finite positions.
    nan: Vec<usize>,
    /// Set when the replay stops early, with the reason.
    truncated: Option<String>,
    metrics: Metrics,
}

#[derive(Serialize)]
struct Version {
    v: usize,
    t: i64,
    path: Vec<i64>,
}

#[derive(Serialize)]
struct Track {
    obstacle: usize,
    /// `[dx, dy]` per embedded frame, mm.
    d: Vec<i64>,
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

/// Residuals in the 4-bit zig-zag code, two units per byte, high nibble first.
#[derive(Default)]
struct NibbleStream {
    bytes: Vec<u8>,
    half: bool,
}

impl NibbleStream {
    fn push_unit(&mut self, unit: u8) {
        if self.half {
            if let Some(last) = self.bytes.last_mut() {
                *last |= unit;
            }
        } else {
            self.bytes.push(unit << 4);
        }
        self.half = !self.half;
    }

    /// Appends `v`: zig-zag, then 3 bits per unit, low bits first, bit 3 = more follows.
    fn push(&mut self, v: i64) {
        let mut z = ((v << 1) ^ (v >> 63)) as u64;
        loop {
            let unit = (z & 7) as u8;
            z >>= 3;
            if z == 0 {
                self.push_unit(unit);
                break;
            }
            self.push_unit(unit | 8);
        }
    }
}

/// Decodes a nibble stream (used by the tests; the page has the same in JS).
#[cfg(test)]
fn decode_nibbles(bytes: &[u8]) -> Vec<i64> {
    let mut out = Vec::new();
    let (mut z, mut shift) = (0u64, 0u32);
    for unit in bytes.iter().flat_map(|b| [b >> 4, b & 15]) {
        z |= u64::from(unit & 7) << shift;
        if unit & 8 != 0 {
            shift += 3;
        } else {
            out.push(((z >> 1) as i64) ^ -((z & 1) as i64));
            z = 0;
            shift = 0;
        }
    }
    out
}

/// Standard base 64 with padding (what `atob` reads).
fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let n =
            (u32::from(c[0]) << 16) | (u32::from(*c.get(1).unwrap_or(&0)) << 8) | u32::from(*c.get(2).unwrap_or(&0));
        for (k, shift) in [18, 12, 6, 0].into_iter().enumerate() {
            out.push(if k <= c.len() { A[(n >> shift) as usize & 63] as char } else { '=' });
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

    // Per coordinate: the last two values (for the prediction).
    let mut prev = vec![[0i64; 2]; 2 * robots];
    let mut stream = NibbleStream::default();
    let mut t = Vec::with_capacity(picked.len());
    let mut reference = Vec::with_capacity(picked.len());
    let mut nan = Vec::new();
    let mut truncated = None;
    let mut embedded = Vec::with_capacity(picked.len());
    for (out_idx, &fi) in picked.iter().enumerate() {
        let f = &rec.frames[fi];
        let robot_points = f.leaders.iter().chain(shown.iter().map(|&i| &f.followers[i]));
        let nan_before = nan.len();
        let mark = (stream.bytes.len(), stream.half);
        for (r, p) in robot_points.enumerate() {
            let q = mm_pt(p).unwrap_or_else(|| {
                nan.push(out_idx);
                nan.push(r);
                [prev[2 * r][0], prev[2 * r + 1][0]]
            });
            for (c, value) in q.into_iter().enumerate() {
                let [p1, p2] = prev[2 * r + c];
                let predicted = match out_idx {
                    0 => 0,
                    1 => p1,
                    _ => 2 * p1 - p2,
                };
                stream.push(value - predicted);
                prev[2 * r + c] = [value, p1];
            }
        }
        if nan.len() / 2 > MAX_NAN_ENTRIES {
            nan.truncate(nan_before);
            stream.bytes.truncate(mark.0);
            stream.half = mark.1;
            if let Some(last) = stream.bytes.last_mut().filter(|_| mark.1) {
                *last &= 0xf0;
            }
            truncated = Some(format!("replay ends at t = {:.2} s: too many non-finite positions after it", f.t_s));
            break;
        }
        t.push(mm(f.t_s).unwrap_or(0));
        reference.push(f.reference_point.as_ref().and_then(mm_pt));
        embedded.push(f.t_s);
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
        version: 2,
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
        versions: scene
            .path_versions
            .iter()
            .map(|v| Version { v: v.version, t: mm(v.planned_at_s).unwrap_or(0), path: flat_mm(&v.path) })
            .collect(),
        discovered: scene.obstacle_discovered_s.iter().map(|d| d.and_then(mm)).collect(),
        tracks: rec
            .obstacle_tracks
            .iter()
            .map(|tr| Track {
                obstacle: tr.obstacle,
                d: embedded.iter().flat_map(|&t| mm_pt(&tr.offset_at(t)).unwrap_or([0, 0])).collect(),
            })
            .collect(),
        start: mm_pt(&scene.start),
        goal: mm_pt(&scene.goal),
        goal_radius: mm(scene.goal_radius_m).filter(|&r| r > 0).unwrap_or(0),
        edges: ladder_edges(rec.leader_count).into_iter().flat_map(|(a, b)| [a, b]).collect(),
        rest: rec
            .rest_lengths()
            .map(|r| ladder_rest_lengths(rec.leader_count, r).into_iter().filter_map(mm).collect())
            .unwrap_or_default(),
        strain_bound: rec.strain_bound,
        virtual_size: [mm(rec.virtual_size.0).unwrap_or(0), mm(rec.virtual_size.1).unwrap_or(0)],
        t,
        pos: base64(&stream.bytes),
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
    fn nibble_code_round_trips_and_small_residuals_cost_half_a_byte() {
        let values = [0, 1, -1, 3, -4, 4, 31, 32, -33, 50, -50, 1000, -123_456, 987_654_321, i64::MAX / 4];
        let mut s = NibbleStream::default();
        for v in values {
            s.push(v);
        }
        s.push(0); // pads the last byte the way the page reads it (a trailing 0 unit)
        assert_eq!(&decode_nibbles(&s.bytes)[..values.len()], values);
        let mut s = NibbleStream::default();
        for v in [0, -4, 3, 1] {
            s.push(v);
        }
        assert_eq!(s.bytes.len(), 2, "four residuals in [-4, 3] fit in two bytes");
    }

    #[test]
    fn base64_matches_the_standard_alphabet_with_padding() {
        assert_eq!(base64(b""), "");
        assert_eq!(base64(b"f"), "Zg==");
        assert_eq!(base64(b"fo"), "Zm8=");
        assert_eq!(base64(b"foo"), "Zm9v");
        assert_eq!(base64(&[0xfb, 0xff]), "+/8=");
    }

    fn decode_base64(s: &str) -> Vec<u8> {
        const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let digits: Vec<u32> =
            s.bytes().filter(|&b| b != b'=').map(|b| A.iter().position(|&a| a == b).unwrap() as u32).collect();
        let mut out = Vec::new();
        for c in digits.chunks(4) {
            let n = c.iter().enumerate().fold(0u32, |n, (k, d)| n | (d << (18 - 6 * k)));
            out.extend(n.to_be_bytes()[1..c.len()].iter());
        }
        out
    }

    /// The positions of every embedded frame, mm, decoded as the page does.
    pub(crate) fn decode_positions(data: &serde_json::Value, robots: usize) -> Vec<Vec<i64>> {
        let frames = data["t"].as_array().unwrap().len();
        let residuals = decode_nibbles(&decode_base64(data["pos"].as_str().unwrap()));
        assert!(residuals.len() >= frames * 2 * robots && residuals.len() <= frames * 2 * robots + 1);
        let mut out: Vec<Vec<i64>> = Vec::with_capacity(frames);
        for k in 0..frames {
            let row = (0..2 * robots)
                .map(|c| {
                    let r = residuals[k * 2 * robots + c];
                    match k {
                        0 => r,
                        1 => out[0][c] + r,
                        _ => 2 * out[k - 1][c] - out[k - 2][c] + r,
                    }
                })
                .collect();
            out.push(row);
        }
        out
    }

    fn embedded(html: &str) -> serde_json::Value {
        let start = html.find("id=\"replay-data\">").unwrap() + "id=\"replay-data\">".len();
        let end = start + html[start..].find("</script>").unwrap();
        serde_json::from_str(&html[start..end]).unwrap()
    }

    #[test]
    fn replay_embeds_decodable_positions_of_every_frame() {
        let rec = synthetic_recording(30, 0.1, 12);
        let v = embedded(&render_replay_html(&rec, &ReplayOptions::default()).unwrap());
        let robots = rec.leader_count + 12;
        let pos = decode_positions(&v, robots);
        assert_eq!(pos.len(), 30);
        for (k, row) in pos.iter().enumerate() {
            let f = &rec.frames[k];
            assert_eq!(row[0], (f.leaders[0].x * 1000.0).round() as i64);
            assert_eq!(row[2 * robots - 1], (f.followers[11].y * 1000.0).round() as i64);
        }
    }

    #[test]
    fn replay_embeds_versions_discovery_tracks_and_strain_data() {
        let rec = crate::synthetic::synthetic_online_recording(21, 0.5, 4);
        let v = embedded(&render_replay_html(&rec, &ReplayOptions::default()).unwrap());
        assert_eq!(v["versions"].as_array().unwrap().len(), 3);
        assert_eq!(v["versions"][1]["t"], 3333);
        assert_eq!(v["discovered"], serde_json::json!([0, 9000, 2000, null, 12000, 0]));
        let d = v["tracks"][0]["d"].as_array().unwrap();
        assert_eq!((v["tracks"][0]["obstacle"].as_u64(), d.len()), (Some(5), 2 * 21));
        assert_eq!((d[2 * 20].as_i64(), d[2 * 20 + 1].as_i64()), (Some(3000), Some(0)), "0.3 m/s for 10 s");
        assert_eq!(v["rest"].as_array().unwrap().len(), v["edges"].as_array().unwrap().len() / 2);
        assert_eq!(v["rest"][0], 1000);
        assert_eq!(v["rest"][5], 1000);
        assert_eq!(v["rest"][7], 1414);
        assert!((v["strain_bound"].as_f64().unwrap() - 0.171573).abs() < 1e-6);
        assert_eq!(v["virtual_size"], serde_json::json!([4000, 1000]));
    }

    #[test]
    fn caps_subsample_frames_and_followers_but_keep_the_last_frame() {
        let rec = synthetic_recording(101, 0.05, 40);
        let opts = ReplayOptions { max_frames: 1000, max_followers: 10, max_positions: 700 };
        let v = embedded(&render_replay_html(&rec, &opts).unwrap());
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
