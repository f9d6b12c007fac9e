//! `catbench simulate --rrd`: a simulated flight written straight to a Rerun
//! recording, with the true cable and lowest point beside the estimated ones,
//! accepted by the real Rerun tools.

use crate::rerun_support;

use std::process::Command;

use rerun_support as support;

#[test]
fn simulate_rrd_is_verified_and_holds_the_truth_beside_the_estimate() {
    let Some(python) = support::python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let (log, rrd) = (dir.path().join("line.mcap"), dir.path().join("line.rrd"));
    let out = Command::new(env!("CARGO_BIN_EXE_catbench"))
        .env_remove("RERUN")
        .args(["-q", "simulate", "--scenario", "line", "--duration", "6", "--rrd-rate", "10", "-o"])
        .arg(&log)
        .arg("--rrd")
        .arg(&rrd)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(log.exists(), "the flight log is still written");
    support::rrd_verify(&python, &rrd).expect("rerun rrd verify accepts the simulated flight's file");

    let summary = support::summarize_thinned(&python, &rrd, 10.0);
    let entities = &summary["entities"];
    for path in support::SCENE_ENTITIES.iter().chain(&["/world/cable/true", "/world/lowest_point/true", "/series/x/true"]) {
        assert!(entities.get(*path).is_some(), "{path} missing from the simulated flight's scene");
    }
    // 120 Hz mocap for 6 s: every sample in the plots, the 3-D scene at 10 Hz.
    let samples = entities["/series/x/estimated"]["scalar_count"].as_u64().unwrap();
    assert!((700..=721).contains(&samples), "6 s at 120 Hz: {samples}");
    let expected = summary["expected_scene_frames"].as_u64().unwrap();
    assert_eq!(entities["/world/cable/estimated"]["rows"].as_u64(), Some(expected));
    assert_eq!(entities["/world/cable/true"]["rows"].as_u64(), Some(expected));
}
