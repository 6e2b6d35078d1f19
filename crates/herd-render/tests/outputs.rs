//! Properties of every output: deterministic bytes, well-formed SVG with the expected
//! elements, the right snapshot times, PNGs with rendered text, a self-contained replay, and
//! errors (never panics) on empty or degenerate recordings.

#[path = "../src/synthetic.rs"]
mod synthetic;

use herd_core::Vec2;
use herd_render::{
    ERRORS_PNG, ERRORS_SVG, FigureSelection, REPLAY_HTML, RenderError, ReplayOptions, RunRecording, SNAPSHOTS_PNG,
    SNAPSHOTS_SVG, STRAIN_PNG, STRAIN_SVG, VIRTUAL_SVG, render_errors_png, render_errors_svg, render_path_svg,
    render_replay_html, render_run_files, render_snapshots_png, render_snapshots_svg, render_strain_svg,
    render_virtual_svg,
};
use synthetic::{synthetic_online_recording, synthetic_recording};

/// Checks that tags nest properly (a rough XML well-formedness check: no DTD, no CDATA) and
/// returns the number of opening tags per element name, in name order.
fn check_xml(text: &str) -> std::collections::BTreeMap<String, usize> {
    let mut stack: Vec<String> = Vec::new();
    let mut counts = std::collections::BTreeMap::new();
    let mut rest = text;
    while let Some(i) = rest.find('<') {
        let after = &rest[i + 1..];
        let end =
            after.find('>').unwrap_or_else(|| panic!("unterminated tag near {:?}", &after[..after.len().min(60)]));
        let tag = &after[..end];
        assert!(!tag.contains('<'), "`<` inside a tag: {tag:?}");
        if let Some(name) = tag.strip_prefix('/') {
            let open = stack.pop().unwrap_or_else(|| panic!("closing </{name}> without an opening tag"));
            assert_eq!(open, name.trim(), "mismatched closing tag");
        } else if !tag.starts_with('?') && !tag.starts_with('!') {
            let name: String = tag.chars().take_while(|c| !c.is_whitespace() && *c != '/').collect();
            assert!(!name.is_empty(), "empty tag name");
            *counts.entry(name.clone()).or_insert(0) += 1;
            if !tag.ends_with('/') {
                stack.push(name);
            }
        }
        rest = &after[end + 1..];
    }
    assert!(stack.is_empty(), "unclosed elements: {stack:?}");
    // Text content must not hold a bare `&` (entities only).
    for (k, _) in text.match_indices('&') {
        let ent = &text[k..text.len().min(k + 8)];
        assert!(ent.contains(';'), "bare & in {ent:?}");
    }
    counts
}

fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .map(|t| t.split_once('>').unwrap().1.split("</text>").next().unwrap().trim().to_string())
        .collect()
}

#[test]
fn same_input_gives_byte_identical_files() {
    let rec = synthetic_recording(60, 0.05, 30);
    let grid: Vec<Vec2> = rec.scene.reference_path.iter().step_by(3).copied().collect();
    assert_eq!(render_path_svg(&rec.scene, &grid).unwrap(), render_path_svg(&rec.scene, &grid).unwrap());
    assert_eq!(render_snapshots_svg(&rec).unwrap(), render_snapshots_svg(&rec).unwrap());
    assert_eq!(render_snapshots_png(&rec).unwrap(), render_snapshots_png(&rec).unwrap());
    assert_eq!(render_errors_svg(&rec).unwrap(), render_errors_svg(&rec).unwrap());
    assert_eq!(render_errors_png(&rec).unwrap(), render_errors_png(&rec).unwrap());
    assert_eq!(render_virtual_svg(&rec).unwrap(), render_virtual_svg(&rec).unwrap());
    let opts = ReplayOptions::default();
    assert_eq!(render_replay_html(&rec, &opts).unwrap(), render_replay_html(&rec, &opts).unwrap());
    let online = synthetic_online_recording(60, 0.05, 30);
    assert_eq!(
        render_run_files(&online, &FigureSelection::default()).unwrap(),
        render_run_files(&online, &FigureSelection::default()).unwrap()
    );
    // A recording rebuilt from scratch (new allocations) gives the same bytes too.
    let again = synthetic_recording(60, 0.05, 30);
    assert_eq!(render_snapshots_png(&rec).unwrap(), render_snapshots_png(&again).unwrap());
}

