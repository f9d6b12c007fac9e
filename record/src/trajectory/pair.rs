//! Two trajectory files, A's and B's, read as one bag.

use super::*;

/// One body of a pair: its reader, next pose, channel.
struct Side {
    reader: TrajectoryReader,
    next: Option<(i64, PoseStamped)>,
    channel: Arc<ChannelInfo>,
    sequence: u32,
}

/// The trajectory files of A and B read as one bag: PoseStamped on
/// `/cf_a/pose` and `/cf_b/pose`, merged in stamp order (A first on equal
/// stamps), CDR-encoded, log time = stamp.
pub struct TrajectoryPair {
    /// A's file, then B's (a lone file is A's).
    sides: Vec<Side>,
    buf: Vec<u8>,
    damage: Damage,
    first_error: Option<RecordError>,
    topics: BTreeMap<String, String>,
}

fn pose_channel(topic: &str) -> Arc<ChannelInfo> {
    Arc::new(ChannelInfo {
        topic: topic.to_string(),
        message_encoding: "cdr".into(),
        metadata: BTreeMap::new(),
        schema_name: PoseStamped::TYPE.into(),
        schema_encoding: "ros2msg".into(),
        schema_data: PoseStamped::schema().as_bytes().to_vec(),
    })
}

impl Container for TrajectoryPair {
    fn formats() -> &'static [Format] {
        &[Format::Tum, Format::Euroc]
    }

    /// A TUM or EuRoC trajectory file, by its first lines.
    fn sniff(probe: &Probe<'_>) -> Option<Format> {
        let Probe::File { head, .. } = probe else { return None };
        match detect_trajectory(head)? {
            TrajectoryFormat::Tum => Some(Format::Tum),
            TrajectoryFormat::Euroc => Some(Format::Euroc),
        }
    }

    /// One file, read as A's poses.
    fn open(path: &Path, _: Format) -> Result<Self> {
        TrajectoryPair::single(path)
    }

    #[inline]
    fn next_raw(&mut self) -> Option<RawMessage<'_>> {
        self.next_message()
    }

    /// Rows are checked in stamp order when the files are opened (a row
    /// out of order is refused): a pair that opens is in time order.
    fn time_order(&self) -> crate::order::TimeOrder {
        crate::order::TimeOrder { time_ordered: Some(true), method: crate::order::OrderMethod::Checked, ..Default::default() }
    }

    /// Bad lines skipped so far (`undecodable`, with their errors).
    fn damage(&self) -> &Damage {
        &self.damage
    }

    fn damage_mut(&mut self) -> &mut Damage {
        &mut self.damage
    }

    /// `/cf_a/pose` and `/cf_b/pose`, both PoseStamped.
    fn topics(&self) -> &BTreeMap<String, String> {
        &self.topics
    }

    fn files(&self) -> Vec<PathBuf> {
        self.sides.iter().map(|s| s.reader.path().to_path_buf()).collect()
    }
}

impl TrajectoryPair {
    /// The next pose of A or B, whichever has the earlier stamp.
    fn next_message(&mut self) -> Option<RawMessage<'_>> {
        loop {
            // The earliest stamp; A first on equal stamps.
            let i = self.sides.iter().enumerate().filter_map(|(i, s)| s.next.as_ref().map(|n| (n.0, i))).min()?.1;
            let (stamp, pose) = self.sides[i].next.take().expect("chosen side has a pose");
            self.buf.clear();
            let encoded = cdr::encode_into(&pose, &mut self.buf);
            self.advance(i);
            match encoded {
                Ok(()) => {
                    let side = &mut self.sides[i];
                    let sequence = side.sequence;
                    side.sequence = side.sequence.wrapping_add(1);
                    return Some(RawMessage { channel: &side.channel, sequence, log_time: stamp as u64, publish_time: stamp as u64, data: &self.buf });
                }
                Err(e) => {
                    let path = self.sides[i].reader.path.clone();
                    let e = RecordError::bad_file(path, format!("pose at {stamp} ns: {e}"));
                    Self::skip(&mut self.damage, &mut self.first_error, e);
                }
            }
        }
    }

    /// Open A's and B's files (each TUM or EuRoC, found from its content).
    /// Fails when a file cannot be read, is not a trajectory, has a row out
    /// of time order ([`check_time_order`](super::check_time_order): the
    /// file and the first such row named), or its first pose line is bad;
    /// later bad lines are skipped and counted.
    pub fn open(a: impl AsRef<Path>, b: impl AsRef<Path>) -> Result<TrajectoryPair> {
        Self::open_files(&[a.as_ref(), b.as_ref()])
    }

    /// One file alone, read as A's poses (`catbench info` on one file).
    pub fn single(a: impl AsRef<Path>) -> Result<TrajectoryPair> {
        Self::open_files(&[a.as_ref()])
    }

    fn open_files(files: &[&Path]) -> Result<TrajectoryPair> {
        let side = |path: &Path, topic: &str| -> Result<Side> {
            super::check_time_order(path)?;
            let mut reader = TrajectoryReader::open(path)?;
            let next = match reader.next() {
                Some(Ok(first)) if first.0 >= 0 => first,
                Some(Ok(first)) => {
                    return Err(csv_err(path, reader.row, format!("stamp {} ns is negative: not a log time", first.0)));
                }
                Some(Err(e)) => return Err(e),
                None => return Err(csv_err(path, reader.row, "no poses in the file")),
            };
            Ok(Side { reader, next: Some(next), channel: pose_channel(topic), sequence: 0 })
        };
        let sides = files.iter().zip([POSE_A, POSE_B]).map(|(f, topic)| side(f, topic)).collect::<Result<Vec<Side>>>()?;
        let topics = [POSE_A, POSE_B][..sides.len()].iter().map(|t| (t.to_string(), PoseStamped::TYPE.to_string())).collect();
        Ok(TrajectoryPair { sides, buf: Vec::with_capacity(128), damage: Damage::default(), first_error: None, topics })
    }

    /// The bodies' names (file stems), A then B.
    pub fn bodies(&self) -> Vec<String> {
        self.sides.iter().map(|s| s.reader.body()).collect()
    }

    /// The first bad line met, for callers that refuse any.
    pub fn first_error(&self) -> Option<&RecordError> {
        self.first_error.as_ref()
    }

    /// Move `side` to its next good pose, counting bad lines.
    fn advance(&mut self, i: usize) {
        let side = &mut self.sides[i];
        side.next = loop {
            match side.reader.next() {
                None => break None,
                Some(Ok(p)) if p.0 >= 0 => break Some(p),
                Some(Ok(p)) => {
                    let e = csv_err(&side.reader.path, side.reader.row, format!("stamp {} ns is negative: not a log time", p.0));
                    Self::skip(&mut self.damage, &mut self.first_error, e);
                }
                Some(Err(e)) => {
                    let io = matches!(e, RecordError::Io { .. });
                    Self::skip(&mut self.damage, &mut self.first_error, e);
                    if io {
                        break None;
                    }
                }
            }
        };
    }

    fn skip(damage: &mut Damage, first: &mut Option<RecordError>, e: RecordError) {
        damage.undecodable += 1;
        damage.note(e.to_string());
        first.get_or_insert(e);
    }
}
