//! One reader for every container. Each format is a folder of this crate
//! that implements one trait, [`Container`] — tell its files from their
//! contents ([`Container::sniff`]), open them, and stream their messages as
//! [`RawMessage`]s in log-time order with the topics, damage and files —
//! and is listed once, in [`containers!`]'s table below. The compiler then
//! says what a new one lacks. [`RawReader`] finds the format of a path from
//! its contents (magic bytes, a rosbag2 folder's `metadata.yaml` storage
//! identifier, the first line of a text file), never from its name,
//! whatever order its writer left the messages in (see [`crate::order`]):
//! each container orders by its own index, and one with no index to tell is
//! read through a bounded [`Window`]. Messages that still come out of order
//! are counted here, for every container, in [`TimeOrder::late_messages`].
//! Each container's own reader knows only its bytes; topic mapping and
//! decoding stay in [`crate::flight`].
//!
//! Adding a container: a folder with a type implementing [`Container`], a
//! [`Format`] row in `formats!` for each format it reads (its `info --json`
//! name), and its row in `containers!`.

mod raw;

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};

pub use raw::{ChannelInfo, Damage, MAX_CHUNK_BYTES, RawMessage};

use crate::bag1::Bag1Reader;
use crate::db3::Db3Reader;
use crate::error::{RecordError, Result};
use crate::input::FlightInput;
use crate::mcap::McapReader;
use crate::motive::reader::MotiveReader;
use crate::order::{OrderMethod, TimeOrder, Window};
use crate::trajectory::TrajectoryPair;

/// What [`Container::sniff`] is shown of a path: a folder, or a file with
/// its first bytes (up to 4 KiB).
#[derive(Debug, Clone, Copy)]
pub enum Probe<'a> {
    Folder(&'a Path),
    File { path: &'a Path, head: &'a [u8] },
}