#[test]
fn snapshot_svg_is_well_formed_with_an_overview_and_four_panels_at_the_quarter_times() {
    // 81 frames at 0.25 s: t = 0..20 s; panels at 5, 10, 15, 20 s.
    let rec = synthetic_recording(81, 0.25, 7);
    let svg = render_snapshots_svg(&rec).unwrap();
    let counts = check_xml(&svg);
    assert_eq!(counts["svg"], 1);
    let texts = svg_texts(&svg);
    for label in
        ["(i) t = 5.00 s", "(ii) t = 10.00 s", "(iii) t = 15.00 s", "(iv) t = 20.00 s", "overview: the whole run"]
    {
        assert_eq!(texts.iter().filter(|t| *t == label).count(), 1, "panel label {label:?} in {texts:?}");
    }
    // Leaders: 10 per panel, each a blue disc with an outline; followers: 7 per panel; one
    // legend dot each, in the legend strip under the panels.
    assert_eq!(svg.matches("<circle").count(), 4 * (10 * 2 + 7) + 2, "leader fills and outlines, followers, legend");
    assert_eq!(svg.matches("fill=\"#1E64D2\"").count(), 4 * 10 + 1, "leader discs");
    assert_eq!(svg.matches("fill=\"#148C46\"").count(), 4 * 7 + 1, "follower dots");
    // The overview shows all 4 obstacles, the goal disc and the start.
    assert!(svg.matches("<polygon").count() >= 4 + 2);
    for entry in ["obstacle", "reference path", "head c_x", "springs", "leaders", "followers", "Γ(t)"] {
        assert!(texts.iter().any(|t| t == entry), "legend entry {entry:?}");
    }
    assert!(texts.iter().any(|t| t == "x (m)") && texts.iter().any(|t| t == "y (m)"));
    // The legend is outside the data: below the last panel's x axis label.
    let legend_y = text_ys(&svg, "reference path")[0];
    let axis_y = text_ys(&svg, "x (m)").into_iter().fold(0, i32::max);
    assert!(legend_y > axis_y, "legend at y = {legend_y}, last axis label at {axis_y}");
}

/// The `y` attributes of the `<text>` elements whose content is `content`.
fn text_ys(svg: &str, content: &str) -> Vec<i32> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let (attrs, rest) = t.split_once('>')?;
            (rest.split("</text>").next()?.trim() == content).then(|| {
                let y = attrs.split(" y=\"").nth(1).unwrap();
                y[..y.find('"').unwrap()].parse().unwrap()
            })
        })
        .collect()
}

#[test]
fn snapshot_times_set_the_panels() {
    let mut rec = synthetic_recording(81, 0.25, 7);
    rec.snapshot_times_s = Some(vec![2.0, 12.5]);
    let texts = svg_texts(&render_snapshots_svg(&rec).unwrap());
    assert!(texts.contains(&"(i) t = 2.00 s".to_owned()) && texts.contains(&"(ii) t = 12.50 s".to_owned()));
    assert!(!texts.iter().any(|t| t.starts_with("(iii)")), "{texts:?}");
    rec.snapshot_times_s = Some(vec![12.5, 2.0]);
    let err = render_snapshots_png(&rec).unwrap_err();
    assert_eq!(err.to_string(), "snapshot time 1 (2 s) is not after the previous time");
}

/// Polygons drawn faded (obstacles not yet sensed).
fn faded_polygons(svg: &str) -> usize {
    svg.matches("<polygon opacity=\"0.12\"").count()
}

