//! The HTML report as a person sees it: rendered by headless Chromium with
//! every network path closed, it must draw its plots, and nothing in it may
//! point to a remote resource.
//!
//! Needs Chromium: `CATBENCH_CHROMIUM` if set (a path, which must exist),
//! else Debian's `/usr/bin/chromium` (installed by `.ci/run`); and the venv's
//! Python (`CATBENCH_PYTHON`, for Pillow). Missing either: skipped with a
//! note, unless `CI` is set.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The program `var` names (it must exist), else `default` if it exists.
fn tool(var: &str, default: &str) -> Option<PathBuf> {
    if let Some(p) = std::env::var_os(var).map(PathBuf::from) {
        assert!(p.exists(), "{var}={}: no such file", p.display());
        return Some(p);
    }
    let found = Some(PathBuf::from(default)).filter(|p| p.exists());
    if found.is_none() {
        assert!(std::env::var_os("CI").is_none(), "{var} / {default} missing on CI");
        eprintln!("note: {default} not found: skipping the Chromium report test");
    }
    found
}

fn chromium(program: &Path, extra: &[&str], page: &Path, profile: &Path) -> std::process::Output {
    Command::new(program)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            // No network: every request goes to a proxy where nothing listens.
            "--proxy-server=127.0.0.1:9",
            "--proxy-bypass-list=<-loopback>",
            "--window-size=1280,2400",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium runs")
}

/// Every attribute or CSS reference that a browser would fetch.
fn fetchable_references(html: &str) -> Vec<String> {
    let lower = html.to_ascii_lowercase();
    let mut found = Vec::new();
    for key in ["src=", "href=", "url(", "@import", "srcset="] {
        let mut from = 0;
        while let Some(i) = lower[from..].find(key) {
            let at = from + i + key.len();
            let value: String = lower[at..].chars().take(80).collect();
            let value = value.trim_start_matches(['"', '\'', ' ']);
            if !value.starts_with('#') && !value.starts_with("data:") {
                found.push(format!("{key}{value}"));
            }
            from = at;
        }
    }
    found
}

#[test]
fn the_report_renders_offline_with_its_plots_and_no_remote_reference() {
    let Some(browser) = tool("CATBENCH_CHROMIUM", "/usr/bin/chromium") else { return };
    let Some(py) = crate::python_support::python() else { return };
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("flight.mcap");
    let report = dir.path().join("report.html");
    let bin = env!("CARGO_BIN_EXE_catbench");
    let ok = |c: &mut Command| assert!(c.status().unwrap().success());
    ok(Command::new(bin).args(["-q", "simulate", "--scenario", "flower", "--cable", "chain", "--duration", "20", "-o"]).arg(&log));
    ok(Command::new(bin).args(["-q", "replay"]).arg(&log).arg("--report").arg(&report));

    let html = std::fs::read_to_string(&report).unwrap();
    assert_eq!(fetchable_references(&html), Vec::<String>::new(), "the report must not fetch anything");

    // The DOM after rendering: the plots are inline SVGs with drawn paths.
    let dom = chromium(&browser, &["--dump-dom"], &report, &dir.path().join("p1"));
    let dom = String::from_utf8_lossy(&dom.stdout);
    let svgs = dom.matches("<svg").count();
    assert!(svgs >= 6, "expected x, y, z, ψ, s plots and histograms, found {svgs} SVGs");
    assert!(dom.matches("<polyline").count() + dom.matches("<path").count() >= 10, "plots have no drawn series");

    // The screenshot: the page is really painted, with colored plot lines.
    let shot = dir.path().join("report.png");
    let out = chromium(&browser, &[&format!("--screenshot={}", shot.display())], &report, &dir.path().join("p2"));
    assert!(shot.exists(), "no screenshot: {}", String::from_utf8_lossy(&out.stderr));
    let px = Command::new(&py).arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/python/report_pixels.py")).arg(&shot).output().unwrap();
    assert!(px.status.success(), "{}", String::from_utf8_lossy(&px.stderr));
    let px: serde_json::Value = serde_json::from_slice(&px.stdout).unwrap();
    let total = px["width"].as_u64().unwrap() * px["height"].as_u64().unwrap();
    let inked = px["inked"].as_u64().unwrap();
    let colored = px["colored"].as_u64().unwrap();
    assert!(inked * 50 > total, "the page looks blank: {px}");
    assert!(colored > 2_000, "no colored plot lines drawn: {px}");
}

#[test]
fn remote_references_are_detected() {
    // The detector itself must catch what the report must not contain.
    let bad = r#"<img src="https://example.org/x.png"><link href='http://cdn/x.css'><style>@import "x.css"; a{background:url(http://x/y)}</style>"#;
    assert_eq!(fetchable_references(bad).len(), 4);
    let good = r##"<svg xmlns="http://www.w3.org/2000/svg"><use href="#p"/></svg><img src="data:image/png;base64,AA">"##;
    assert!(fetchable_references(good).is_empty());
}
