//! A reference trajectory from a CSV file with the header `t,x,y,z,yaw,s`
//! (seconds from t0, metres, radians, half-span in metres), linearly
//! interpolated.
//!
//! Rules: t strictly increasing, every field finite, s > 0. Velocities are
//! the slopes of the current segment and accelerations are zero (a
//! piecewise-linear path); before the first and after the last row the
//! reference holds the end row at rest. Yaw is unwrapped on load (each step
//! taken the short way round) so a ±π crossing does not spin the robot.

use std::io::Read;
use std::path::{Path, PathBuf};

use catenary::{CatenarySetpoint, Vec3};

use super::Reference;
use crate::ScenarioError;

/// The required header fields, in order.
pub const CSV_HEADER: [&str; 6] = ["t", "x", "y", "z", "yaw", "s"];

/// One row: t, x, y, z, yaw (unwrapped), s.
type Row = [f64; 6];

/// A reference read from CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvReference {
    name: String,
    rows: Vec<Row>,
}

impl CsvReference {
    /// Read the reference in `path`.
    pub fn from_path(path: impl AsRef<Path>) -> Result<CsvReference, ScenarioError> {
        let path = path.as_ref();
        let io = |err| ScenarioError::Io { file: path.to_path_buf(), err };
        let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "csv".into());
        let file = std::fs::File::open(path).map_err(io)?;
        // A file is mapped, not copied (an hour at 100 Hz is 32 MB: the copy
        // and its pages cost more than the reading itself); what cannot be
        // mapped (a pipe) is read whole.
        // SAFETY: the map is read-only and private to this call; a reference
        // is not modified while it is read (a concurrent truncation would fault).
        if let Ok(map) = unsafe { memmap2::Mmap::map(&file) } {
            let parsed = Self::parse(&map, path.to_path_buf(), name, true);
            // Unmapping an hour's 32 MB takes milliseconds, which a pool
            // thread spends while the caller goes on (the replay starts).
            rayon::spawn(move || drop(map));
            return parsed;
        }
        Self::read(file, path.to_path_buf(), name)
    }

    /// Read a reference from any reader; `file` names it in errors.
    pub fn from_reader(reader: impl Read, file: impl Into<PathBuf>) -> Result<CsvReference, ScenarioError> {
        let file = file.into();
        let name = file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "csv".into());
        Self::read(reader, file, name)
    }

    /// The segment `i` with `t_i ≤ t < t_{i+1}`, for `t` strictly inside the
    /// rows' span. References are mostly sampled at a fixed rate, so the
    /// index guessed from the mean spacing is at most a step or two away;
    /// when it is not (an irregular file), a binary search finds it. Either
    /// way the answer is the one `partition_point` gives.
    fn segment(&self, t: f64) -> usize {
        let rows = &self.rows;
        let last = rows.len() - 1;
        let span = rows[last][0] - rows[0][0];
        let mut i = (((t - rows[0][0]) / span * last as f64) as usize).min(last - 1);
        for _ in 0..4 {
            if rows[i][0] > t {
                i -= 1;
            } else if rows[i + 1][0] <= t {
                i += 1;
            } else {
                return i;
            }
        }
        rows.partition_point(|r| r[0] <= t) - 1
    }

    /// The rows (t, x, y, z, yaw, s) with yaw unwrapped.
    pub fn rows(&self) -> &[[f64; 6]] {
        &self.rows
    }

    fn read(mut reader: impl Read, file: PathBuf, name: String) -> Result<CsvReference, ScenarioError> {
        // Reference files are small: read them whole, so line numbers can be
        // exact (csv reports a record after blank lines at the first blank).
        let mut bytes = Vec::new();
        reader.read_to_end(&mut bytes).map_err(|err| ScenarioError::Io { file: file.clone(), err })?;
        Self::parse(&bytes, file, name, true)
    }

    /// The reference in `bytes`: if `by_hand` and the text is [`plain`],
    /// split by hand (in pieces at once from [`PIECES_FROM_BYTES`]), else by
    /// the csv crate.
    fn parse(bytes: &[u8], file: PathBuf, name: String, by_hand: bool) -> Result<CsvReference, ScenarioError> {
        let pieces = (by_hand && bytes.len() >= PIECES_FROM_BYTES).then(|| rows_in_pieces(bytes, &file, PIECE_BYTES)).flatten();
        // The whole file is checked plain only when the pieces did not read it.
        let rows = if let Some(rows) = pieces {
            rows
        } else if let Some(text) = by_hand.then(|| plain(bytes)).flatten() {
            rows_by_hand(text, &file, true, true)?
        } else {
            let mut rows = Rows::new(&file, true);
            rows_by_csv(bytes, &mut rows)?;
            rows
        };
        let Rows { rows, header_seen, .. } = rows;
        if !header_seen {
            return Err(ScenarioError::BadHeader { file, line: 1, found: String::new() });
        }
        if rows.is_empty() {
            return Err(ScenarioError::Empty { file });
        }
        Ok(CsvReference { name, rows })
    }
}

