//! One reader for every container: [`RawReader`] finds the format of a path
//! from its contents (magic bytes, a rosbag2 folder's `metadata.yaml`
//! storage identifier, the first line of a text file), never from its name,
//! and streams its messages as [`RawMessage`]s in log-time order, whatever
//! the container and whatever order its writer left them in (see
//! [`crate::order`]): each container orders by its own index, and one with
//! no index to tell is read through a bounded [`Window`]. Messages that
//! still come out of order are counted here, for every container, in
//! [`TimeOrder::late_messages`]. Each container's own reader knows only its bytes; topic
//! mapping and decoding stay in [`crate::flight`].

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};

use crate::bag1::{self, Bag1Reader};
use crate::db3::{self, Db3Reader};
use crate::error::{RecordError, Result};
use crate::import::motive_reader::MotiveReader;
use crate::input::FlightInput;
use crate::order::{OrderMethod, TimeOrder, Window};
use crate::reader::{Damage, McapReader, RawMessage};
use crate::topics::METADATA_NAME;
use crate::trajectory::{TrajectoryFormat, TrajectoryPair, detect_trajectory};
use crate::wire::MAGIC;

/// The container a flight is read from (`catbench info --json`'s `format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// A catbench flight log (MCAP with the `catbench` metadata record).
    Catbench,
    /// Any other MCAP file.
    Mcap,
    /// A rosbag2 bag with MCAP storage (a folder, or MCAP with the `rosbag2` record).
    Rosbag2Mcap,
    /// A rosbag2 bag with sqlite3 storage (a folder, or a `.db3` file).
    Rosbag2Sqlite3,
    /// A ROS 1 bag (format 2.0).
    Rosbag1,
    /// A TUM trajectory file (one body).
    Tum,
    /// A EuRoC/ASL trajectory CSV (one body).
    Euroc,
    /// An OptiTrack Motive CSV export (rigid bodies by name).
    MotiveCsv,
}

impl Format {
    /// The name `info --json` prints.
    pub fn name(self) -> &'static str {
        match self {
            Format::Catbench => "catbench",
            Format::Mcap => "mcap",
            Format::Rosbag2Mcap => "rosbag2-mcap",
            Format::Rosbag2Sqlite3 => "rosbag2-sqlite3",
            Format::Rosbag1 => "rosbag1",
            Format::Tum => "tum",
            Format::Euroc => "euroc",
            Format::MotiveCsv => "motive-csv",
        }
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The first bytes of a file (up to 4 KiB), for detection.
pub(crate) fn head_of(path: &Path) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(path).map_err(|e| RecordError::io(path, e))?;
    if !meta.is_file() {
        return Err(RecordError::bad_file(path, "not a regular file"));
    }
    let mut f = std::fs::File::open(path).map_err(|e| RecordError::io(path, e))?;
    let mut head = vec![0u8; 4096];
    let mut n = 0;
    while n < head.len() {
        match f.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(RecordError::io(path, e)),
        }
    }
    head.truncate(n);
    Ok(head)
}

/// The container at `path`, from its contents: a folder by its
/// `metadata.yaml` storage identifier (else its files' magic), a file by
/// its magic bytes or first line. An MCAP file is told apart (ours,
/// rosbag2's, other) only once open, by its metadata records.
pub fn detect(path: &Path) -> Result<Format> {
    if path.is_dir() {
        return match db3::storage_of_folder(path).as_deref() {
            Some("sqlite3") => Ok(Format::Rosbag2Sqlite3),
            Some("mcap") | None => Ok(Format::Rosbag2Mcap),
            Some(other) => Err(RecordError::bad_file(path, format!("rosbag2 storage {other:?} is not read (only mcap and sqlite3)"))),
        };
    }
    let head = head_of(path)?;
    if head.starts_with(MAGIC) {
        Ok(Format::Mcap)
    } else if bag1::is_bag1(&head) {
        Ok(Format::Rosbag1)
    } else if db3::is_sqlite(&head) {
        Ok(Format::Rosbag2Sqlite3)
    } else if String::from_utf8_lossy(&head).trim_start_matches('\u{feff}').starts_with("Format Version,") {
        Ok(Format::MotiveCsv)
    } else {
        match detect_trajectory(&head) {
            Some(TrajectoryFormat::Tum) => Ok(Format::Tum),
            Some(TrajectoryFormat::Euroc) => Ok(Format::Euroc),
            None => Err(RecordError::bad_file(path, unknown_format_text(&head))),
        }
    }
}

enum Inner {
    Mcap(McapReader),
    Bag1(Bag1Reader),
    Db3(Db3Reader),
    Trajectory(TrajectoryPair),
    Motive(MotiveReader),
}

/// Streams the raw messages of any container; see the module doc.
pub struct RawReader {
    inner: Inner,
    format: Format,
    /// The re-ordering window, for a container with no index to tell.
    window: Option<Window>,
    /// The latest log time delivered, ns, and the messages delivered behind it.
    latest: u64,
    late: u64,
}

macro_rules! each {
    ($self:expr, $r:ident => $e:expr) => {
        match $self {
            Inner::Mcap($r) => $e,
            Inner::Bag1($r) => $e,
            Inner::Db3($r) => $e,
            Inner::Trajectory($r) => $e,
            Inner::Motive($r) => $e,
        }
    };
}

