//! Architecture invariant: herd-leaders depends on herd-core only among the workspace crates.

#[test]
fn layering_depends_on_herd_core_only() {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml")).unwrap();
    let manifest: toml::Table = toml::from_str(&text).unwrap();
    let deps = manifest["dependencies"].as_table().unwrap();
    let internal: Vec<&String> = deps.keys().filter(|k| k.starts_with("herd-")).collect();
    assert_eq!(internal, vec!["herd-core"], "herd-leaders must depend on herd-core only");
    let dev = manifest["dev-dependencies"].as_table().unwrap();
    assert!(dev.keys().all(|k| !k.starts_with("herd-")), "no workspace crate in dev-dependencies either");
}