/// From this size a file is read in pieces at once (an hour at 100 Hz is
/// 32 MB: its reading is on the replay's path before the first sample).
const PIECES_FROM_BYTES: usize = 1 << 20;
/// About how much of the file is one piece: a few dozen pieces for an hour,
/// so that the threads finish together.
const PIECE_BYTES: usize = 1 << 20;

/// The records of `text` (a [`plain`] file) split at newlines and commas
/// by hand, from its first line, which is the header if `header`. Time
/// order is checked and yaw unwrapped if `ordered`.
fn rows_by_hand<'f>(text: &str, file: &'f Path, header: bool, ordered: bool) -> Result<Rows<'f>, ScenarioError> {
    let mut rows = Rows::new(file, ordered);
    rows.header_seen = !header;
    rows.rows.reserve(text.len() / 48);
    let mut fields = Vec::with_capacity(8);
    let (bytes, mut at, mut n) = (text.as_bytes(), 0, 0u64);
    while at < bytes.len() {
        n += 1;
        if rows.header_seen
            && let Some((row, used)) = plain_row(&bytes[at..])
        {
            rows.push(n, row)?;
            at += used;
            continue;
        }
        let end = bytes[at..].iter().position(|&b| b == b'\n').map_or(bytes.len(), |i| at + i);
        let line = &text[at..end];
        at = end + 1;
        if line.is_empty() {
            continue;
        }
        fields.clear();
        let mut start = 0;
        for (i, b) in line.bytes().enumerate() {
            if b == b',' {
                fields.push(&line[start..i]);
                start = i + 1;
            }
        }
        fields.push(&line[start..]);
        rows.record(n, &fields)?;
    }
    Ok(rows)
}

/// A data line of six plain numbers, `t,x,y,z,yaw,s`, at the start of
/// `text`: no spaces, each field a whole decimal number (fast-float2,
/// correctly rounded, so the value is the one `str::parse` gives), ended by
/// `\n` or the end of the text, every value finite and s > 0. Gives the row
/// and the bytes it took (its `\n` included); `None` for anything else,
/// which [`Rows::record`] then reads field by field and reports. This is
/// the hour-long reference's every line: one pass, no search for the line's
/// end nor split first (the split and std's parse were 17 % of a replay's
/// instructions).
fn plain_row(text: &[u8]) -> Option<(Row, usize)> {
    let mut row = [0.0; 6];
    let mut at = 0;
    for (i, value) in row.iter_mut().enumerate() {
        let (v, used) = fast_float2::parse_partial::<f64, _>(&text[at..]).ok()?;
        *value = v;
        at += used;
        match (text.get(at), i == 5) {
            (None, true) => {}
            (Some(b'\n'), true) | (Some(b','), false) => at += 1,
            _ => return None,
        }
    }
    (row.iter().all(|v| v.is_finite()) && row[5] > 0.0).then_some((row, at))
}

/// A file read in pieces of whole lines, about `piece_bytes` each, at once
/// (rayon): each piece checked [`plain`] (so the UTF-8 check runs in
/// parallel too) and split by hand, then the pieces put end to end, and
/// time order checked and yaw unwrapped in one pass as the reading in order
/// does them: the same rows, bit for bit. `None` if a piece is not plain or
/// holds an error, or the order is wrong: the reading in order then finds
/// the first error and its line (or the csv crate reads the file).
fn rows_in_pieces<'f>(bytes: &[u8], file: &'f Path, piece_bytes: usize) -> Option<Rows<'f>> {
    use rayon::prelude::*;
    let cuts = piece_cuts(bytes, piece_bytes);
    let pieces: Vec<Option<Rows<'f>>> =
        cuts.par_windows(2).enumerate().map(|(k, w)| plain(&bytes[w[0]..w[1]]).and_then(|text| rows_by_hand(text, file, k == 0, false).ok())).collect();
    let pieces: Vec<Rows<'f>> = pieces.into_iter().collect::<Option<_>>()?;
    if !pieces.first()?.header_seen {
        return None;
    }
    let mut all = joined(pieces);
    for k in 1..all.len() {
        let prev = all[k - 1];
        if !follows(&prev, &mut all[k]) {
            return None;
        }
    }
    Some(Rows { file, rows: all, header_seen: true, ordered: true })
}