#[test]
fn online_runs_draw_versions_sensed_and_moving_obstacles() {
    let mut rec = synthetic_online_recording(81, 0.25, 7);
    rec.snapshot_times_s = Some(vec![20.0]);
    let svg = render_snapshots_svg(&rec).unwrap();
    check_xml(&svg);
    let texts = svg_texts(&svg);
    for entry in ["not yet sensed", "planned versions", "obstacle track", "springs, by |ε|/e* (red: e*)"] {
        assert!(texts.iter().any(|t| t == entry), "legend entry {entry:?}: {texts:?}");
    }
    // At 20 s only obstacle 3 (never sensed) is faded: once in the overview, once in the
    // panel (the swarm is beside it).
    assert_eq!(faded_polygons(&svg), 2);
    // With full knowledge nothing is faded; at 5 s the U (sensed at 12 s) is faded too.
    let mut full = rec.clone();
    full.scene.obstacle_discovered_s.clear();
    assert_eq!(faded_polygons(&render_snapshots_svg(&full).unwrap()), 0);
    rec.snapshot_times_s = Some(vec![10.0]);
    assert_eq!(faded_polygons(&render_snapshots_svg(&rec).unwrap()), 1 + 2, "overview: 3; panel at 10 s: 3 and 4");
    // Three versions, planned at 0, 6.67 and 13.3 s: faint lines drawn by 10 s are two.
    let versions = |svg: &str| svg.matches("stroke=\"#7846AA\"").count();
    let at_20 = versions(&svg);
    let at_10 = versions(&render_snapshots_svg(&rec).unwrap());
    assert!(at_20 > at_10 && at_10 > 0, "{at_20} {at_10}");
}

#[test]
fn errors_svg_has_both_panels_with_units() {
    let rec = synthetic_recording(50, 0.1, 4);
    let svg = render_errors_svg(&rec).unwrap();
    check_xml(&svg);
    let texts = svg_texts(&svg);
    for want in ["E_Γ (m)", "E_c (virtual m)", "t (s)", "0.1", "1"] {
        assert!(texts.iter().any(|t| t == want), "missing axis label {want:?}: {texts:?}");
    }
    assert!(svg.matches("<polyline").count() >= 2);
}

#[test]
fn strain_svg_draws_the_lemma_bound_when_given() {
    let mut rec = synthetic_online_recording(50, 0.1, 4);
    let svg = render_strain_svg(&rec).unwrap();
    check_xml(&svg);
    let texts = svg_texts(&svg);
    assert!(texts.iter().any(|t| t == "e* (MATH §3)") && texts.iter().any(|t| t == "max |ε| (strain, –)"));
    assert!(texts[0].ends_with("e* = 0.1716"), "{}", texts[0]);
    rec.strain_bound = None;
    let svg = render_strain_svg(&rec).unwrap();
    assert!(!svg_texts(&svg).iter().any(|t| t.contains("e*")));
    rec.metrics.clear();
    assert!(matches!(render_strain_svg(&rec), Err(RenderError::NoMetrics { .. })));
}

#[test]
fn virtual_svg_draws_every_cell_generator_and_mesh_boundary() {
    let rec = synthetic_recording(10, 0.1, 23);
    let svg = render_virtual_svg(&rec).unwrap();
    check_xml(&svg);
    // 23 filled cells.
    assert_eq!(svg.matches("<polygon").count(), 23);
    // 23 black generators.
    assert_eq!(svg.matches("<circle").count(), 10 + 23, "virtual leaders and generators");
    let texts = svg_texts(&svg);
    for h in 1..=4 {
        assert!(texts.contains(&format!("mesh {h}")), "{texts:?}");
    }
    for k in 1..=10 {
        assert!(texts.contains(&format!("x{k}")), "virtual leader label x{k}");
    }
    // The three interior boundaries u = ℓ, 2ℓ, 3ℓ are dashed (several segments each).
    assert!(svg.matches("stroke=\"#1E64D2\"").count() >= 3 * 4);
}

#[test]
fn path_svg_shows_obstacles_paths_start_and_goal() {
    let rec = synthetic_recording(3, 0.1, 0);
    let grid: Vec<Vec2> = rec.scene.reference_path.iter().step_by(5).copied().collect();
    let svg = render_path_svg(&rec.scene, &grid).unwrap();
    check_xml(&svg);
    let texts = svg_texts(&svg);
    for want in ["obstacles", "clearance", "grid path", "smoothed path", "start", "goal", "x (m)", "y (m)"] {
        assert!(texts.iter().any(|t| t == want), "missing {want:?}: {texts:?}");
    }
    // Without a grid path and clearance the legend omits them and nothing fails.
    let mut scene = rec.scene.clone();
    scene.inflated_obstacles.clear();
    let svg = render_path_svg(&scene, &[]).unwrap();
    let texts = svg_texts(&svg);
    assert!(!texts.iter().any(|t| t == "grid path" || t == "clearance"));
}

fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

#[test]
fn pngs_decode_and_their_titles_are_rendered_text() {
    let rec = synthetic_recording(40, 0.1, 12);
    for bytes in [render_snapshots_png(&rec).unwrap(), render_errors_png(&rec).unwrap()] {
        let (w, h, rgb) = decode_png(&bytes);
        assert!(w >= 1000 && h >= 500, "{w}×{h}");
        // The title band (top 28 rows) holds dark text pixels, centred.
        let dark_in_title = (0..28)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| rgb[3 * (y * w + x) as usize] < 100)
            .map(|(x, _)| x)
            .collect::<Vec<_>>();
        assert!(dark_in_title.len() > 200, "title text not rendered ({} dark pixels)", dark_in_title.len());
        let mean_x = dark_in_title.iter().map(|&x| f64::from(x)).sum::<f64>() / dark_in_title.len() as f64;
        assert!((mean_x - f64::from(w) / 2.0).abs() < f64::from(w) / 8.0, "title not centred: {mean_x}");
    }
    // Obstacles are red in the snapshot PNG.
    let (_, _, rgb) = decode_png(&render_snapshots_png(&rec).unwrap());
    let red = rgb.chunks_exact(3).filter(|p| p[0] > 200 && p[1] < 120 && p[2] < 120).count();
    assert!(red > 1000, "{red} red pixels");
}

#[test]
fn replay_is_self_contained_and_embeds_the_data() {
    let rec = synthetic_recording(30, 0.1, 9);
    let html = render_replay_html(&rec, &ReplayOptions::default()).unwrap();
    assert!(!html.contains("http://") && !html.contains("https://"), "network reference in the page");
    assert!(!html.contains("<link") && !html.contains(" src=") && !html.contains("@import") && !html.contains("url("));
    assert!(html.contains("<canvas id=\"view\"") && html.contains("id=\"slider\"") && html.contains("id=\"speed\""));
    assert!(html.contains("id=\"play\""));
    let start = html.find("id=\"replay-data\">").unwrap() + "id=\"replay-data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    let data: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
    assert_eq!(data["leader_count"], 10);
    assert_eq!(data["follower_shown"], 9);
    assert_eq!(data["t"].as_array().unwrap().len(), 30);
    assert_eq!(data["edges"].as_array().unwrap().len(), 2 * 21);
    assert_eq!(data["metrics"]["t"].as_array().unwrap().len(), 30);
    assert_eq!(data["obstacles"].as_array().unwrap().len(), 4);
}

#[test]
fn replay_of_800_frames_and_2000_followers_stays_small() {
    let rec = synthetic_recording(800, 0.05, 2000);
    let html = render_replay_html(&rec, &ReplayOptions::default()).unwrap();
    let mb = html.len() as f64 / 1e6;
    assert!(mb < 15.0, "replay is {mb:.1} MB");
    assert!(html.contains("\"frame_stride\":1,"), "all 800 frames kept");
    // The crowd's size (601 frames at 0.1 s, 2 000 followers): at most half of the
    // 3 692 025 bytes the varint-text encoding of version 1 took.
    let rec = synthetic_recording(601, 0.1, 2000);
    let bytes = render_replay_html(&rec, &ReplayOptions::default()).unwrap().len();
    eprintln!("crowd-sized replay: {bytes} bytes");
    assert!(bytes <= 3_692_025 / 2, "crowd-sized replay is {bytes} bytes");
    // 20 000 followers are all shown; 40 000 are thinned to the 20 000 cap.
    let rec = synthetic_recording(50, 0.05, 20_000);
    let html = render_replay_html(&rec, &ReplayOptions::default()).unwrap();
    assert!(html.contains("\"follower_stride\":1,") && html.contains("\"follower_shown\":20000,"));
    let rec = synthetic_recording(3, 0.05, 40_000);
    let html = render_replay_html(&rec, &ReplayOptions::default()).unwrap();
    assert!(html.contains("\"follower_stride\":2,") && html.contains("\"follower_shown\":20000,"));
}

