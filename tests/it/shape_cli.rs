//! `catbench shape` end to end: the binary's JSON against rows of the 40-digit
//! reference table `general.csv`, and exit code 2 with one line for
//! impossible geometry or malformed input.

use std::process::{Command, Output};

const GENERAL: &str = include_str!("../../catenary/tests/data/general.csv");

fn catbench(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_catbench")).args(args).output().expect("run catbench")
}

/// Rows of general.csv as (column → value) maps.
fn rows() -> Vec<std::collections::HashMap<String, f64>> {
    let mut lines = GENERAL.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines.map(|l| header.iter().map(|h| h.to_string()).zip(l.split(',').map(|v| v.parse().unwrap())).collect()).collect()
}

fn vec3(json: &serde_json::Value, key: &str) -> [f64; 3] {
    let a = json[key].as_array().unwrap_or_else(|| panic!("{key} is not an array: {json}"));
    assert_eq!(a.len(), 3, "{key}");
    [a[0].as_f64().unwrap(), a[1].as_f64().unwrap(), a[2].as_f64().unwrap()]
}

fn shape_json(r: &std::collections::HashMap<String, f64>, extra: &[&str]) -> serde_json::Value {
    // `{:?}` prints the shortest text that parses back to the same double.
    let a = format!("--a={:?},{:?},{:?}", r["ax"], r["ay"], r["az"]);
    let b = format!("--b={:?},{:?},{:?}", r["bx"], r["by"], r["bz"]);
    let l = format!("{:?}", r["length"]);
    let mut args = vec!["shape", &a, &b, "--length", &l, "--json"];
    args.extend_from_slice(extra);
    let out = catbench(&args);
    assert!(out.status.success(), "catbench {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
}

#[test]
fn json_matches_the_reference_table() {
    let rows = rows();
    // A row with the vertex inside and one with it outside.
    let inside = rows.iter().find(|r| r["vertex_inside"] == 1.0).unwrap();
    let outside = rows.iter().find(|r| r["vertex_inside"] == 0.0).unwrap();
    for r in [inside, outside] {
        let j = shape_json(r, &[]);
        assert!((j["a"].as_f64().unwrap() - r["a"]).abs() <= 1e-13 * r["a"]);
        assert_eq!(j["vertex_inside"].as_bool(), Some(r["vertex_inside"] == 1.0));
        let low = vec3(&j, "lowest_point");
        for (got, key) in low.iter().zip(["low_x", "low_y", "low_z"]) {
            assert!((got - r[key]).abs() <= 1e-11, "{key}: {got} vs {}", r[key]);
        }
        // Without --mass, forces are per unit weight, like the table.
        assert_eq!(j["force_unit"], "per_unit_weight");
        for (side, keys) in [("force_a", ["fa_x", "fa_y", "fa_z"]), ("force_b", ["fb_x", "fb_y", "fb_z"])] {
            for (got, key) in vec3(&j, side).iter().zip(keys) {
                assert!((got - r[key]).abs() <= 1e-11 * r["length"], "{key}: {got} vs {}", r[key]);
            }
        }
    }
    // With --mass the forces are in newtons: the table's times m g / ℓ.
    let r = inside;
    let mass = 0.056;
    let j = shape_json(r, &["--mass", "0.056", "--points", "5"]);
    assert_eq!(j["force_unit"], "N");
    let w = mass * 9.81 / r["length"];
    let fa = vec3(&j, "force_a");
    assert!((fa[2] - w * r["fa_z"]).abs() <= 1e-12, "{} vs {}", fa[2], w * r["fa_z"]);
    let fb = vec3(&j, "force_b");
    assert!((fa[2] + fb[2] + mass * 9.81).abs() <= 1e-12);
    let pts = j["points"].as_array().unwrap();
    assert_eq!(pts.len(), 5);
    assert!((pts[0][0].as_f64().unwrap() - r["ax"]).abs() < 1e-12);
    assert!((pts[4][2].as_f64().unwrap() - r["bz"]).abs() < 1e-12);
}

#[test]
fn text_output_names_every_quantity() {
    let out = catbench(&["shape", "--a", "0,-0.4,1", "--b", "0,0.4,1.2", "--length", "2", "--points", "3"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for word in ["a ", "lowest point", "vertex inside", "sag", "force on A", "force on B", "points (3"] {
        assert!(text.contains(word), "missing {word:?} in\n{text}");
    }
    let help = String::from_utf8(catbench(&["shape", "--help"]).stdout).unwrap();
    assert!(help.contains("catbench shape --a"), "help shows an example:\n{help}");
}

#[test]
fn impossible_geometry_exits_2_with_one_line() {
    let cases: [&[&str]; 4] = [
        // Taut: the ends are 2 m apart with a 2 m cable.
        &["shape", "--a", "0,-1,1", "--b", "0,1,1", "--length", "2"],
        // Impossible: farther apart than the cable.
        &["shape", "--a", "0,-1,1", "--b", "0,1,1.5", "--length", "2", "--json"],
        // Vertical: no horizontal span.
        &["shape", "--a", "0,0,0", "--b", "0,0,1", "--length", "2"],
        // Non-positive length.
        &["shape", "--a", "0,0,0", "--b", "0,1,1", "--length", "-2"],
    ];
    for args in cases {
        let out = catbench(args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(out.stdout.is_empty(), "{args:?}: nothing on stdout");
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: one line, got {err:?}");
    }
    let err = String::from_utf8(catbench(cases[0]).stderr).unwrap();
    assert!(err.contains("cable length"), "{err}");
    // One end above the other: said so, naming the flags, not as a "half-span".
    let err = String::from_utf8(catbench(cases[2]).stderr).unwrap();
    assert!(err.contains("vertically aligned") && err.contains("--a 0,0,0 --b 0,0,1") && !err.contains("half-span"), "{err}");
    // A malformed point is a usage error (clap's format): exit 2, naming the flag.
    let out = catbench(&["shape", "--a", "0,0", "--b", "0,1,1", "--length", "2"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.lines().next().unwrap().contains("--a"), "{err}");
}

/// The longest run of decimal digits in `text`.
fn longest_digit_run(text: &str) -> usize {
    text.split(|c: char| !c.is_ascii_digit()).map(str::len).max().unwrap_or(0)
}

#[test]
fn extreme_numbers_are_printed_compactly() {
    // 1e308 m over 0.8 m: beyond double precision (ℓ² overflows), said in
    // one line with the length as 1e308, not 309 digits, and not as taut.
    let out = catbench(&["shape", "--a", "0,-0.4,1", "--b", "0,0.4,1.2", "--length", "1e308"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "{err:?}");
    assert!(err.contains("--length 1e308") && err.contains("double precision") && !err.contains("apart"), "{err}");
    assert!(longest_digit_run(&err) < 20, "{err}");
    // A tiny length is taut, with the length as 1e-300.
    let err = String::from_utf8(catbench(&["shape", "--a", "0,-0.4,1", "--b", "0,0.4,1.2", "--length", "1e-300"]).stderr).unwrap();
    assert!(err.contains("cable length 1e-300 m") && longest_digit_run(&err) < 20, "{err}");
    // 1e150 m is within range: the text output prints its sag (≈ ℓ/2) and
    // the vertical forces in scientific notation, every other number as before.
    let out = catbench(&["shape", "--a", "0,-0.4,1", "--b", "0,0.4,1.2", "--length", "1e150"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(longest_digit_run(&text) < 20, "{text}");
    let sag = text.lines().find(|l| l.starts_with("sag")).unwrap();
    let value: f64 = sag.split_whitespace().nth(1).unwrap().parse().unwrap();
    assert!((value / 5e149 - 1.0).abs() < 1e-9, "{sag}");
}

#[test]
fn json_jacobian_matches_finite_differences_of_the_lowest_point_it_prints() {
    // A tilted cable with the vertex inside; each column against a central
    // difference of the binary's own lowest point (h = 1e-6 m).
    let (a, b, l) = ([0.1, -0.4, 1.0], [0.3, 0.5, 1.2], 2.0);
    let lowest = |a: [f64; 3], b: [f64; 3], l: f64| {
        let (fa, fb) = (format!("--a={:?},{:?},{:?}", a[0], a[1], a[2]), format!("--b={:?},{:?},{:?}", b[0], b[1], b[2]));
        let out = catbench(&["shape", &fa, &fb, "--length", &format!("{l:?}"), "--json"]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()
    };
    let j = lowest(a, b, l);
    let jac = &j["jacobian"];
    let h = 1e-6;
    for (key, end) in [("d_lowest_point_d_a", 0), ("d_lowest_point_d_b", 1)] {
        let m = jac[key].as_array().unwrap_or_else(|| panic!("{key}: {jac}"));
        assert_eq!(m.len(), 3, "{key}: three rows");
        for col in 0..3 {
            let shifted = |s: f64| {
                let (mut a2, mut b2) = (a, b);
                if end == 0 {
                    a2[col] += s
                } else {
                    b2[col] += s
                }
                vec3(&lowest(a2, b2, l), "lowest_point")
            };
            let (p, q) = (shifted(h), shifted(-h));
            for row in 0..3 {
                let fd = (p[row] - q[row]) / (2.0 * h);
                let got = m[row][col].as_f64().unwrap();
                assert!((got - fd).abs() < 1e-6, "{key}[{row}][{col}] = {got}, finite difference {fd}");
            }
        }
    }
    let dl = vec3(jac, "d_lowest_point_d_length");
    let (p, q) = (vec3(&lowest(a, b, l + h), "lowest_point"), vec3(&lowest(a, b, l - h), "lowest_point"));
    for row in 0..3 {
        assert!((dl[row] - (p[row] - q[row]) / (2.0 * h)).abs() < 1e-6, "d_length[{row}]");
    }
}

const LOADED: &str = include_str!("../../catenary/tests/data/loaded.csv");

/// Rows of loaded.csv: the mode, then (column → value).
fn loaded_rows() -> Vec<(String, std::collections::HashMap<String, f64>)> {
    let mut lines = LOADED.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            let mut fields = l.split(',');
            let mode = fields.next().unwrap().to_string();
            (mode, header[1..].iter().map(|h| h.to_string()).zip(fields.map(|v| v.parse().unwrap())).collect())
        })
        .collect()
}

#[test]
fn loaded_json_matches_the_reference_table() {
    // The table is in units of w = 1 N/m: a cable of mass ℓ/g, a load of
    // `load` newtons, i.e. load/g kg.
    let rows = loaded_rows();
    for mode in ["sliding", "fixed"] {
        let (_, r) = rows.iter().find(|(m, _)| m == mode).unwrap();
        let mass = format!("{:?}", r["length"] / 9.81);
        let load = format!("{:?}", r["load"] / 9.81);
        let hook = if mode == "fixed" { format!("fixed:{:?}", r["l1"]) } else { "sliding".into() };
        let j = shape_json(r, &["--mass", &mass, "--load", &load, "--hook", &hook]);
        assert!((j["a"].as_f64().unwrap() - r["a"]).abs() <= 1e-12 * r["a"], "{mode}: a {} vs {}", j["a"], r["a"]);
        assert!((j["hook_arc_length"].as_f64().unwrap() - r["l1"]).abs() <= 1e-10, "{mode}: l1");
        let total = r["length"] + r["load"];
        for (key, cols) in [("hook", ["hook_x", "hook_y", "hook_z"]), ("lowest_point", ["low_x", "low_y", "low_z"])] {
            for (got, col) in vec3(&j, key).iter().zip(cols) {
                assert!((got - r[col]).abs() <= 1e-10, "{mode} {col}: {got} vs {}", r[col]);
            }
        }
        for (key, cols) in [("force_a", ["fa_x", "fa_y", "fa_z"]), ("force_b", ["fb_x", "fb_y", "fb_z"])] {
            for (got, col) in vec3(&j, key).iter().zip(cols) {
                assert!((got - r[col]).abs() <= 1e-10 * total, "{mode} {col}: {got} vs {}", r[col]);
            }
        }
        // Today's keys are all still there.
        for key in ["vertex_inside", "vertex", "sag", "force_unit", "length", "mass", "span", "arc_length"] {
            assert!(!j[key].is_null(), "{mode}: {key} missing in {j}");
        }
    }
}

#[test]
fn bad_loads_and_hooks_exit_2_with_one_line_naming_the_flag() {
    let base = ["shape", "--a", "0,-0.3,1", "--b", "0,0.3,1", "--length", "2", "--mass", "0.0076"];
    let cases: [(&[&str], &str); 5] = [
        (&["--load", "-0.01"], "--load -0.01"),
        (&["--load", "0.02", "--hook", "fixed:0"], "--hook fixed:0"),
        (&["--load", "0.02", "--hook", "fixed:2"], "--hook fixed:2"),
        (&["--load", "0.02", "--hook", "fixed:2.5", "--json"], "--hook fixed:2.5"),
        (&["--load", "0.02", "--hook", "dangling"], "--hook dangling"),
    ];
    for (extra, named) in cases {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        let out = catbench(&args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(out.stdout.is_empty(), "{args:?}");
        let err = String::from_utf8(out.stderr).unwrap();
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err:?}");
        assert!(err.contains(named), "{args:?}: {err}");
    }
    // A sliding load prints the hook and its arc length in text too.
    let args: Vec<&str> = base.iter().chain(&["--load", "0.02"]).copied().collect();
    let text = String::from_utf8(catbench(&args).stdout).unwrap();
    assert!(text.contains("hook") && text.contains("(the hook)"), "{text}");
}