/// The pieces' rows end to end. The copies, the first touch of the new
/// rows' pages (zeroed by the allocator, not written first) and the pieces'
/// release run on both threads: done in turn they held the replay's one
/// thread for about 15 ms of an hour's reference while the other idled.
fn joined(pieces: Vec<Rows<'_>>) -> Vec<Row> {
    use rayon::prelude::*;
    let mut all: Vec<Row> = vec![[0.0; 6]; pieces.iter().map(|p| p.rows.len()).sum()];
    let mut slots = Vec::with_capacity(pieces.len());
    let mut rest = all.as_mut_slice();
    for piece in pieces {
        let (slot, after) = std::mem::take(&mut rest).split_at_mut(piece.rows.len());
        slots.push((slot, piece.rows));
        rest = after;
    }
    slots.into_par_iter().for_each(|(slot, rows)| slot.copy_from_slice(&rows));
    all
}

/// Where the pieces of `bytes` start, and its end: after a newline at least
/// `piece_bytes` after the last cut.
fn piece_cuts(bytes: &[u8], piece_bytes: usize) -> Vec<usize> {
    let (mut cuts, step) = (vec![0], piece_bytes.max(1));
    let mut at = step;
    while at < bytes.len() {
        let Some(i) = bytes[at..].iter().position(|&b| b == b'\n') else { break };
        at += i + 1;
        cuts.push(at);
        at += step;
    }
    if cuts.last() != Some(&bytes.len()) {
        cuts.push(bytes.len());
    }
    cuts
}

/// The file as text if it is UTF-8 without quotes, carriage returns or a
/// byte-order mark: then splitting it at commas and newlines by hand reads
/// what the csv crate reads (no field is quoted, every line ends at `\n`,
/// empty lines are not records).
fn plain(bytes: &[u8]) -> Option<&str> {
    let text = std::str::from_utf8(bytes).ok()?;
    // A fold into a byte, not `any` or a fold into a bool: it runs sixteen
    // bytes at a time, 2 ms for an hour at 100 Hz where those took 20.
    let special = bytes.chunks(4096).any(|c| c.iter().fold(0u8, |any, &b| any | u8::from(b == b'"') | u8::from(b == b'\r')) != 0);
    (!special && !text.starts_with('\u{feff}')).then_some(text)
}

/// The records as the csv crate reads them (quotes, `\r\n`), each with
/// its exact line.
fn rows_by_csv(bytes: &[u8], rows: &mut Rows) -> Result<(), ScenarioError> {
    let line_at = |pos: Option<&csv::Position>| -> u64 {
        let Some(p) = pos else { return 0 };
        let skipped = bytes.get(p.byte() as usize..).unwrap_or(&[]).iter().take_while(|b| matches!(b, b'\n' | b'\r'));
        p.line() + skipped.filter(|b| **b == b'\n').count() as u64
    };
    // Bytes, trimmed by hand: the csv crate's own trimming re-validates
    // and re-allocates every record. Invalid UTF-8 becomes U+FFFD, which
    // no number or header name holds.
    let mut rdr = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_reader(bytes);
    let mut record = csv::ByteRecord::new();
    let file = rows.file;
    while rdr.read_byte_record(&mut record).map_err(|e| ScenarioError::BadRecord {
        file: file.to_path_buf(),
        line: line_at(e.position()),
        reason: e.to_string(),
    })? {
        let fields: Vec<_> = record.iter().map(String::from_utf8_lossy).collect();
        rows.record(line_at(record.position()), &fields.iter().map(|f| f.as_ref()).collect::<Vec<_>>())?;
    }
    Ok(())
}

/// The rows read so far, checked, and if `ordered` checked for time order
/// and yaw unwrapped.
struct Rows<'f> {
    file: &'f Path,
    rows: Vec<Row>,
    header_seen: bool,
    ordered: bool,
}

impl<'f> Rows<'f> {
    fn new(file: &'f Path, ordered: bool) -> Self {
        Rows { file, rows: Vec::new(), header_seen: false, ordered }
    }