#[test]
fn render_run_files_lists_every_selected_file_in_order() {
    let rec = synthetic_recording(20, 0.1, 5);
    let names = |sel: FigureSelection| -> Vec<&'static str> {
        render_run_files(&rec, &sel).unwrap().iter().map(|f| f.name).collect()
    };
    let all = FigureSelection::default();
    assert_eq!(
        names(all),
        [SNAPSHOTS_SVG, SNAPSHOTS_PNG, ERRORS_SVG, ERRORS_PNG, STRAIN_SVG, STRAIN_PNG, VIRTUAL_SVG, REPLAY_HTML]
    );
    assert_eq!(
        names(all),
        [
            "snapshots.svg",
            "snapshots.png",
            "errors.svg",
            "errors.png",
            "strain.svg",
            "strain.png",
            "virtual.svg",
            "replay.html"
        ]
    );
    for f in render_run_files(&rec, &all).unwrap() {
        assert!(f.bytes.len() > 1000, "{}", f.name);
    }
    // Each file is the bytes of its renderer.
    let files = render_run_files(&rec, &all).unwrap();
    assert_eq!(files[0].bytes, render_snapshots_svg(&rec).unwrap().into_bytes());
    assert_eq!(files[3].bytes, render_errors_png(&rec).unwrap());
    assert_eq!(files[4].bytes, render_strain_svg(&rec).unwrap().into_bytes());
    assert_eq!(files[7].bytes, render_replay_html(&rec, &ReplayOptions::default()).unwrap().into_bytes());
    // The selection and the recording decide what is rendered.
    assert_eq!(
        names(FigureSelection { virtual_view: false, ..all }),
        [SNAPSHOTS_SVG, SNAPSHOTS_PNG, ERRORS_SVG, ERRORS_PNG, STRAIN_SVG, STRAIN_PNG, REPLAY_HTML]
    );
    assert_eq!(names(FigureSelection { figures: false, ..all }), [REPLAY_HTML]);
    assert!(names(FigureSelection { figures: false, replay: None, ..all }).is_empty());
    let mut no_virtual = rec.clone();
    no_virtual.final_virtual = None;
    assert_eq!(render_run_files(&no_virtual, &all).unwrap().len(), 7);
    let mut no_frames = rec.clone();
    no_frames.frames.clear();
    assert!(render_run_files(&no_frames, &all).unwrap().is_empty());
    // A figure that cannot be rendered is an error, not a missing file.
    let mut no_metrics = rec.clone();
    no_metrics.metrics.clear();
    assert!(matches!(render_run_files(&no_metrics, &all), Err(RenderError::NoMetrics { .. })));
}

fn all_outputs(rec: &RunRecording) -> Vec<Result<usize, RenderError>> {
    vec![
        render_snapshots_svg(rec).map(|s| s.len()),
        render_snapshots_png(rec).map(|s| s.len()),
        render_errors_svg(rec).map(|s| s.len()),
        render_errors_png(rec).map(|s| s.len()),
        render_virtual_svg(rec).map(|s| s.len()),
        render_replay_html(rec, &ReplayOptions::default()).map(|s| s.len()),
    ]
}

#[test]
fn empty_recording_is_an_error_not_a_panic() {
    let mut rec = synthetic_recording(5, 0.1, 3);
    rec.frames.clear();
    let r = all_outputs(&rec);
    assert!(matches!(r[0], Err(RenderError::NoFrames { .. })));
    assert!(matches!(r[1], Err(RenderError::NoFrames { .. })));
    assert!(matches!(r[5], Err(RenderError::NoFrames { .. })));
    let mut rec = synthetic_recording(5, 0.1, 3);
    rec.metrics.clear();
    rec.final_virtual = None;
    assert!(matches!(render_errors_svg(&rec), Err(RenderError::NoMetrics { .. })));
    assert!(matches!(render_errors_png(&rec), Err(RenderError::NoMetrics { .. })));
    assert!(matches!(render_virtual_svg(&rec), Err(RenderError::NoVirtualSnapshot { .. })));
    assert!(render_replay_html(&rec, &ReplayOptions::default()).is_ok(), "replay works without metrics");
}