/// One container format's reader. The instance methods are what
/// [`RawReader`] forwards; each reader keeps its own state behind them.
pub trait Container {
    /// Every format this container reads (those its [`Container::sniff`]
    /// and [`Container::refine`] can give).
    fn formats() -> &'static [Format]
    where
        Self: Sized;
    /// The format of the probed path, if this container reads it.
    fn sniff(probe: &Probe<'_>) -> Option<Format>
    where
        Self: Sized;
    /// Open `path`, found by [`Container::sniff`] to hold `format`. Fails only
    /// if nothing at `path` is readable as it; damage is reported as reading goes.
    fn open(path: &Path, format: Format) -> Result<Self>
    where
        Self: Sized;
    /// The next message in log-time order (or file order, when the
    /// container's [`TimeOrder::method`] says so), or `None` at the end.
    fn next_raw(&mut self) -> Option<RawMessage<'_>>;
    /// What the container's index says of its time order, and how it is read.
    fn time_order(&self) -> TimeOrder;
    /// What has been lost so far (complete once iteration has ended).
    fn damage(&self) -> &Damage;
    fn damage_mut(&mut self) -> &mut Damage;
    /// Every topic defined so far, with its type name.
    fn topics(&self) -> &BTreeMap<String, String>;
    /// The files being read.
    fn files(&self) -> Vec<PathBuf>;
    /// Metadata records (MCAP's; other containers have none of ours).
    fn metadata(&self) -> &[(String, BTreeMap<String, String>)] {
        &[]
    }
    /// The MCAP profile (`ros2` for ours and rosbag2's); `None` elsewhere.
    fn profile(&self) -> Option<&str> {
        None
    }
    /// The format once open (an MCAP file is told apart by its metadata).
    fn refine(&self, sniffed: Format) -> Format {
        sniffed
    }
}

/// Each format's variant, doc and `info --json` name, listed once.
macro_rules! formats {
    ($($(#[doc = $doc:literal])* $variant:ident => $name:literal,)*) => {
        /// The container a flight is read from (`catbench info --json`'s `format`).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Format {
            $($(#[doc = $doc])* $variant,)*
        }

        impl Format {
            /// The name `info --json` prints.
            pub fn name(self) -> &'static str {
                match self {
                    $(Format::$variant => $name,)*
                }
            }
        }
    };
}

formats! {
    /// A catbench flight log (MCAP with the `catbench` metadata record).
    Catbench => "catbench",
    /// Any other MCAP file.
    Mcap => "mcap",
    /// A rosbag2 bag with MCAP storage (a folder, or MCAP with the `rosbag2` record).
    Rosbag2Mcap => "rosbag2-mcap",
    /// A rosbag2 bag with sqlite3 storage (a folder, or a `.db3` file).
    Rosbag2Sqlite3 => "rosbag2-sqlite3",
    /// A ROS 1 bag (format 2.0).
    Rosbag1 => "rosbag1",
    /// A TUM trajectory file (one body).
    Tum => "tum",
    /// A EuRoC/ASL trajectory CSV (one body).
    Euroc => "euroc",
    /// An OptiTrack Motive CSV export (rigid bodies by name).
    MotiveCsv => "motive-csv",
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
/// its magic bytes or first line, asking each container in the order of
/// the table below. An MCAP file is told apart (ours, rosbag2's, other)
/// only once open, by its metadata records.
pub fn detect(path: &Path) -> Result<Format> {
    if path.is_dir() {
        return sniff(&Probe::Folder(path)).ok_or_else(|| {
            let storage = crate::db3::storage_of_folder(path).unwrap_or_default();
            RecordError::bad_file(path, format!("rosbag2 storage {storage:?} is not read (only mcap and sqlite3)"))
        });
    }
    let head = head_of(path)?;
    sniff(&Probe::File { path, head: &head }).ok_or_else(|| RecordError::bad_file(path, unknown_format_text(&head)))
}

/// The table of containers: each row is a variant of the reader enum and
/// the type implementing [`Container`], in the order [`detect`] asks them.
/// From it come the enum, detection, opening, and the forwarding of every
/// [`Container`] method (one `match`, statically dispatched: per message,
/// one branch).
macro_rules! containers {
    ($($variant:ident($ty:ty),)*) => {
        enum Inner {
            $($variant($ty),)*
        }

        fn sniff(probe: &Probe<'_>) -> Option<Format> {
            None $(.or_else(|| <$ty as Container>::sniff(probe)))*
        }

        fn open_inner(path: &Path, format: Format) -> Result<Inner> {
            $(if <$ty as Container>::formats().contains(&format) {
                return Ok(Inner::$variant(<$ty as Container>::open(path, format)?));
            })*
            unreachable!("every Format is read by a container of the table")
        }

        impl Inner {
            #[inline]
            fn next_raw(&mut self) -> Option<RawMessage<'_>> {
                match self { $(Inner::$variant(r) => r.next_raw(),)* }
            }
            fn time_order(&self) -> TimeOrder {
                match self { $(Inner::$variant(r) => r.time_order(),)* }
            }
            fn damage(&self) -> &Damage {
                match self { $(Inner::$variant(r) => r.damage(),)* }
            }
            fn damage_mut(&mut self) -> &mut Damage {
                match self { $(Inner::$variant(r) => r.damage_mut(),)* }
            }
            fn topics(&self) -> &BTreeMap<String, String> {
                match self { $(Inner::$variant(r) => r.topics(),)* }
            }
            fn files(&self) -> Vec<PathBuf> {
                match self { $(Inner::$variant(r) => r.files(),)* }
            }
            fn metadata(&self) -> &[(String, BTreeMap<String, String>)] {
                match self { $(Inner::$variant(r) => r.metadata(),)* }
            }
            fn profile(&self) -> Option<&str> {
                match self { $(Inner::$variant(r) => r.profile(),)* }
            }
            fn refine(&self, sniffed: Format) -> Format {
                match self { $(Inner::$variant(r) => r.refine(sniffed),)* }
            }
        }
    };
}

containers! {
    Mcap(McapReader),
    Bag1(Bag1Reader),
    Db3(Db3Reader),
    Motive(MotiveReader),
    Trajectory(TrajectoryPair),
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

/// The next message through the re-ordering window (a container with no
/// index to tell); out of line, off the common path.
#[inline(never)]
fn through_window<'a>(inner: &'a mut Inner, w: &'a mut Window) -> Option<RawMessage<'a>> {
    while w.wants_more() {
        match inner.next_raw() {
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
        let inner = open_inner(path, format)?;
        let format = inner.refine(format);
        Ok(Self::new(inner, format))
    }

    fn new(inner: Inner, format: Format) -> RawReader {
        let window = (inner.time_order().method == OrderMethod::Window).then(Window::default);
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
            None => inner.next_raw()?,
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
        TimeOrder { late_messages: self.late, ..self.inner.time_order() }
    }

    /// What has been lost so far (complete once iteration has ended).
    pub fn damage(&self) -> &Damage {
        self.inner.damage()
    }

    pub(crate) fn damage_mut(&mut self) -> &mut Damage {
        self.inner.damage_mut()
    }

    /// Metadata records (MCAP's; other containers have none of ours).
    pub fn metadata(&self) -> &[(String, BTreeMap<String, String>)] {
        self.inner.metadata()
    }

    /// The MCAP profile (`ros2` for ours and rosbag2's); `None` elsewhere.
    pub fn profile(&self) -> Option<&str> {
        self.inner.profile()
    }

    /// Every topic defined so far, with its type name.
    pub fn topics(&self) -> &BTreeMap<String, String> {
        self.inner.topics()
    }

    /// The topics seen so far as one line: `"/a (pkg/msg/T), /b (…)"`.
    pub fn topics_line(&self) -> String {
        topics_line(self.topics())
    }

    /// The files being read.
    pub fn files(&self) -> Vec<PathBuf> {
        self.inner.files()
    }
}

/// Topics as one line: `"/a (pkg/msg/T), /b (…)"`, or `none`.
pub fn topics_line(topics: &BTreeMap<String, String>) -> String {
    if topics.is_empty() {
        return "none".into();
    }
    topics.iter().map(|(t, s)| format!("{t} ({s})")).collect::<Vec<_>>().join(", ")
}

/// The error text for a file that is no known container.
fn unknown_format_text(head: &[u8]) -> String {
    if head.is_empty() {
        return "empty file: not a flight log or bag".into();
    }
    "unknown format: not MCAP (magic), a ROS 1 bag (#ROSBAG V2.0), an SQLite rosbag2 file, a TUM or EuRoC trajectory or a Motive CSV".into()
}
