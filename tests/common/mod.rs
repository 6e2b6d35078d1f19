//! Helpers shared by the end-to-end tests (the root tests include this module; the batch
//! tests of herd-sim include it by path). One copy of each.

/// The bytes of an output file with its one measured value, `wall_time_s`, blanked:
/// `"wall_time_s": <number>` becomes `"wall_time_s": 0` in `summary.json` and `batch.json`,
/// and the last column (`wall_time_s`) of every line of `batch.csv` is dropped. Every other
/// file is returned unchanged.
#[allow(dead_code)] // not every test binary that includes this module compares outputs
pub fn without_wall_time(file_name: &str, bytes: &[u8]) -> Vec<u8> {
    const KEY: &str = "\"wall_time_s\": ";
    let text = || String::from_utf8(bytes.to_vec()).expect("a text output");
    if file_name.ends_with(".json") {
        let mut out = String::new();
        for line in text().split_inclusive('\n') {
            match line.find(KEY) {
                Some(at) => {
                    let rest = &line[at + KEY.len()..];
                    let end = rest.find([',', '\n', '}']).unwrap_or(rest.len());
                    out.push_str(&line[..at]);
                    out.push_str(KEY);
                    out.push('0');
                    out.push_str(&rest[end..]);
                }
                None => out.push_str(line),
            }
        }
        out.into_bytes()
    } else if file_name.ends_with("batch.csv") {
        let mut out = String::new();
        for line in text().lines() {
            out.push_str(line.rsplit_once(',').map_or(line, |(head, _)| head));
            out.push('\n');
        }
        out.into_bytes()
    } else {
        bytes.to_vec()
    }
}

/// The sorted names of the files in an output folder, without the folder locks (`.herd.*`).
#[allow(dead_code)] // not every test binary that includes this module lists folders
pub fn output_names(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with(".herd."))
        .collect();
    names.sort();
    names
}
