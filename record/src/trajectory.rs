//! Per-body trajectory files, one per quadrotor, as evo reads them:
//!
//! - **TUM** text: `timestamp tx ty tz qx qy qz qw` per line, separated by
//!   whitespace, the stamp in seconds as a decimal (`1403636579.758555699`,
//!   or evo's own `1.403636579758555651e+09`); `#` comment lines and blank
//!   lines are skipped.
//! - **EuRoC/ASL** CSV: `#timestamp [ns],p_x [m],p_y [m],p_z [m],q_w [],q_x
//!   [],q_y [],q_z [],…` (or EuRoC's `p_RS_R_x [m]`, `q_RS_w []`, …); the
//!   stamp is integer nanoseconds, the quaternion comes **w first** (TUM's
//!   comes w last); further columns are ignored.
//!
//! The format is found from the content ([`detect_trajectory`]), never from
//! the file name. Stamps keep full precision: the decimal text is turned
//! into integer nanoseconds exactly (no float on the way); digits beyond the
//! nanosecond are rounded half to even. Numbers are parsed as `f64` (correct
//! rounding, so bit for bit what evo's `float()` gives). A bad line (wrong
//! field count, a field that is not a number, a non-finite value, a zero
//! quaternion, a stamp before the previous line's) is a one-line
//! [`RecordError::Csv`] naming the file, line and column; stamps that go
//! backwards are such an error (equal stamps are accepted). The body's name
//! is the file stem ([`body_name`]).
//!
//! [`TrajectoryPair`] merges the files of A and B in stamp order into
//! CDR-encoded PoseStamped [`RawMessage`]s on `/cf_a/pose` and `/cf_b/pose`
//! (log time = stamp), so a pair reads like a bag: a bad line there is
//! skipped and counted in its [`Damage`] (`undecodable`, the error text in
//! `errors`) instead of ending the read.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::cdr;
use crate::error::{RecordError, Result};
use crate::msg::{Header, Point, Pose, PoseStamped, Quaternion, RosMessage};
use crate::reader::{ChannelInfo, Damage, RawMessage};
use crate::topics::{POSE_A, POSE_B, WORLD_FRAME};

/// Longest line accepted, bytes.
const MAX_LINE: u64 = 64 << 10;
const UTF8_BOM: &[u8] = b"\xef\xbb\xbf";
const TUM_COLUMNS: [&str; 8] = ["timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw"];
const EUROC_COLUMNS: [&str; 8] = ["#timestamp", "p_x", "p_y", "p_z", "q_w", "q_x", "q_y", "q_z"];

/// A trajectory file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrajectoryFormat {
    /// `timestamp tx ty tz qx qy qz qw`, seconds.
    Tum,
    /// `#timestamp [ns],p_x,p_y,p_z,q_w,q_x,q_y,q_z,…`, nanoseconds.
    Euroc,
}

/// The format of a trajectory file from its first bytes: EuRoC when the
/// first non-blank line is a `#timestamp` header with commas (or, without a
/// header, the first data line has at least 8 comma-separated numbers); TUM
/// when the first line that is not a comment has 8 whitespace-separated
/// numbers. `None` otherwise.
pub fn detect_trajectory(head: &[u8]) -> Option<TrajectoryFormat> {
    let head = head.strip_prefix(UTF8_BOM).unwrap_or(head);
    let text = match std::str::from_utf8(head) {
        Ok(t) => t,
        // A head cut inside a multi-byte character: keep the valid part.
        Err(e) if e.error_len().is_none() => std::str::from_utf8(&head[..e.valid_up_to()]).ok()?,
        Err(_) => return None,
    };
    let numeric = |f: &str| f.trim().parse::<f64>().is_ok();
    let mut first = true;
    for line in text.lines() {
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        if first && t.contains(',') && t.trim_start_matches(['#', ' ']).to_ascii_lowercase().starts_with("timestamp") && t.starts_with('#') {
            return Some(TrajectoryFormat::Euroc);
        }
        first = false;
        if t.starts_with('#') {
            continue;
        }
        if t.contains(',') {
            let fields: Vec<&str> = t.split(',').collect();
            return (fields.len() >= 8 && fields[..8].iter().all(|f| numeric(f))).then_some(TrajectoryFormat::Euroc);
        }
        let fields: Vec<&str> = t.split_whitespace().collect();
        return (fields.len() == 8 && fields.iter().all(|f| numeric(f))).then_some(TrajectoryFormat::Tum);
    }
    None
}

