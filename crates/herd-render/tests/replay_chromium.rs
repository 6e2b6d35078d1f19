//! The replay page in a real browser: Debian's headless Chromium loads `replay.html`, runs
//! its self-test (`?selftest=1`: opens playing, steps the slider, checks the readout and the
//! canvas, zooms with the wheel and a pinch, pans by dragging, fits, follows the head, hovers
//! and clicks a leader, shows the virtual view and its Voronoi cells, seeks by clicking the
//! chart, plays, pauses, changes speed, measures the frame rate), and takes a screenshot that
//! must be a non-blank PNG. A second page with 20 000 followers must draw at 30 fps or more.
//!
//! Without `/usr/bin/chromium` (or `$HERD_RENDER_CHROMIUM`) the test is skipped with a message, except under CI (`CI` set),
//! where it fails: install it with `crates/herd-render/tests/install-chromium.sh`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[path = "../src/synthetic.rs"]
mod synthetic;

use herd_render::{ReplayOptions, render_replay_html};
use synthetic::{synthetic_online_recording, synthetic_recording};

/// Debian's chromium; `HERD_RENDER_CHROMIUM` may point elsewhere.
fn chromium_path() -> PathBuf {
    std::env::var_os("HERD_RENDER_CHROMIUM").map_or_else(|| PathBuf::from("/usr/bin/chromium"), PathBuf::from)
}
const TIMEOUT: Duration = Duration::from_secs(90);

/// Runs chromium headless with a fresh profile; returns (stdout, stderr).
fn chromium(profile: &Path, extra: &[String], url: &str) -> (String, String) {
    let mut cmd = Command::new(chromium_path());
    cmd.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-extensions",
        "--hide-scrollbars",
        "--enable-logging=stderr",
        "--v=0",
    ])
    .arg(format!("--user-data-dir={}", profile.display()))
    .args(extra)
    .arg(url)
    .stdin(Stdio::null());
    let out_path = profile.join("stdout.txt");
    let err_path = profile.join("stderr.txt");
    cmd.stdout(std::fs::File::create(&out_path).unwrap()).stderr(std::fs::File::create(&err_path).unwrap());
    let mut child = cmd.spawn().expect("chromium starts");
    let started = Instant::now();
    loop {
        if child.try_wait().expect("wait on chromium").is_some() {
            break;
        }
        if started.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "chromium did not finish within {TIMEOUT:?}: {}",
                std::fs::read_to_string(&err_path).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    (std::fs::read_to_string(&out_path).unwrap_or_default(), std::fs::read_to_string(&err_path).unwrap_or_default())
}

/// Console messages and uncaught exceptions that Chromium logged for the page. The page
/// never logs on its own, so every console line counts (Chromium logs `console.error` and
/// `console.log` alike as `INFO:CONSOLE`).
fn page_errors(stderr: &str) -> Vec<&str> {
    stderr.lines().filter(|l| l.contains(":CONSOLE") || l.contains("Uncaught")).collect()
}

#[test]
fn console_lines_of_chromium_count_as_page_errors() {
    let log = "[1:1:1213/185553.701831:INFO:CONSOLE:1] \"boom\", source: file:///tmp/x.html (1)\n\
               [1:1:1213/185553.703615:INFO:CONSOLE:1] \"Uncaught Error: boom\", source: file:///tmp/x.html (1)\n\
               [1:1:1213/185553.7:WARNING:gpu_init.cc(1)] some GPU notice";
    assert_eq!(page_errors(log).len(), 2);
}

fn file_url(path: &Path, query: &str) -> String {
    format!("file://{}{}", path.display(), query)
}

/// False (after saying why) when the test must be skipped; panics under CI without chromium.
fn chromium_available() -> bool {
    if !chromium_path().exists() {
        let msg = format!(
            "chromium not found at {}: install Debian's chromium (bash crates/herd-render/tests/install-chromium.sh)",
            chromium_path().display()
        );
        if std::env::var_os("CI").is_some() {
            panic!("{msg}");
        }
        eprintln!("SKIPPED: {msg}");
        return false;
    }
    true
}

/// Runs the self-test of `html` and returns its report; fails on a JS or console error.
fn selftest_report(html: &str, virtual_time: bool) -> String {
    let dir = tempfile::tempdir().unwrap();
    let page: PathBuf = dir.path().join("replay.html");
    std::fs::write(&page, html).unwrap();
    let profile = tempfile::tempdir().unwrap();
    let mut args = vec!["--dump-dom".to_owned(), "--window-size=1400,900".to_owned()];
    if virtual_time {
        args.push("--virtual-time-budget=3000".into());
    }
    let (dom, stderr) = chromium(profile.path(), &args, &file_url(&page, "?selftest=1"));
    let title = element_text(&dom, "<title>", "</title>");
    let report = element_text(&dom, "<pre id=\"selftest\" class=\"note\">", "</pre>");
    let js_errors = element_text(&dom, "<div id=\"errors\">", "</div>");
    assert_eq!(title, "SELFTEST PASS", "self-test report:\n{report}\nJS errors: {js_errors}\nstderr: {stderr}");
    assert!(report.starts_with("SELFTEST PASS\n") && !report.contains("FAIL"), "{report}");
    assert!(js_errors.is_empty(), "JS errors: {js_errors}");
    let errors = page_errors(&stderr);
    assert!(errors.is_empty(), "console errors: {errors:#?}");
    report
}

