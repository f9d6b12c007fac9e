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
//! `errors`) instead of ending the read. Rows out of time order are not
//! skipped: the pair is refused at open with the file and the first row
//! whose stamp is before the row before it ([`check_time_order`]), since
//! skipping them would drop every pose until the file's time came back.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::cdr;
use crate::container::{ChannelInfo, Container, Damage, Format, Probe, RawMessage};
use crate::error::{RecordError, Result};
use crate::msg::{Header, Point, Pose, PoseStamped, Quaternion, RosMessage};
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

/// Refuse a trajectory file whose rows are not in time order: the first
/// row whose stamp is before the stamp of the row before it is the error,
/// naming the file and both rows. Reads the stamps alone (the first field
/// of each pose line); a row whose stamp does not read is left to the
/// reader, which skips and counts it.
pub fn check_time_order(path: impl AsRef<Path>) -> Result<()> {
    let mut r = TrajectoryReader::open(path)?;
    let mut last: Option<(i64, u64, String)> = None;
    while let Some(line) = r.next_line() {
        if line.is_err() {
            // The reader meets the same error and reports it.
            return Ok(());
        }
        let Some((stamp, text)) = r.line_stamp() else { continue };
        if let Some((prev, prev_row, prev_text)) = &last
            && stamp < *prev
        {
            let unit = if r.format == TrajectoryFormat::Tum { "s" } else { "ns" };
            return Err(csv_err(
                &r.path,
                r.row,
                format!(
                    "stamp {text} {unit} is before row {prev_row}'s {prev_text} {unit}: the rows are out of time order, and a trajectory file out of order is refused (sort its rows by time)"
                ),
            ));
        }
        last = Some((stamp, r.row, text));
    }
    Ok(())
}

impl TrajectoryReader {
    /// The stamp of the current line (and its text), if it is a pose line
    /// whose stamp reads.
    fn line_stamp(&self) -> Option<(i64, String)> {
        let t = std::str::from_utf8(&self.line).ok()?.trim();
        if t.is_empty() || t.starts_with('#') {
            return None;
        }
        let (field, stamp) = match self.format {
            TrajectoryFormat::Tum => t.split_whitespace().next().map(|f| (f, seconds_to_ns(f)))?,
            TrajectoryFormat::Euroc => t.split(',').next().map(str::trim).map(|f| (f, parse_decimal_scaled(f, 0)))?,
        };
        stamp.ok().map(|s| (s, field.to_string()))
    }
}

/// Every pose of a trajectory file; the first bad line is the error.
pub fn read_trajectory(path: impl AsRef<Path>) -> Result<Vec<(i64, PoseStamped)>> {
    TrajectoryReader::open(path)?.collect()
}

mod pair;
#[cfg(test)]
mod tests;

pub use pair::TrajectoryPair;