/// The body a trajectory file belongs to: its file stem (`cf1.tum` → `cf1`).
pub fn body_name(path: &Path) -> String {
    path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default()
}

/// A decimal number (`-12.5`, `1.4e+09`, `7`) times 10^`scale`, as an
/// integer, exactly; digits beyond the integer are rounded half to even.
/// `Err` with the reason when it is not a decimal or does not fit in i64.
pub fn parse_decimal_scaled(text: &str, scale: i32) -> std::result::Result<i64, &'static str> {
    let s = text.trim();
    let (negative, s) = match s.as_bytes().first() {
        Some(b'-') => (true, &s[1..]),
        Some(b'+') => (false, &s[1..]),
        _ => (false, s),
    };
    let (mantissa, exp) = match s.find(['e', 'E']) {
        Some(i) => (&s[..i], Some(&s[i + 1..])),
        None => (s, None),
    };
    let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
    if int.is_empty() && frac.is_empty() || !int.bytes().chain(frac.bytes()).all(|b| b.is_ascii_digit()) {
        return Err("not a decimal number");
    }
    let exp: i64 = match exp {
        None => 0,
        Some(exp) => {
            let digits = exp.strip_prefix(['+', '-']).unwrap_or(exp);
            if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
                return Err("not a decimal number");
            }
            // Beyond ±10⁷ the value is 0 or out of range anyway.
            let trimmed = digits.trim_start_matches('0');
            let e = if trimmed.len() > 7 { 10_000_000 } else { trimmed.parse().unwrap_or(0) };
            if exp.starts_with('-') { -e } else { e }
        }
    };
    // All digits, with the decimal point after `point` of them, then scaled.
    let digits: Vec<u8> = int.bytes().chain(frac.bytes()).map(|b| b - b'0').collect();
    let cut = int.len() as i64 + exp + i64::from(scale);
    let n = digits.len() as i64;
    let mut value: u128 = 0;
    let limit = i64::MAX as u128 + u128::from(negative);
    for i in 0..cut.max(0) {
        if i >= n && value == 0 {
            break; // only zeros left
        }
        let d = if i < n { digits[i as usize] } else { 0 };
        value = value * 10 + u128::from(d);
        if value > limit {
            return Err("out of range");
        }
    }
    // Round what lies past `cut`: half to even.
    let rest = |i: i64| {
        if i >= 0 && i < n { digits[i as usize] } else { 0 }
    };
    let first = rest(cut);
    let more = (cut.max(0) + 1..n).any(|i| rest(i) != 0) || (cut < 0 && digits.iter().any(|&d| d != 0));
    let up = match first {
        6..=9 => true,
        5 => more || value % 2 == 1,
        _ => false,
    };
    // With cut < 0, `first` is a leading zero: the value is below one half.
    let up = up && cut >= 0;
    if up {
        value += 1;
        if value > limit {
            return Err("out of range");
        }
    }
    Ok(if negative { (value as i128).wrapping_neg() as i64 } else { value as i64 })
}

/// Nanoseconds from decimal seconds, exactly (see [`parse_decimal_scaled`]).
pub fn seconds_to_ns(text: &str) -> std::result::Result<i64, &'static str> {
    parse_decimal_scaled(text, 9)
}

fn csv_err(path: &Path, row: u64, what: impl Into<String>) -> RecordError {
    RecordError::Csv { path: PathBuf::from(path), row, what: what.into() }
}

/// Streams the poses of one trajectory file: `(stamp_ns, PoseStamped)` in
/// file order, frame `world`. A bad line yields its error and reading goes
/// on with the next line (the stamp order is checked against the last good
/// line).
pub struct TrajectoryReader {
    path: PathBuf,
    format: TrajectoryFormat,
    input: BufReader<File>,
    line: Vec<u8>,
    row: u64,
    last_stamp: Option<i64>,
    done: bool,
}