    /// Take in the record at `line` (from 1): the header first, then rows.
    fn record(&mut self, line: u64, fields: &[&str]) -> Result<(), ScenarioError> {
        let file = || self.file.to_path_buf();
        if !self.header_seen {
            let header: Vec<String> = fields.iter().map(|f| text(f)).collect();
            let header_ok = header.len() == 6 && header.iter().zip(CSV_HEADER).all(|(h, want)| h.trim_start_matches('\u{feff}') == want);
            if !header_ok {
                return Err(ScenarioError::BadHeader { file: file(), line, found: header.join(",") });
            }
            self.header_seen = true;
            return Ok(());
        }
        if fields.len() == 1 && fields[0].trim_ascii().is_empty() {
            return Ok(()); // a blank line
        }
        let row = row_of(fields, line, self.file)?;
        self.push(line, row)
    }

    /// Take in the checked data row at `line`.
    fn push(&mut self, line: u64, mut row: Row) -> Result<(), ScenarioError> {
        let file = || self.file.to_path_buf();
        if let Some(prev) = self.rows.last().filter(|_| self.ordered)
            && !follows(prev, &mut row)
        {
            let reason = format!("t must increase strictly, {} follows {}", row[0], prev[0]);
            return Err(ScenarioError::BadField { file: file(), line, field: "t", reason });
        }
        self.rows.push(row);
        Ok(())
    }
}

/// Whether `row` comes strictly after `prev` in time; if so, its yaw is
/// unwrapped from `prev`'s (the step taken the short way round). The one
/// rule of reading in order and of putting the pieces end to end.
fn follows(prev: &Row, row: &mut Row) -> bool {
    if row[0] <= prev[0] {
        return false;
    }
    let step = row[4] - prev[4];
    // Within ±3 rad, wrap_pi(step) is step itself, exactly ((step + π)/2π
    // floors to 0): most rows need no `floor` call (a libm call per row here).
    row[4] = prev[4] + if step.abs() < 3.0 { step } else { wrap_pi(step) };
    true
}

/// A field as text for a message: trimmed.
fn text(field: &str) -> String {
    field.trim_ascii().to_string()
}

/// One data record as a row: six finite numbers, s > 0.
fn row_of(record: &[&str], line: u64, file: &Path) -> Result<Row, ScenarioError> {
    let file = || file.to_path_buf();
    if record.len() != 6 {
        return Err(ScenarioError::BadRecord { file: file(), line, reason: format!("expected 6 fields, found {}", record.len()) });
    }
    let mut row = [0.0; 6];
    for (i, field) in CSV_HEADER.iter().enumerate() {
        let cell = record[i].trim_ascii();
        let value = cell.parse::<f64>().ok();
        let Some(value) = value else {
            return Err(ScenarioError::BadField { file: file(), line, field, reason: format!("`{}` is not a number", text(cell)) });
        };
        if !value.is_finite() {
            return Err(ScenarioError::BadField { file: file(), line, field, reason: format!("`{}` is not finite", text(cell)) });
        }
        row[i] = value;
    }
    if row[5] <= 0.0 {
        return Err(ScenarioError::BadField { file: file(), line, field: "s", reason: format!("half-span must be > 0, got {}", row[5]) });
    }
    Ok(row)
}

/// An angle wrapped to (−π, π].
fn wrap_pi(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let w = a - two_pi * ((a + std::f64::consts::PI) / two_pi).floor();
    if w <= -std::f64::consts::PI { w + two_pi } else { w }
}

fn setpoint_at_rest(r: &Row) -> CatenarySetpoint {
    CatenarySetpoint { lowest_point: Vec3::new(r[1], r[2], r[3]), yaw: r[4], half_span: r[5], ..Default::default() }
}

