//! What a command line names: flights. A log or a bag (a file, or a rosbag2
//! folder) is one flight; trajectory files (TUM, EuRoC) hold one body each,
//! so they pair up in order, A first; any other folder is an archive whose
//! flights are found inside it, recursively.

use std::path::{Path, PathBuf};

use crate::container::{Format, detect};
use crate::error::{RecordError, Result};

/// One flight to read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FlightInput {
    /// A log or a bag: a file, or a rosbag2 folder.
    Log(PathBuf),
    /// Two trajectory files: A's, then B's.
    Pair(PathBuf, PathBuf),
}

impl FlightInput {
    /// The path that names the flight (A's file for a pair).
    pub fn path(&self) -> &Path {
        match self {
            FlightInput::Log(p) | FlightInput::Pair(p, _) => p,
        }
    }

    /// How the flight is named in messages and summary rows.
    pub fn name(&self) -> String {
        match self {
            FlightInput::Log(p) => p.display().to_string(),
            FlightInput::Pair(a, b) => format!("{} + {}", a.display(), b.display()),
        }
    }
}

/// A batch of flights, and the entries of archives that are none.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Flights {
    pub flights: Vec<FlightInput>,
    /// Archive entries that could not be taken as flights, with why.
    pub rejected: Vec<(PathBuf, String)>,
}

fn is_trajectory(f: Format) -> bool {
    matches!(f, Format::Tum | Format::Euroc)
}

/// A folder that is one bag (a rosbag2 folder), not an archive.
pub fn is_bag_folder(dir: &Path) -> bool {
    dir.join("metadata.yaml").is_file()
}

/// The flights that `args` name. Trajectory files pair up in order, A
/// first; an odd number of them, or trajectory files given beside logs, is
/// an error (a usage error: the caller says so). Folders that are not bags
/// are archives, searched recursively: there, trajectory files pair up in
/// name order within their own folder, and what is no flight (an unknown
/// format, an odd trajectory file) is rejected with the reason.
pub fn flights(args: &[PathBuf]) -> Result<Flights> {
    let mut out = Flights::default();
    let mut trajectories = Vec::new();
    let mut logs = 0;
    for arg in args {
        if arg.is_dir() && !is_bag_folder(arg) {
            archive(arg, &mut out);
            logs += 1;
            continue;
        }
        let format = detect(arg)?;
        if is_trajectory(format) {
            trajectories.push(arg.clone());
        } else {
            out.flights.push(FlightInput::Log(arg.clone()));
            logs += 1;
        }
    }
    if !trajectories.is_empty() && logs > 0 {
        return Err(RecordError::bad_file(
            &trajectories[0],
            "a trajectory file given beside logs or bags: trajectory files come in pairs (A then B) and alone",
        ));
    }
    if trajectories.len() % 2 == 1 {
        let last = &trajectories[trajectories.len() - 1];
        let what = match trajectories.len() {
            1 => "one trajectory file alone: trajectory files pair up, A then B".to_string(),
            n => format!("{n} trajectory files: they pair up (A then B), so give an even number"),
        };
        return Err(RecordError::bad_file(last, what));
    }
    out.flights.extend(trajectories.chunks(2).map(|p| FlightInput::Pair(p[0].clone(), p[1].clone())));
    Ok(out)
}

/// The flights under an archive folder.
fn archive(dir: &Path, out: &mut Flights) {
    let mut entries: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(rd) => rd.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| !hidden(p)).collect(),
        Err(e) => {
            out.rejected.push((dir.to_path_buf(), e.to_string()));
            return;
        }
    };
    entries.sort();
    let mut trajectories = Vec::new();
    for path in entries {
        if path.is_dir() {
            if is_bag_folder(&path) {
                out.flights.push(FlightInput::Log(path));
            } else {
                archive(&path, out);
            }
            continue;
        }
        match detect(&path) {
            Ok(f) if is_trajectory(f) => trajectories.push(path),
            Ok(_) => out.flights.push(FlightInput::Log(path)),
            Err(e) => out.rejected.push((path, e.to_string())),
        }
    }
    let mut pairs = trajectories.chunks_exact(2);
    out.flights.extend(pairs.by_ref().map(|p| FlightInput::Pair(p[0].clone(), p[1].clone())));
    for odd in pairs.remainder() {
        out.rejected.push((odd.clone(), "a trajectory file without a partner in its folder (they pair up in name order, A then B)".into()));
    }
}

fn hidden(p: &Path) -> bool {
    p.file_name().is_some_and(|n| n.to_string_lossy().starts_with('.'))
}