impl TrajectoryReader {
    /// Open a file and find its format from its content.
    pub fn open(path: impl AsRef<Path>) -> Result<TrajectoryReader> {
        let path = path.as_ref();
        let mut file = File::open(path).map_err(|e| RecordError::io(path, e))?;
        let mut head = Vec::with_capacity(4096);
        (&mut file).take(4096).read_to_end(&mut head).map_err(|e| RecordError::io(path, e))?;
        let format = detect_trajectory(&head).ok_or_else(|| {
            RecordError::bad_file(path, "not a trajectory file: neither TUM (8 numbers a line: timestamp tx ty tz qx qy qz qw) nor EuRoC CSV (#timestamp [ns],p_x,p_y,p_z,q_w,q_x,q_y,q_z)")
        })?;
        Self::with_format(path, format)
    }

    /// Open a file known to be in `format`.
    pub fn with_format(path: impl AsRef<Path>, format: TrajectoryFormat) -> Result<TrajectoryReader> {
        let path = path.as_ref();
        let file = File::open(path).map_err(|e| RecordError::io(path, e))?;
        Ok(TrajectoryReader {
            path: path.to_path_buf(),
            format,
            input: BufReader::with_capacity(1 << 16, file),
            line: Vec::new(),
            row: 0,
            last_stamp: None,
            done: false,
        })
    }

    pub fn format(&self) -> TrajectoryFormat {
        self.format
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The body's name: the file stem.
    pub fn body(&self) -> String {
        body_name(&self.path)
    }

    /// The next line as text; `None` at the end.
    fn next_line(&mut self) -> Option<Result<()>> {
        if self.done {
            return None;
        }
        self.line.clear();
        let read = (&mut self.input).take(MAX_LINE + 1).read_until(b'\n', &mut self.line);
        match read {
            Ok(0) => {
                self.done = true;
                return None;
            }
            Ok(_) => {}
            Err(e) => {
                self.done = true;
                return Some(Err(RecordError::io(&self.path, e)));
            }
        }
        self.row += 1;
        if self.line.len() as u64 > MAX_LINE {
            self.done = true;
            return Some(Err(csv_err(&self.path, self.row, format!("line longer than {MAX_LINE} bytes"))));
        }
        if self.row == 1 && self.line.starts_with(UTF8_BOM) {
            self.line.drain(..UTF8_BOM.len());
        }
        Some(Ok(()))
    }

    /// Parse the current line: `None` for a comment, header or blank line.
    fn parse_line(&mut self) -> Option<Result<(i64, PoseStamped)>> {
        let (path, row) = (&self.path, self.row);
        let Ok(text) = std::str::from_utf8(&self.line) else {
            return Some(Err(csv_err(path, row, "not UTF-8 text")));
        };
        let t = text.trim();
        if t.is_empty() {
            return None;
        }
        if t.starts_with('#') {
            if self.format == TrajectoryFormat::Euroc
                && t.contains(',')
                && let Err(e) = check_euroc_header(path, row, t)
            {
                return Some(Err(e));
            }
            return None;
        }
        let (fields, names): (Vec<&str>, &[&str; 8]) = match self.format {
            TrajectoryFormat::Tum => {
                let f: Vec<&str> = t.split_whitespace().collect();
                if f.len() != 8 {
                    return Some(Err(csv_err(path, row, format!("{} fields, expected 8 (timestamp tx ty tz qx qy qz qw)", f.len()))));
                }
                (f, &TUM_COLUMNS)
            }
            TrajectoryFormat::Euroc => {
                let f: Vec<&str> = t.split(',').map(str::trim).collect();
                if f.len() < 8 {
                    return Some(Err(csv_err(path, row, format!("{} fields, expected at least 8 (#timestamp [ns],p_x,p_y,p_z,q_w,q_x,q_y,q_z)", f.len()))));
                }
                (f, &EUROC_COLUMNS)
            }
        };
        let column = |i: usize| format!("column {} ({})", i + 1, names[i]);
        let stamp = match self.format {
            TrajectoryFormat::Tum => seconds_to_ns(fields[0]),
            TrajectoryFormat::Euroc => parse_decimal_scaled(fields[0], 0),
        };
        let stamp = match stamp {
            Ok(s) => s,
            Err(why) => {
                let unit = if self.format == TrajectoryFormat::Tum { "seconds" } else { "nanoseconds" };
                return Some(Err(csv_err(path, row, format!("{}: {:?} is {why} ({unit} as a decimal)", column(0), fields[0]))));
            }
        };
        let mut v = [0f64; 7];
        for (k, slot) in v.iter_mut().enumerate() {
            let f = fields[k + 1];
            *slot = match f.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                Ok(_) => {
                    return Some(Err(csv_err(path, row, format!("{}: {f:?} is not finite", column(k + 1)))));
                }
                Err(_) => {
                    return Some(Err(csv_err(path, row, format!("{}: {f:?} is not a number", column(k + 1)))));
                }
            };
        }
        let orientation = match self.format {
            TrajectoryFormat::Tum => Quaternion { x: v[3], y: v[4], z: v[5], w: v[6] },
            TrajectoryFormat::Euroc => Quaternion { w: v[3], x: v[4], y: v[5], z: v[6] },
        };
        if [orientation.x, orientation.y, orientation.z, orientation.w].iter().all(|&c| c == 0.0) {
            return Some(Err(csv_err(path, row, "the quaternion is zero (no rotation is)")));
        }
        if let Some(last) = self.last_stamp.filter(|&l| stamp < l) {
            return Some(Err(csv_err(path, row, format!("stamp {} ns is before the previous pose's {last} ns (stamps must not go backwards)", stamp))));
        }
        self.last_stamp = Some(stamp);
        let pose = Pose { position: Point { x: v[0], y: v[1], z: v[2] }, orientation };
        Some(Ok((stamp, PoseStamped { header: Header::new(stamp, WORLD_FRAME), pose })))
    }
}

