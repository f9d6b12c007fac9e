//! `docs/ARCHITECTURE.md` tells the truth: the dependency graph it draws
//! (its `crate-graph` block) is the one `cargo metadata` reports, normal
//! dependencies only, between the workspace's own crates; and the heavy
//! crates stay where the map says they are.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

use serde_json::Value;

type Graph = BTreeMap<String, BTreeSet<String>>;

fn metadata() -> Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out =
        Command::new(cargo).args(["metadata", "--format-version", "1", "--no-deps", "--offline"]).current_dir(root).output().expect("cargo metadata runs");
    assert!(out.status.success(), "cargo metadata: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON")
}

/// Each workspace crate's normal (not dev, not build) dependencies, by name.
fn normal_deps(meta: &Value) -> BTreeMap<String, BTreeSet<String>> {
    let packages = meta["packages"].as_array().expect("packages");
    packages
        .iter()
        .map(|p| {
            let deps = p["dependencies"].as_array().expect("dependencies");
            let normal = deps.iter().filter(|d| d["kind"].is_null()).map(|d| d["name"].as_str().unwrap().to_string()).collect();
            (p["name"].as_str().unwrap().to_string(), normal)
        })
        .collect()
}

/// The block of ARCHITECTURE.md fenced as `crate-graph`: `crate: dep dep …`.
fn documented() -> Graph {
    let doc = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/ARCHITECTURE.md")).unwrap();
    let block = doc.split("```crate-graph\n").nth(1).and_then(|rest| rest.split("```").next()).expect("ARCHITECTURE.md has a ```crate-graph block");
    block
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let (name, deps) = l.split_once(':').unwrap_or_else(|| panic!("`crate: deps` expected, got {l:?}"));
            (name.trim().to_string(), deps.split_whitespace().map(str::to_string).collect())
        })
        .collect()
}

#[test]
fn the_documented_crate_graph_is_the_real_one() {
    let deps = normal_deps(&metadata());
    let ours: BTreeSet<String> = deps.keys().cloned().collect();
    let real: Graph = deps.iter().map(|(name, d)| (name.clone(), d.intersection(&ours).cloned().collect())).collect();
    assert_eq!(documented(), real, "docs/ARCHITECTURE.md's crate graph differs from `cargo metadata`");
}

#[test]
fn heavy_crates_stay_where_the_map_puts_them() {
    let deps = normal_deps(&metadata());
    let has = |krate: &str, dep: &str| deps[krate].contains(dep);
    for light in ["catenary", "record", "datasets"] {
        for heavy in ["rerun", "polars", "plotters"] {
            assert!(!has(light, heavy), "{light} depends on {heavy}");
        }
    }
    for krate in ["replay", "analysis"] {
        assert!(!has(krate, "rand") && !has(krate, "datasets"), "{krate}: test-only generators and the simulator are dev-dependencies");
    }
    assert!(!has("analysis", "record"), "analysis reads frames, never logs");
    // The simulator and the replay engine meet only in the closed loop, above both.
    assert!(!has("datasets", "replay") && !has("replay", "datasets"), "datasets and replay are independent: the closed loop joins them");
    for dep in ["datasets", "replay", "analysis"] {
        assert!(has("closed-loop", dep), "closed-loop sits above {dep}");
        assert!(!deps[dep].contains("closed-loop"), "{dep} depends on closed-loop");
    }
    assert!(!has("replay", "polars") && !has("record", "polars"), "polars lives only in analysis");
    // DDS (RustDDS, and ros2-client should it come) only in the live crate and the binary.
    for (krate, d) in &deps {
        for dds in ["rustdds", "ros2-client"] {
            assert!(!d.contains(dds) || krate == "live" || krate == "catbench", "{krate} depends on {dds}: DDS lives only in `live` (and the binary)");
        }
    }
    assert!(has("live", "rustdds"), "the live crate is where DDS lives");
    assert!(!has("live", "rerun") && !has("live", "polars"), "live does not pull in the scene or the tables");
}