/// The next message through the re-ordering window (a container with no
/// index to tell); out of line, off the common path.
#[inline(never)]
fn through_window<'a>(inner: &'a mut Inner, w: &'a mut Window) -> Option<RawMessage<'a>> {
    while w.wants_more() {
        match each!(&mut *inner, r => r.next_raw()) {
            Some(m) => w.hold(m),
            None => w.end(),
        }
    }
    w.release()
}

impl RawReader {
    /// Open a log or a bag (file or rosbag2 folder) of any supported
    /// container, or one trajectory file (read as A's poses). Fails only if
    /// nothing at `path` is readable as one; damage is reported as reading
    /// goes.
    pub fn open(path: impl AsRef<Path>) -> Result<RawReader> {
        let path = path.as_ref();
        let format = detect(path)?;
        let inner = match format {
            Format::Catbench | Format::Mcap | Format::Rosbag2Mcap => Inner::Mcap(McapReader::open(path)?),
            Format::Rosbag2Sqlite3 => Inner::Db3(Db3Reader::open(path)?),
            Format::Tum | Format::Euroc => Inner::Trajectory(TrajectoryPair::single(path)?),
            Format::Rosbag1 => Inner::Bag1(Bag1Reader::open(path)?),
            Format::MotiveCsv => Inner::Motive(MotiveReader::open(path)?),
        };
        let format = match &inner {
            Inner::Mcap(r) if format == Format::Mcap => mcap_format(r),
            _ => format,
        };
        Ok(Self::new(inner, format))
    }

    fn new(inner: Inner, format: Format) -> RawReader {
        let window = (each!(&inner, r => r.time_order()).method == OrderMethod::Window).then(Window::default);
        RawReader { inner, format, window, latest: 0, late: 0 }
    }

    /// Open one flight: a log or bag, or a pair of trajectory files.
    pub fn open_input(input: &FlightInput) -> Result<RawReader> {
        match input {
            FlightInput::Log(p) => Self::open(p),
            FlightInput::Pair(a, b) => {
                let format = detect(a)?;
                Ok(Self::new(Inner::Trajectory(TrajectoryPair::open(a, b)?), format))
            }
        }
    }

    /// The container being read.
    pub fn format(&self) -> Format {
        self.format
    }

    /// The next message in log-time order, or `None` at the end. (Inlined
    /// into the readers above: per message, one branch and the late count.)
    #[inline]
    pub fn next_raw(&mut self) -> Option<RawMessage<'_>> {
        let RawReader { inner, window, latest, late, .. } = self;
        let m = match window {
            None => each!(inner, r => r.next_raw())?,
            Some(w) => through_window(inner, w)?,
        };
        if m.log_time < *latest {
            *late += 1;
        } else {
            *latest = m.log_time;
        }
        Some(m)
    }

    /// What the container's index says of its time order, how it is read,
    /// and the messages delivered out of order so far (complete once
    /// iteration has ended).
    pub fn time_order(&self) -> TimeOrder {
        TimeOrder { late_messages: self.late, ..each!(&self.inner, r => r.time_order()) }
    }

    /// What has been lost so far (complete once iteration has ended).
    pub fn damage(&self) -> &Damage {
        each!(&self.inner, r => r.damage())
    }

    pub(crate) fn damage_mut(&mut self) -> &mut Damage {
        each!(&mut self.inner, r => r.damage_mut())
    }

    /// Metadata records (MCAP's; other containers have none of ours).
    pub fn metadata(&self) -> &[(String, BTreeMap<String, String>)] {
        match &self.inner {
            Inner::Mcap(r) => r.metadata(),
            _ => &[],
        }
    }

    /// The MCAP profile (`ros2` for ours and rosbag2's); `None` elsewhere.
    pub fn profile(&self) -> Option<&str> {
        match &self.inner {
            Inner::Mcap(r) => r.profile(),
            _ => None,
        }
    }

    /// Every topic defined so far, with its type name.
    pub fn topics(&self) -> &BTreeMap<String, String> {
        each!(&self.inner, r => r.topics())
    }

    /// The topics seen so far as one line: `"/a (pkg/msg/T), /b (…)"`.
    pub fn topics_line(&self) -> String {
        let topics = self.topics();
        if topics.is_empty() {
            return "none".into();
        }
        topics.iter().map(|(t, s)| format!("{t} ({s})")).collect::<Vec<_>>().join(", ")
    }

    /// The files being read.
    pub fn files(&self) -> Vec<PathBuf> {
        match &self.inner {
            Inner::Mcap(r) => r.files().to_vec(),
            Inner::Bag1(r) => vec![r.path().to_path_buf()],
            Inner::Db3(r) => r.files().to_vec(),
            Inner::Trajectory(r) => r.files(),
            Inner::Motive(r) => vec![r.path().to_path_buf()],
        }
    }
}

/// A catbench log, a rosbag2 MCAP or another MCAP, from its metadata records.
fn mcap_format(r: &McapReader) -> Format {
    let names: Vec<&str> = r.metadata().iter().map(|(n, _)| n.as_str()).collect();
    if names.contains(&METADATA_NAME) {
        Format::Catbench
    } else if names.contains(&"rosbag2") {
        Format::Rosbag2Mcap
    } else {
        Format::Mcap
    }
}

/// The error text for a file that is no known container.
fn unknown_format_text(head: &[u8]) -> String {
    if head.is_empty() {
        return "empty file: not a flight log or bag".into();
    }
    "unknown format: not MCAP (magic), a ROS 1 bag (#ROSBAG V2.0), an SQLite rosbag2 file, a TUM or EuRoC trajectory or a Motive CSV".into()
}
