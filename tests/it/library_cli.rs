//! The library is the CLI: `analysis::replay_flight` (what a script or the
//! Python package calls) gives the very bytes `catbench replay --json` writes,
//! with the same layering of the log's metadata, `catbench.toml` and the
//! caller's choices.

use std::path::Path;

use crate::cli_support::{catbench, run, text};
use analysis::replay_flight::{open, replay_report};
use analysis::{StatsSink, Window};
use record::FlightInput;
use replay::{LoadChoice, Overrides};

fn simulate(dir: &Path, scenario: &str, seconds: &str) -> std::path::PathBuf {
    let log = dir.join(format!("{scenario}.mcap"));
    let out = run(catbench().args(["simulate", "--scenario", scenario, "--duration", seconds, "-q", "-o"]).arg(&log));
    assert!(out.status.success(), "simulate: {}", text(&out.stderr));
    log
}

/// `catbench replay LOG ARGS --json` run in `cwd`, and its JSON.
fn cli_json(cwd: &Path, log: &Path, args: &[&str]) -> Vec<u8> {
    let json = cwd.join("cli.json");
    let out = run(catbench().current_dir(cwd).arg("replay").arg(log).args(args).args(["-q", "--json"]).arg(&json));
    assert!(out.status.success(), "replay: {}", text(&out.stderr));
    std::fs::read(json).unwrap()
}

/// The same replay through the library, written as the CLI writes it.
fn library_json(dir: &Path, log: &Path, config: Option<&Path>, over: Overrides) -> Vec<u8> {
    let mut flight = open(&FlightInput::Log(log.to_path_buf()), config, |m| m, over).unwrap();
    let replayed =
        replay_report(&mut flight, StatsSink::new(Window::default()), &mut None::<analysis::LoadSink>, &mut |_, _| std::ops::ControlFlow::Continue(()))
            .unwrap();
    let json = dir.join("library.json");
    replayed.report.write(&json).unwrap();
    std::fs::read(json).unwrap()
}

#[test]
fn the_library_gives_the_clis_json_byte_for_byte_on_three_flights() {
    let dir = tempfile::tempdir().unwrap();
    let flower = simulate(dir.path(), "flower", "6");
    let umbrella = simulate(dir.path(), "umbrella", "8");
    assert_eq!(library_json(dir.path(), &flower, None, Overrides::default()), cli_json(dir.path(), &flower, &[]), "flower, the log's own set-up");
    let auto = Overrides { load: LoadChoice::Auto, ..Overrides::default() };
    assert_eq!(library_json(dir.path(), &umbrella, None, auto), cli_json(dir.path(), &umbrella, &["--load", "auto"]), "umbrella, --load auto");
    // A lab's catbench.toml: found in the working directory by the CLI, named to the library.
    let lab = tempfile::tempdir().unwrap();
    let toml = lab.path().join("catbench.toml");
    std::fs::write(&toml, "[cable]\nlength = 2.05\n[gains]\nkp = [1.1, 1.2, 1.3]\nmax_thrust = 4.5\n").unwrap();
    let from_file = library_json(lab.path(), &flower, Some(&toml), Overrides::default());
    assert_eq!(from_file, cli_json(lab.path(), &flower, &[]), "flower under ./catbench.toml");
    assert_ne!(from_file, cli_json(dir.path(), &flower, &[]), "the file changed the replay");
}
