//! The layering invariant of docs/ARCHITECTURE.md, checked from the manifests: layer crates
//! depend on `herd-core` only (never on each other), `herd-core` on no workspace crate, and
//! only `herd-sim` (and the binary) know everything.

use std::collections::BTreeSet;
use std::path::Path;

fn internal_deps(manifest: &Path) -> BTreeSet<String> {
    let text = std::fs::read_to_string(manifest).unwrap_or_else(|e| panic!("{}: {e}", manifest.display()));
    let doc: toml::Table = text.parse().unwrap_or_else(|e| panic!("{}: {e}", manifest.display()));
    let mut out = BTreeSet::new();
    for section in ["dependencies", "dev-dependencies", "build-dependencies"] {
        if let Some(deps) = doc.get(section).and_then(|d| d.as_table()) {
            out.extend(deps.keys().filter(|k| k.starts_with("herd-")).cloned());
        }
    }
    out
}

#[test]
fn layer_crates_depend_on_core_only() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let crates = root.join("crates");
    let mut seen = BTreeSet::new();
    for entry in std::fs::read_dir(&crates).unwrap() {
        let dir = entry.unwrap().path();
        let manifest = dir.join("Cargo.toml");
        if !manifest.exists() {
            continue;
        }
        let name = dir.file_name().unwrap().to_string_lossy().into_owned();
        let deps = internal_deps(&manifest);
        match name.as_str() {
            "herd-core" => assert!(deps.is_empty(), "herd-core must depend on no workspace crate, found {deps:?}"),
            "herd-planner" | "herd-leaders" | "herd-followers" | "herd-render" => {
                let extra: Vec<_> = deps.iter().filter(|d| *d != "herd-core").collect();
                assert!(extra.is_empty(), "{name} may depend on herd-core only, found {extra:?}");
            }
            "herd-sim" => {}
            // The Python bindings: a leaf over herd-sim (herd-core for its `Vec2`).
            "herd-py" => {
                let extra: Vec<_> = deps.iter().filter(|d| *d != "herd-sim" && *d != "herd-core").collect();
                assert!(extra.is_empty(), "herd-py binds herd-sim only, found {extra:?}");
            }
            other => panic!("unknown crate {other}: add it to the layering rules in docs/ARCHITECTURE.md and here"),
        }
        seen.insert(name);
    }
    for required in ["herd-core", "herd-planner", "herd-leaders", "herd-followers", "herd-sim"] {
        assert!(seen.contains(required), "crate {required} is missing");
    }
    let root_deps = internal_deps(&root.join("Cargo.toml"));
    let extra: Vec<_> = root_deps.iter().filter(|d| *d != "herd-sim" && *d != "herd-core").collect();
    assert!(extra.is_empty(), "the binary talks to the layers through herd-sim only, found {extra:?}");
}

#[test]
fn glam_stays_inside_the_world_module() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut offenders = vec![];
    let mut stack = vec![root.join("crates"), root.join("src")];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                if p.file_name().is_some_and(|n| n != "target") {
                    stack.push(p);
                }
            } else if p.extension().is_some_and(|e| e == "rs") && !p.ends_with("herd-core/src/world.rs") {
                let text = std::fs::read_to_string(&p).unwrap();
                let code = text.lines().filter(|l| !l.trim_start().starts_with("//"));
                if code.into_iter().any(|l| l.contains("glam") || l.contains("parry2d_f64::math")) {
                    offenders.push(p.display().to_string());
                }
            }
        }
    }
    assert!(offenders.is_empty(), "glam / parry math types used outside herd-core/src/world.rs: {offenders:?}");
}