/// Check a EuRoC header's first 8 column names when they follow the
/// `p_…_x`, `q_…_w` pattern: positions x y z, then the quaternion w x y z.
fn check_euroc_header(path: &Path, row: u64, line: &str) -> Result<()> {
    let names: Vec<&str> = line.split(',').map(str::trim).collect();
    let want = [("p", "x"), ("p", "y"), ("p", "z"), ("q", "w"), ("q", "x"), ("q", "y"), ("q", "z")];
    for (i, (kind, axis)) in want.iter().enumerate() {
        let Some(name) = names.get(i + 1) else {
            return Ok(());
        };
        let base = name.split([' ', '[']).next().unwrap_or("").to_ascii_lowercase();
        let (Some(k), Some(a)) = (base.split('_').next(), base.rsplit('_').next()) else {
            return Ok(());
        };
        if !base.contains('_') || !matches!(k, "p" | "q") {
            return Ok(()); // not the p_/q_ naming: go by position, as evo does
        }
        if (k, a) != (*kind, *axis) {
            return Err(csv_err(path, row, format!("column {} is {name:?}, expected {kind}_{axis} (EuRoC order: p_x p_y p_z q_w q_x q_y q_z)", i + 2)));
        }
    }
    Ok(())
}

impl Iterator for TrajectoryReader {
    type Item = Result<(i64, PoseStamped)>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Err(e) = self.next_line()? {
                return Some(Err(e));
            }
            if let Some(item) = self.parse_line() {
                return Some(item);
            }
        }
    }
}

/// Every pose of a trajectory file; the first bad line is the error.
pub fn read_trajectory(path: impl AsRef<Path>) -> Result<Vec<(i64, PoseStamped)>> {
    TrajectoryReader::open(path)?.collect()
}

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

impl TrajectoryPair {
    /// Open A's and B's files (each TUM or EuRoC, found from its content).
    /// Fails when a file cannot be read, is not a trajectory, or its first
    /// pose line is bad; later bad lines are skipped and counted.
    pub fn open(a: impl AsRef<Path>, b: impl AsRef<Path>) -> Result<TrajectoryPair> {
        Self::open_files(&[a.as_ref(), b.as_ref()])
    }

    /// One file alone, read as A's poses (`catbench info` on one file).
    pub fn single(a: impl AsRef<Path>) -> Result<TrajectoryPair> {
        Self::open_files(&[a.as_ref()])
    }

