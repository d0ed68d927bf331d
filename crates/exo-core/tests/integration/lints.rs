//! The panic-freedom lints stay on: the workspace denies clippy's unwrap_used, expect_used,
//! panic and indexing_slicing, and exo-core inherits the workspace lints.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing, clippy::panic)]

#[test]
fn exo_core_denies_the_panicking_lints() {
    let root = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../Cargo.toml")).unwrap();
    let section = root.split("[workspace.lints.clippy]").nth(1).expect("a [workspace.lints.clippy] section");
    let section = section.split("\n[").next().unwrap();
    for lint in ["unwrap_used", "expect_used", "panic", "indexing_slicing"] {
        let line = section.lines().find(|l| l.trim_start().starts_with(&format!("{lint} "))).unwrap_or("");
        assert!(line.contains("\"deny\"") || line.contains("\"forbid\""), "{lint} is not denied: {line:?}");
    }
    let own = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml")).unwrap();
    let lints = own.split("[lints]").nth(1).expect("a [lints] section in exo-core");
    assert!(
        lints.trim_start().starts_with("workspace = true"),
        "exo-core does not inherit the workspace lints"
    );
}