impl Reference for CsvReference {
    fn setpoint(&self, t: f64) -> CatenarySetpoint {
        let (first, last) = (&self.rows[0], &self.rows[self.rows.len() - 1]);
        if t.is_nan() || t <= first[0] {
            return setpoint_at_rest(first); // also NaN t
        }
        if t >= last[0] {
            return setpoint_at_rest(last);
        }
        let i = self.segment(t);
        let (r0, r1) = (&self.rows[i], &self.rows[i + 1]);
        let dt = r1[0] - r0[0];
        let f = (t - r0[0]) / dt;
        let lerp = |k: usize| r0[k] + f * (r1[k] - r0[k]);
        let slope = |k: usize| (r1[k] - r0[k]) / dt;
        CatenarySetpoint {
            lowest_point: Vec3::new(lerp(1), lerp(2), lerp(3)),
            velocity: Vec3::new(slope(1), slope(2), slope(3)),
            acceleration: Vec3::zeros(),
            yaw: lerp(4),
            yaw_rate: slope(4),
            yaw_accel: 0.0,
            half_span: lerp(5),
            half_span_rate: slope(5),
            half_span_accel: 0.0,
        }
    }
    fn duration(&self) -> Option<f64> {
        Some(self.rows[self.rows.len() - 1][0])
    }
    fn name(&self) -> &str {
        &self.name
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_yaw_step_within_three_radians_is_its_own_wrap() {
        // `follows` skips wrap_pi below 3 rad: it must be the identity there, bit for bit.
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let step = (x as f64 / u64::MAX as f64 * 2.0 - 1.0) * 3.0f64.next_down();
            assert_eq!(wrap_pi(step).to_bits(), step.to_bits(), "{step}");
        }
        for step in [0.0, -0.0, 1e-300, -1e-300, 3.0f64.next_down(), -3.0f64.next_down()] {
            assert_eq!(wrap_pi(step).to_bits(), step.to_bits(), "{step}");
        }
    }

    /// Both readers on `text`: the rows, or the error as the user sees it.
    fn both(text: &str) -> [Result<Vec<Row>, String>; 2] {
        [true, false].map(|by_hand| {
            let r = CsvReference::parse(text.as_bytes(), "r.csv".into(), "r".into(), by_hand);
            r.map(|r| r.rows).map_err(|e| e.to_string())
        })
    }

    /// Reading `text` in pieces of any size gives the rows of reading it in
    /// order, or defers to that reading (which then finds an error, or the
    /// csv crate reads a file that is not plain).
    fn assert_pieces_read_as_in_order(text: &str) {
        let file = Path::new("r.csv");
        let in_order = match plain(text.as_bytes()) {
            Some(plain) => rows_by_hand(plain, file, true, true).map_err(|e| e.to_string()),
            None => Err("not plain".into()),
        };
        let in_order = in_order.and_then(|r| if r.header_seen { Ok(r.rows) } else { Err("no header".into()) });
        for piece_bytes in [1, 7, 64, 1000, PIECE_BYTES] {
            match rows_in_pieces(text.as_bytes(), file, piece_bytes) {
                Some(pieces) => assert_eq!(Ok(pieces.rows), in_order, "{piece_bytes}: {text:?}"),
                // A header after blank lines is not in a first piece of one line: reading in order finds it.
                None => assert!(in_order.is_err() || text.starts_with('\n'), "{piece_bytes}: {text:?}: pieces failed on a good file"),
            }
        }
    }

    #[test]
    fn pieces_read_what_reading_in_order_reads() {
        // Yaw wrapping across the cut, t out of order on either side of it
        // or across it, a bad field in the second half, blank lines at the cut.
        let rows = |n: usize, f: &dyn Fn(usize) -> String| (0..n).map(f).collect::<Vec<_>>().join("\n");
        let wrapping = rows(400, &|i| format!("{},0,0,1,{},0.5", i, (i as f64 * 0.9) % 6.2 - 3.1));
        let mut backwards: Vec<String> = (0..400).map(|i| format!("{i},0,0,1,0,0.5")).collect();
        backwards.swap(200, 201);
        let mut bad = backwards.clone();
        bad.swap(200, 201);
        bad[300] = "300,0,zero,1,0,0.5".into();
        let mut late = backwards.clone();
        late.swap(200, 201);
        late.swap(398, 399);
        for body in [wrapping, backwards.join("\n"), bad.join("\n"), late.join("\n"), rows(400, &|i| format!("{i},0,0,1,0,0.5\n\n  "))] {
            assert_pieces_read_as_in_order(&format!("t,x,y,z,yaw,s\n{body}\n"));
        }
        let good = format!("t,x,y,z,yaw,s\n{}\n", rows(400, &|i| format!("{i},0,0,1,{},0.5", (i as f64 * 2.9).sin() * 3.0)));
        for piece_bytes in [1, 100, 1 << 20] {
            assert!(rows_in_pieces(good.as_bytes(), Path::new("r.csv"), piece_bytes).is_some(), "{piece_bytes}");
        }
        // Cuts fall after newlines, every byte in one piece.
        for (len, piece_bytes) in [(0, 4), (1, 4), (5000, 1), (5000, 64), (5000, 1 << 20)] {
            let bytes: Vec<u8> = (0..len).map(|i| if i % 13 == 12 { b'\n' } else { b'1' }).collect();
            let cuts = piece_cuts(&bytes, piece_bytes);
            if len == 0 {
                assert_eq!(cuts, [0]);
                continue;
            }
            assert_eq!((cuts[0], *cuts.last().unwrap()), (0, len));
            assert!(cuts.windows(2).all(|w| w[0] < w[1]), "{cuts:?}");
            assert!(cuts[1..cuts.len() - 1].iter().all(|&c| bytes[c - 1] == b'\n'), "{cuts:?}");
        }
    }