#[test]
fn degenerate_but_valid_recordings_render() {
    // Zero followers, one frame.
    for rec in [synthetic_recording(1, 0.1, 0), synthetic_recording(1, 0.1, 1), synthetic_recording(2, 0.0, 3)] {
        for (i, r) in all_outputs(&rec).into_iter().enumerate() {
            assert!(r.is_ok(), "output {i}: {r:?}");
        }
    }
    // Replay caps of zero are clamped, not divided by.
    let rec = synthetic_recording(10, 0.1, 4);
    let opts = ReplayOptions { max_frames: 0, max_followers: 0, max_positions: 0 };
    assert!(render_replay_html(&rec, &opts).is_ok());
}

#[test]
fn nan_values_are_skipped_gracefully() {
    let mut rec = synthetic_recording(20, 0.1, 6);
    rec.frames[19].leaders[0] = Vec2::new(f64::NAN, 1.0);
    rec.frames[10].followers[2] = Vec2::new(f64::INFINITY, f64::NAN);
    rec.frames[5].reference_point = Some(Vec2::new(f64::NAN, 0.0));
    rec.metrics[3].tracking_error_m = f64::NAN;
    rec.metrics[4].coverage_error = f64::INFINITY;
    if let Some(v) = rec.final_virtual.as_mut() {
        v.cells[0][0].x = f64::NAN;
        v.followers_uv[1].y = f64::NAN;
    }
    rec.scene.reference_path[4].x = f64::NAN;
    for (i, r) in all_outputs(&rec).into_iter().enumerate() {
        assert!(r.is_ok(), "output {i}: {r:?}");
    }
    // Leader 1 of the last panel is not drawn: 39 leader discs + 1 legend disc.
    let svg = render_snapshots_svg(&rec).unwrap();
    check_xml(&svg);
    assert_eq!(svg.matches("fill=\"#1E64D2\"").count(), 4 * 10 - 1 + 1);
    // All-NaN metrics give an empty, labelled panel.
    for m in &mut rec.metrics {
        m.tracking_error_m = f64::NAN;
    }
    let svg = render_errors_svg(&rec).unwrap();
    assert!(svg_texts(&svg).iter().any(|t| t == "no finite samples"));
}

#[test]
fn invalid_structure_is_reported_with_the_offending_value() {
    let mut rec = synthetic_recording(5, 0.1, 3);
    rec.scene.bounds.min.x = f64::NAN;
    assert!(matches!(render_snapshots_svg(&rec), Err(RenderError::BadBounds { .. })));
    assert!(matches!(render_path_svg(&rec.scene, &[]), Err(RenderError::BadBounds { .. })));
    let mut rec = synthetic_recording(5, 0.1, 3);
    rec.leader_count = 0;
    for r in all_outputs(&rec).into_iter().enumerate().filter(|(i, _)| *i != 2 && *i != 3).map(|(_, r)| r) {
        assert!(matches!(r, Err(RenderError::LeaderCount { count: 0 })), "{r:?}");
    }
    let mut rec = synthetic_recording(5, 0.1, 3);
    rec.virtual_size = (0.0, 1.0);
    assert!(matches!(render_virtual_svg(&rec), Err(RenderError::BadVirtualSize { .. })));
    let mut rec = synthetic_recording(5, 0.1, 3);
    rec.metrics[2].t_s = 0.0;
    let err = render_errors_svg(&rec).unwrap_err();
    assert!(err.to_string().contains("metrics sample 2"), "{err}");
    let mut rec = synthetic_recording(5, 0.1, 3);
    rec.frames[3].leaders.truncate(8);
    let err = render_replay_html(&rec, &ReplayOptions::default()).unwrap_err();
    assert_eq!(err.to_string(), "frame 3 (t = 0.30000000000000004 s) has 8 leaders, expected 10");
}
