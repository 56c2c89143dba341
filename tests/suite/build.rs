//! The README's two commands share one build: `cargo test --release`
//! compiles no dependency that `cargo build --release` compiled already.
//! Cargo builds a crate once per feature set, so a dev-dependency that
//! turns on another feature of a shared crate (criterion turned on serde's
//! `alloc` through ciborium) recompiled that crate and every crate above
//! it, rerun's tree included (22 minutes on 2 cores).

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// Every package of the resolved tree with its feature sets (two when it is
/// built for the host and the target with different features), as `cargo
/// tree` resolves them with or without the dev-dependencies (`edges`).
fn features(edges: &str) -> BTreeMap<String, BTreeSet<String>> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["tree", "--locked", "--offline", "--prefix", "none", "-f", "{p}|{f}", "-e", edges])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo runs");
    assert!(out.status.success(), "cargo tree -e {edges}: {}", String::from_utf8_lossy(&out.stderr));
    let mut tree: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        if let Some((package, features)) = line.trim_end_matches(" (*)").split_once('|') {
            tree.entry(package.trim().to_string()).or_default().insert(features.trim().to_string());
        }
    }
    tree
}

#[test]
fn test_builds_use_the_feature_set_of_the_main_build() {
    let main = features("normal,build");
    let with_dev = features("normal,build,dev");
    assert!(main.len() > 100, "the tree was not read: {main:?}");
    let differing: Vec<String> = main
        .iter()
        // pedirl itself differs on purpose: tests turn on `test-hooks`.
        .filter(|(package, _)| !package.starts_with("pedirl "))
        .filter_map(|(package, f)| {
            let dev = with_dev.get(package)?;
            (dev != f).then(|| format!("{package}: main build {f:?}, test build {dev:?}"))
        })
        .collect();
    assert!(
        differing.is_empty(),
        "the dev-dependencies change these crates' features, so `cargo test --release` compiles them (and \
         everything above them) again; ask for the features in [dependencies]:\n{}",
        differing.join("\n")
    );
}