    #[test]
    fn splitting_by_hand_reads_what_the_csv_crate_reads() {
        let head = "t,x,y,z,yaw,s\n";
        let cases = [
            String::new(),
            "\n\n".into(),
            "t,x,y\n".into(),
            " t , x,y,z,yaw, s \n0,1,2,3,3.1,0.5".into(),
            format!("\n\n{head}\n0,1,2,3,0,0.5\n\n  \n1,1,2,3,-3.1,0.6\n\n"),
            format!("{head}0,1,2,3,0,0.5\n0,1,2,3,0,0.5\n"),
            format!("{head}0,1,2,3,0,0.5\n\n\n1,1,2\n"),
            format!("{head}0,1,2,3,0,0.5\n1,1,2,3,0,0.5,7\n"),
            format!("{head}\n\n0,one,2,3,0,0.5\n"),
            format!("{head}0,1,2,inf,0,0.5\n"),
            format!("{head}0,1,2,3,0,-1\n"),
            format!("{head}0,1,2,3,0,0.5\n,\n"),
            format!("{head}\n"),
            format!("{head}0,1,2,3,0,0.5\n1,\u{e9},2,3,0,0.5\n"),
            // Numbers at the edges of the grammar and of rounding, on the fast line path.
            format!("{head}+1,1.,.5,1E2,-0,0.5\n2,1e-400,4.9e-324,2.2250738585072011e-308,0.1234567890123456789012345,1e-3\n"),
            format!("{head}0,1,2,3,0,0.5\n1,1e309,2,3,0,0.5\n"),
            format!("{head}0,1, 2,3,0,0.5\n1,1,2,3,0,0.5 \n"),
            // The last line without its newline, and a line that is all newline.
            format!("{head}0,1,2,3,0,0.5\n\n1,1,2,3,0,0.6"),
        ];
        let odd = ["1e", "1e+", "0x10", "1_0", "--1", "+-1", ".", "-.", "1.2.3", "1e5e5", "NaN", "infinity", "-inf", "", "+", "-"];
        let odd_cases = odd.iter().map(|f| format!("{head}0,1,2,3,0,0.5\n1,{f},2,3,0,0.5\n"));
        // Random doubles as Display, LowerExp and 17 digits write them: the same bits either way.
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let random: Vec<String> = (0..300)
            .map(|i| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                let v = f64::from_bits(x & !(1 << 63)) * if i % 2 == 0 { 1.0 } else { -1.0 };
                let v = if v.is_finite() { v } else { 1.5 };
                format!("{i},{v},{v:e},{v:.17},{},0.5", v * 1e-3)
            })
            .collect();
        let cases: Vec<String> = cases.into_iter().chain(odd_cases).chain([format!("{head}{}\n", random.join("\n"))]).collect();
        for text in &cases {
            assert!(plain(text.as_bytes()).is_some(), "{text:?}");
            let [by_hand, by_csv] = both(text);
            assert_eq!(by_hand, by_csv, "{text:?}");
            assert_pieces_read_as_in_order(text);
        }
        // Where they would differ, the csv crate reads.
        for text in ["t,x,y,z,yaw,s\r\n0,1,2,3,0,0.5\r\n", "\"t\",x,y,z,yaw,s\n0,1,2,3,0,0.5\n", "\u{feff}t,x\n"] {
            assert_eq!(plain(text.as_bytes()), None, "{text:?}");
        }
        let bytes = b"t,x,y,z,yaw,s\n0,1,2,3,0,\xff\n";
        assert_eq!(plain(bytes), None);
        let by_csv = CsvReference::parse(bytes, "r.csv".into(), "r".into(), false).unwrap_err().to_string();
        assert_eq!(by_csv, "r.csv: line 2: field `s`: `\u{fffd}` is not a number");
    }
}