    fn open_files(files: &[&Path]) -> Result<TrajectoryPair> {
        let side = |path: &Path, topic: &str| -> Result<Side> {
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

    /// The files, A then B.
    pub fn files(&self) -> Vec<PathBuf> {
        self.sides.iter().map(|s| s.reader.path().to_path_buf()).collect()
    }

    /// `/cf_a/pose` and `/cf_b/pose`, both PoseStamped.
    pub fn topics(&self) -> &BTreeMap<String, String> {
        &self.topics
    }

    /// Bad lines skipped so far (`undecodable`, with their errors).
    pub fn damage(&self) -> &Damage {
        &self.damage
    }

    pub(crate) fn damage_mut(&mut self) -> &mut Damage {
        &mut self.damage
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

    /// The next pose of A or B, whichever has the earlier stamp.
    #[allow(clippy::should_implement_trait)]
    pub fn next_raw(&mut self) -> Option<RawMessage<'_>> {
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
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn decimal_seconds_become_exact_nanoseconds() {
        for (text, ns) in [
            ("1403636579.758555699", 1_403_636_579_758_555_699),
            ("1403636579", 1_403_636_579_000_000_000),
            ("0.000000001", 1),
            (".5", 500_000_000),
            ("5.", 5_000_000_000),
            ("+2.25", 2_250_000_000),
            ("-0.5", -500_000_000),
            ("-0", 0),
            ("1.403636579758555651e+09", 1_403_636_579_758_555_651),
            ("1403636579758.555699E-3", 1_403_636_579_758_555_699),
            ("0.1e1", 1_000_000_000),
            ("9223372036.854775807", i64::MAX),
            ("-9223372036.854775808", i64::MIN),
            // Beyond the nanosecond: half to even.
            ("0.0000000005", 0),
            ("0.0000000015", 2),
            ("0.0000000025", 2),
            ("0.00000000250001", 3),
            ("0.0000000024999", 2),
            ("-0.0000000015", -2),
            ("1e-30", 0),
            ("0.00000000049", 0),
        ] {
            assert_eq!(seconds_to_ns(text), Ok(ns), "{text}");
        }
        for bad in ["", ".", "1.2.3", "abc", "1e", "1e+", "nan", "inf", "0x10", "1_000", "- 1", "9223372036.854775808", "1e19", "1e99999999999"] {
            assert!(seconds_to_ns(bad).is_err(), "{bad:?}");
        }
        assert_eq!(parse_decimal_scaled("1403636579758555699", 0), Ok(1_403_636_579_758_555_699));
        assert_eq!(parse_decimal_scaled("1e-99999999999", 0), Ok(0));
    }

    #[test]
    fn formats_are_found_from_content() {
        use TrajectoryFormat::*;
        assert_eq!(detect_trajectory(b"# comment\n\n1.5 1 2 3 0 0 0 1\n"), Some(Tum));
        assert_eq!(detect_trajectory(b"1.5\t1  2 3 0 0 0 1\r\n2 1 2 3 0 0"), Some(Tum));
        assert_eq!(detect_trajectory(b"#timestamp [ns],p_x [m],p_y [m],p_z [m],q_w [],q_x [],q_y [],q_z []\n1,2"), Some(Euroc));
        assert_eq!(detect_trajectory(b"\xef\xbb\xbf#timestamp, p_RS_R_x [m], p_RS_R_y [m]\n"), Some(Euroc));
        assert_eq!(detect_trajectory(b"1403636579758555699,1,2,3,1,0,0,0,9\n"), Some(Euroc));
        assert_eq!(detect_trajectory(b"1.5 1 2 3 0 0 0\n"), None);
        assert_eq!(detect_trajectory(b"Format Version,1.23,Take Name,x\n"), None);
        assert_eq!(detect_trajectory(b"\x89MCAP0\r\n"), None);
        assert_eq!(detect_trajectory(b"# only comments\n"), None);
    }

    #[test]
    fn tum_and_euroc_give_the_same_poses() {
        let dir = tempfile::tempdir().unwrap();
        let tum = write(
            dir.path(),
            "cf1.txt",
            "# timestamp tx ty tz qx qy qz qw\n\n1403636579.758555699 1 -2.5 3e-1 0.1 0.2 0.3 0.9\n1403636579.7585557 1 2 3 0 0 0 1\r\n",
        );
        let euroc = write(
            dir.path(),
            "data.csv",
            "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1]\n1403636579758555699,1,-2.5,3e-1,0.9,0.1,0.2,0.3,7\n1403636579758555700,1,2,3,1,0,0,0,7\n",
        );
        let a = read_trajectory(&tum).unwrap();
        let b = read_trajectory(&euroc).unwrap();
        assert_eq!(a, b);
        assert_eq!(a[0].0, 1_403_636_579_758_555_699);
        assert_eq!(a[0].1.header, Header::new(1_403_636_579_758_555_699, "world"));
        assert_eq!(a[0].1.pose.orientation, Quaternion { x: 0.1, y: 0.2, z: 0.3, w: 0.9 });
        assert_eq!(a[0].1.pose.position, Point { x: 1.0, y: -2.5, z: 0.3 });
        assert_eq!(TrajectoryReader::open(&tum).unwrap().body(), "cf1");
    }

    #[test]
    fn bad_lines_are_one_line_errors_naming_file_line_and_column() {
        let dir = tempfile::tempdir().unwrap();
        let good = "1 0 0 0 0 0 0 1\n";
        for (text, line, want) in [
            ("1 0 0 0 0 0 1\n", 1, "7 fields, expected 8"),
            ("1 0 0 0 0 0 0 1 9\n", 1, "9 fields"),
            ("1 0 zero 0 0 0 0 1\n", 1, "column 3 (ty): \"zero\" is not a number"),
            ("1x 0 0 0 0 0 0 1\n", 1, "column 1 (timestamp): \"1x\" is not a decimal number"),
            ("1 0 0 0 nan 0 0 1\n", 1, "column 5 (qx): \"nan\" is not finite"),
            ("1 0 0 inf 0 0 0 1\n", 1, "column 4 (tz): \"inf\" is not finite"),
            ("1 0 0 0 0 0 0 0\n", 1, "quaternion is zero"),
            ("1 0 0 0 0 -0 0 0.0\n", 1, "quaternion is zero"),
            ("2 0 0 0 0 0 0 1\n# c\n1.5 0 0 0 0 0 0 1\n", 3, "stamps must not go backwards"),
            ("1e30 0 0 0 0 0 0 1\n", 1, "out of range"),
        ] {
            let p = write(dir.path(), "t.tum", &format!("{good}{text}"));
            // The first line is good; detection sees TUM.
            let mut r = TrajectoryReader::open(&p).unwrap();
            assert!(r.next().unwrap().is_ok());
            let e = r.find_map(|x| x.err()).unwrap().to_string();
            assert!(e.starts_with(&format!("{}:{}: ", p.display(), line + 1)) && e.contains(want) && !e.contains('\n'), "{text:?}: {e}");
        }
        let p = write(dir.path(), "e.csv", "#timestamp [ns],p_x [m],p_y [m],p_z [m],q_x [],q_y [],q_z [],q_w []\n1,0,0,0,0,0,0,1\n");
        let e = read_trajectory(&p).unwrap_err().to_string();
        assert!(e.contains("e.csv:1: column 5 is \"q_x []\", expected q_w"), "{e}");
        let p = write(dir.path(), "e2.csv", "#timestamp [ns],p_x [m],p_y [m],p_z [m],q_w [],q_x [],q_y [],q_z []\n1.5,0,0,0,1,0,0\n");
        let e = read_trajectory(&p).unwrap_err().to_string();
        assert!(e.contains("e2.csv:2: 7 fields, expected at least 8"), "{e}");
        let p = write(dir.path(), "n.txt", "hello\n");
        let e = read_trajectory(&p).unwrap_err().to_string();
        assert!(e.contains("n.txt") && e.contains("not a trajectory file"), "{e}");
        // A bad line is skipped: reading goes on after it.
        let p = write(dir.path(), "s.tum", "1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0\n3 0 0 0 0 0 0 1\n");
        let r: Vec<_> = TrajectoryReader::open(&p).unwrap().collect();
        assert!(r[0].is_ok() && r[1].is_err() && r[2].as_ref().unwrap().0 == 3_000_000_000);
    }

    #[test]
    fn mangled_files_never_panic_and_errors_stay_one_line() {
        use rand::{RngExt, SeedableRng};
        let dir = tempfile::tempdir().unwrap();
        let tum = "# t x y z qx qy qz qw\n1403636579.758555699 1 2 3 0 0 0 1\n1403636579.8 1.5e-3 -2 3 0.1 0.2 0.3 0.9\n\n1403636580 0 0 0 0 0 1 0\n";
        let euroc = "#timestamp [ns],p_x [m],p_y [m],p_z [m],q_w [],q_x [],q_y [],q_z []\n1403636579758555699,1,2,3,1,0,0,0\n1403636579763555584,1,2,3,0.5,0.5,0.5,0.5,9\n";
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x7a7);
        let path = dir.path().join("m.txt");
        let alphabet = b"0123456789.,-+eE #\n\r\tnaif\xff\x00";
        for trial in 0..1000 {
            let mut b = if trial % 2 == 0 { tum } else { euroc }.as_bytes().to_vec();
            for _ in 0..rng.random_range(1..6) {
                let at = rng.random_range(0..b.len());
                match rng.random_range(0..3) {
                    0 => b[at] = alphabet[rng.random_range(0..alphabet.len())],
                    1 => {
                        b.remove(at);
                    }
                    _ => b.insert(at, alphabet[rng.random_range(0..alphabet.len())]),
                }
            }
            std::fs::write(&path, &b).unwrap();
            match read_trajectory(&path) {
                Ok(poses) => assert!(poses.windows(2).all(|w| w[0].0 <= w[1].0), "trial {trial}: stamps in order"),
                Err(e) => {
                    let e = e.to_string();
                    assert!(e.contains("m.txt") && !e.contains('\n'), "trial {trial}: {e}");
                }
            }
        }
    }

    #[test]
    fn a_pair_merges_in_stamp_order_as_cdr_poses() {
        let dir = tempfile::tempdir().unwrap();
        let a = write(dir.path(), "cf1.tum", "0.010 1 0 0 0 0 0 1\n0.030 2 0 0 0 0 0 1\nbad line\n0.050 3 0 0 0 0 0 1\n");
        let b = write(
            dir.path(),
            "cf2.csv",
            "#timestamp [ns],p_x,p_y,p_z,q_w,q_x,q_y,q_z\n10000000,-1,0,0,1,0,0,0\n20000000,-2,0,0,1,0,0,0\n60000000,-3,0,0,1,0,0,0\n",
        );
        let mut pair = TrajectoryPair::open(&a, &b).unwrap();
        assert_eq!(pair.bodies(), ["cf1".to_string(), "cf2".to_string()]);
        let mut got = Vec::new();
        while let Some(m) = pair.next_raw() {
            assert_eq!((m.channel.schema_name.as_str(), m.channel.message_encoding.as_str()), ("geometry_msgs/msg/PoseStamped", "cdr"));
            let p: PoseStamped = cdr::decode(m.data).unwrap();
            assert_eq!(p.header.stamp_ns as u64, m.log_time);
            got.push((m.channel.topic.clone(), m.log_time, p.pose.position.x));
        }
        let t = |s: &str| s.to_string();
        assert_eq!(
            got,
            [
                (t(POSE_A), 10_000_000, 1.0),
                (t(POSE_B), 10_000_000, -1.0),
                (t(POSE_B), 20_000_000, -2.0),
                (t(POSE_A), 30_000_000, 2.0),
                (t(POSE_A), 50_000_000, 3.0),
                (t(POSE_B), 60_000_000, -3.0)
            ]
        );
        assert_eq!(pair.damage().undecodable, 1);
        let e = pair.first_error().unwrap().to_string();
        assert!(e.contains("cf1.tum:3: 2 fields"), "{e}");
        // A file whose first pose is bad is refused at open.
        let c = write(dir.path(), "cf3.tum", "0.1 0 0 0 0 0 0 0\n");
        let e = TrajectoryPair::open(&a, &c).err().unwrap().to_string();
        assert!(e.contains("cf3.tum:1: the quaternion is zero"), "{e}");
    }
}
