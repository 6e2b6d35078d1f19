//! `herd render RUN_DIR`: the figures and the replay drawn again from a finished run folder
//! are the run's own, byte for byte (CSV and Parquet tables; online planning and moving
//! obstacles included), and `--gif` writes a GIF that decodes to one picture per 1/fps s.

use std::path::Path;
use std::process::Command;

fn herd(args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_herd")).args(args).output().expect("run herd");
    assert!(out.status.success(), "herd {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    out
}

const DRAWN: &[&str] =
    &["snapshots.svg", "snapshots.png", "errors.svg", "errors.png", "strain.svg", "strain.png", "replay.html"];

#[test]
fn render_redraws_a_run_byte_for_byte_and_writes_a_gif() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    for (name, format) in [("unknown", "csv"), ("traffic", "parquet")] {
        let text = std::fs::read_to_string(root.join("scenarios").join(format!("{name}.toml"))).unwrap();
        let file = dir.path().join(format!("{name}.toml"));
        let snapshots = "snapshot_times_s = [3.0, 6.0, 14.0, 18.0]";
        std::fs::write(&file, format!("{text}\n[output]\nformat = \"{format}\"\n{snapshots}\n")).unwrap();
        let out = dir.path().join(name);
        herd(&["run", file.to_str().unwrap(), "-o", out.to_str().unwrap()]);
        let before: Vec<Vec<u8>> = DRAWN.iter().map(|f| std::fs::read(out.join(f)).unwrap()).collect();
        for f in DRAWN {
            std::fs::remove_file(out.join(f)).unwrap();
        }
        let gif = dir.path().join(format!("{name}.gif"));
        let printed =
            herd(&["render", out.to_str().unwrap(), "--gif", gif.to_str().unwrap(), "--fps", "2", "--width", "320"]);
        let printed = String::from_utf8_lossy(&printed.stdout);
        for (f, bytes) in DRAWN.iter().zip(&before) {
            assert_eq!(&std::fs::read(out.join(f)).unwrap(), bytes, "{name}: {f} differs from the run's ({printed})");
        }
        // One picture every 1/fps s of the recorded time.
        let summary: serde_json::Value =
            serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
        let last_s = (summary["sim_time_s"].as_f64().unwrap() / 0.05).floor() * 0.05;
        let expected = (last_s * 2.0 + 1e-9).floor() as usize + 1;
        let mut options = gif::DecodeOptions::new();
        options.set_color_output(gif::ColorOutput::Indexed);
        let mut decoder = options.read_info(std::fs::File::open(&gif).unwrap()).unwrap();
        assert_eq!(decoder.width(), 320);
        let mut pictures = 0;
        while decoder.read_next_frame().unwrap().is_some() {
            pictures += 1;
        }
        assert_eq!(pictures, expected, "{name}");
    }
}

#[test]
fn render_of_a_folder_that_is_not_a_run_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_herd")).args(["render", dir.path().to_str().unwrap()]).output().unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("summary.json") && stderr.contains("not a finished run folder"), "{stderr}");
    assert!(!stderr.contains("panicked"));
}