#[test]
fn replay_of_20000_followers_draws_at_30_fps_in_headless_chromium() {
    if !chromium_available() {
        return;
    }
    // Real time (no virtual time budget): the self-test times 40 rasterised frames.
    let rec = synthetic_recording(60, 0.1, 20_000);
    let html = render_replay_html(&rec, &ReplayOptions::default()).unwrap();
    let report = selftest_report(&html, false);
    let line = report.lines().find(|l| l.contains("frame rate")).expect("a frame-rate line");
    eprintln!("{line}");
    assert!(line.starts_with("ok   frame rate ") && line.contains("drawing 20000 followers"), "{line}");
}

#[test]
fn replay_of_an_online_run_passes_its_selftest() {
    if !chromium_available() {
        return;
    }
    let rec = synthetic_online_recording(80, 0.25, 60);
    let report = selftest_report(&render_replay_html(&rec, &ReplayOptions::default()).unwrap(), true);
    for step in [
        "3 path versions by time",
        "obstacles sensed: 2 at the start, 5 at the end",
        "obstacle 5 moves by (5.92, 0.00) m",
    ] {
        assert!(report.contains(&format!("ok   {step}")), "missing step `{step}`: {report}");
    }
}

#[test]
fn replay_page_runs_its_selftest_and_draws_in_headless_chromium() {
    if !chromium_available() {
        return;
    }
    let started = Instant::now();
    let dir = tempfile::tempdir().unwrap();
    // A moving ladder with a few followers; 120 frames (6 s at 0.05 s).
    let rec = synthetic_recording(120, 0.05, 24);
    let html = render_replay_html(&rec, &ReplayOptions::default()).unwrap();
    let page: PathBuf = dir.path().join("replay.html");
    std::fs::write(&page, &html).unwrap();

    // 1. Self-test, read back from the DOM.
    let report = selftest_report(&html, true);
    for stop in [0, 29, 59, 89, 119] {
        assert!(report.contains(&format!("ok   slider {stop} shows frame {stop}\n")), "slider stop {stop}: {report}");
    }
    for step in [
        "the page opens playing",
        "leader 1 drawn in blue",
        "wheel zooms",
        "drag pans the view",
        "pinch zooms",
        "key 0 fits the world",
        "follow camera centres the head",
        "hover shows leader 1, its speed and mesh",
        "click selects leader 1",
        "key V shows the virtual view beside the world",
        "virtual view: 24 of 24 followers located in a mesh",
        "key C: 24 Voronoi cells tile the rectangle",
        "clicking the chart seeks",
        "speed selector sets 4x",
        "play button starts",
        "playback advances",
        "pause button",
        "frame rate",
    ] {
        assert!(report.contains(&format!("ok   {step}")), "missing step `{step}`: {report}");
    }

    // 2. Screenshot of the page at the last frame (the self-test leaves it there).
    let profile = tempfile::tempdir().unwrap();
    let shot = dir.path().join("replay.png");
    let (_, stderr) = chromium(
        profile.path(),
        &[
            format!("--screenshot={}", shot.display()),
            "--window-size=1200,800".into(),
            "--virtual-time-budget=3000".into(),
        ],
        &file_url(&page, "?selftest=1"),
    );
    let errors = page_errors(&stderr);
    assert!(errors.is_empty(), "console errors: {errors:#?}");
    let bytes = std::fs::read(&shot).unwrap_or_else(|e| panic!("no screenshot at {}: {e}\n{stderr}", shot.display()));
    let stats = png_stats(&bytes);
    assert_eq!((stats.width, stats.height), (1200, 800));
    assert!(stats.distinct_colours > 50, "screenshot looks blank: {} colours", stats.distinct_colours);
    assert!(stats.leader_blue > 100, "no leader-blue pixels in the screenshot ({})", stats.leader_blue);
    assert!(stats.obstacle_red > 500, "no obstacle-red pixels in the screenshot ({})", stats.obstacle_red);
    if let Some(keep) = std::env::var_os("HERD_RENDER_KEEP_SCREENSHOT") {
        std::fs::copy(&shot, keep).unwrap();
    }
    eprintln!("chromium replay test took {:.1} s", started.elapsed().as_secs_f64());
}

/// The text between `open` and the next `close` (empty when `open` is absent).
fn element_text(dom: &str, open: &str, close: &str) -> String {
    let Some(i) = dom.find(open) else { return String::new() };
    let rest = &dom[i + open.len()..];
    rest[..rest.find(close).unwrap_or(rest.len())].to_string()
}

struct PngStats {
    width: u32,
    height: u32,
    distinct_colours: usize,
    leader_blue: usize,
    obstacle_red: usize,
}

fn png_stats(bytes: &[u8]) -> PngStats {
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("size fits")];
    let info = reader.next_frame(&mut buf).expect("a PNG frame");
    let channels = info.color_type.samples();
    let mut colours = std::collections::BTreeSet::new();
    let (mut blue, mut red) = (0, 0);
    for px in buf[..info.buffer_size()].chunks_exact(channels) {
        let (r, g, b) = if channels >= 3 { (px[0], px[1], px[2]) } else { (px[0], px[0], px[0]) };
        colours.insert((r, g, b));
        if b > 170 && r < 70 && g > 70 && g < 130 {
            blue += 1; // leader fill #1e64d2
        }
        if r > 190 && g < 110 && b < 110 {
            red += 1; // obstacle fill
        }
    }
    PngStats {
        width: info.width,
        height: info.height,
        distinct_colours: colours.len(),
        leader_blue: blue,
        obstacle_red: red,
    }
}
