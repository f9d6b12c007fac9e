//! A Motive CSV export read as a bag, so that `info`, `replay` and
//! `regress` take it directly: each frame row becomes one
//! `motion_capture_tracking_interfaces/msg/NamedPoseArray` on `/poses` (the
//! topic and type Crazyswarm2's mocap node publishes), with every rigid body
//! by name, Z-up in metres as the importer turns them; `--body-a/--body-b`
//! pick A and B. An occluded body (blank cells) is a NaN pose, which the
//! replay counts as a dropout. A row that does not parse is skipped and
//! counted in [`Damage`], naming its line; frames out of time order refuse
//! the file at open, naming the first such row
//! ([`crate::motive::check_time_order`]).

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::container::{ChannelInfo, Container, Damage, Format, Probe, RawMessage};
use crate::error::Result;
use crate::motive::{MotiveHeader, body_cells, check_time_order, csv_err, parse_header, read_header_rows, to_z_up};
use crate::msg::{Header, NamedPose, NamedPoseArray, Point, Pose, Quaternion, RosMessage};
use crate::topics::WORLD_FRAME;

/// The topic a Motive export's frames are read on.
pub const MOTIVE_TOPIC: &str = "/poses";

/// Streams a Motive export's frames; see the module doc.
pub struct MotiveReader {
    path: PathBuf,
    rows: csv::StringRecordsIntoIter<File>,
    header: MotiveHeader,
    line: u64,
    channel: Arc<ChannelInfo>,
    buf: Vec<u8>,
    damage: Damage,
    topics: BTreeMap<String, String>,
}

impl Container for MotiveReader {
    fn formats() -> &'static [Format] {
        &[Format::MotiveCsv]
    }

    /// A text file whose first line starts `Format Version,` (after a BOM).
    fn sniff(probe: &Probe<'_>) -> Option<Format> {
        let Probe::File { head, .. } = probe else { return None };
        String::from_utf8_lossy(head).trim_start_matches('\u{feff}').starts_with("Format Version,").then_some(Format::MotiveCsv)
    }

    fn open(path: &Path, _: Format) -> Result<Self> {
        MotiveReader::open(path)
    }

    #[inline]
    fn next_raw(&mut self) -> Option<RawMessage<'_>> {
        self.next_message()
    }

    /// Frames are checked in time order when the file is opened (a frame
    /// out of order is refused): a file that opens is in time order.
    fn time_order(&self) -> crate::order::TimeOrder {
        crate::order::TimeOrder { time_ordered: Some(true), method: crate::order::OrderMethod::Checked, ..Default::default() }
    }

    fn damage(&self) -> &Damage {
        &self.damage
    }

    fn damage_mut(&mut self) -> &mut Damage {
        &mut self.damage
    }

    fn topics(&self) -> &BTreeMap<String, String> {
        &self.topics
    }

    fn files(&self) -> Vec<PathBuf> {
        vec![self.path.clone()]
    }
}

impl MotiveReader {
    /// The next frame, or `None` at the end of the file.
    fn next_message(&mut self) -> Option<RawMessage<'_>> {
        loop {
            let row = self.rows.next()?;
            self.line += 1;
            match self.frame(row) {
                Ok(stamp) => {
                    return Some(RawMessage { channel: &self.channel, sequence: 0, log_time: stamp, publish_time: stamp, data: &self.buf });
                }
                Err(e) => {
                    self.damage.undecodable += 1;
                    self.damage.note(e.to_string());
                }
            }
        }
    }

    /// Open `path` and read its header (rows 1–7); a bad header, or frames
    /// out of time order, is an error naming the row.
    pub fn open(path: &Path) -> Result<MotiveReader> {
        check_time_order(path)?;
        let rdr = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_path(path).map_err(|e| csv_err(path, 0, e.to_string()))?;
        let mut rows = rdr.into_records();
        let head = read_header_rows(path, &mut rows)?;
        let header = parse_header(path, &head)?;
        let channel = Arc::new(ChannelInfo {
            topic: MOTIVE_TOPIC.into(),
            message_encoding: "cdr".into(),
            metadata: BTreeMap::new(),
            schema_name: NamedPoseArray::TYPE.into(),
            schema_encoding: "ros2msg".into(),
            schema_data: Vec::new(),
        });
        let topics = [(MOTIVE_TOPIC.to_string(), NamedPoseArray::TYPE.to_string())].into();
        Ok(MotiveReader { path: path.to_path_buf(), rows, header, line: 7, channel, buf: Vec::new(), damage: Damage::default(), topics })
    }

    /// Encode one frame row into `buf`; its stamp, ns.
    fn frame(&mut self, row: csv::Result<csv::StringRecord>) -> Result<u64> {
        let (path, line) = (self.path.as_path(), self.line);
        let row = row.map_err(|e| csv_err(path, line, e.to_string()))?;
        let time = row.get(1).map(str::trim).unwrap_or("");
        let t: f64 = time.parse().map_err(|_| csv_err(path, line, format!("column 2 (Time (Seconds)): {time:?} is not a number")))?;
        if !t.is_finite() || t < 0.0 {
            return Err(csv_err(path, line, format!("column 2 (Time (Seconds)): {time:?} is not a time ≥ 0")));
        }
        let stamp = (t * 1e9).round() as i64;
        let mut poses = Vec::with_capacity(self.header.bodies.len());
        for body in &self.header.bodies {
            let pose = match body_cells(path, line, &row, body)? {
                Some(v) => to_z_up(v, self.header.scale),
                None => occluded(),
            };
            poses.push(NamedPose { name: body.name.clone(), pose });
        }
        let msg = NamedPoseArray { header: Header::new(stamp, WORLD_FRAME), poses };
        self.buf.clear();
        crate::cdr::encode_into(&msg, &mut self.buf)?;
        Ok(stamp as u64)
    }
}

/// The pose of an occluded body: NaN, so that it is counted, never zero.
fn occluded() -> Pose {
    let n = f64::NAN;
    Pose { position: Point { x: n, y: n, z: n }, orientation: Quaternion { x: n, y: n, z: n, w: n } }
}
