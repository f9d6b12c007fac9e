//! OptiTrack Motive CSV exports (format 1.2x): row 1 holds `key,value` pairs
//! (`Rotation Type` must be `Quaternion`; `Length Units` is `Meters`,
//! `Centimeters` or `Millimeters`), row 2 is blank, rows 3–7 name each
//! column (`Type` = `Rigid Body`, `Name`, `ID`, `Rotation`/`Position`, axis
//! `X Y Z W` / `X Y Z`), then one row per frame: frame number, time in
//! seconds, cells. Motive is Y-up; positions and orientations are turned
//! Z-up keeping X: `(X, Y, Z)_zup = (x, −z, y)` and the quaternion's vector
//! part likewise. A frame with blank cells for a body (occluded) is a
//! dropout: skipped and counted, never a zero pose. Stamps are the time
//! column in nanoseconds from the take start. Frames out of time order (a
//! time before the row before's) are refused, naming the file and the
//! first such row ([`check_time_order`]): skipped, they would drop every
//! frame until the take's time came back.

pub mod reader;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::container::Damage;
use crate::container::Format;
use crate::error::{RecordError, Result};
use crate::import::{ImportReport, PoseSources, write_pose};
use crate::msg::{Header, Point, Pose, PoseStamped, Quaternion};
use crate::topics::WORLD_FRAME;
use crate::writer::LogWriter;

/// Column indices of one rigid body: qx qy qz qw px py pz.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyColumns {
    pub name: String,
    pub cols: [usize; 7],
}

/// The parsed header of a Motive export.
#[derive(Debug, Clone, PartialEq)]
pub struct MotiveHeader {
    pub settings: BTreeMap<String, String>,
    /// Metres per file unit.
    pub scale: f64,
    pub bodies: Vec<BodyColumns>,
}

pub(crate) fn csv_err(path: &Path, row: u64, what: impl Into<String>) -> RecordError {
    RecordError::Csv { path: PathBuf::from(path), row, what: what.into() }
}

/// Parse rows 1–7 (given as cell vectors).
pub fn parse_header(path: &Path, rows: &[Vec<String>]) -> Result<MotiveHeader> {
    if rows.len() < 7 {
        return Err(csv_err(path, rows.len() as u64 + 1, "file ends inside the 7 header rows"));
    }
    let settings: BTreeMap<String, String> =
        rows[0].chunks(2).filter(|kv| kv.len() == 2).map(|kv| (kv[0].trim().to_string(), kv[1].trim().to_string())).collect();
    if !settings.contains_key("Format Version") {
        return Err(csv_err(path, 1, "first cell is not \"Format Version\": not a Motive export"));
    }
    match settings.get("Rotation Type").map(String::as_str) {
        Some("Quaternion") | None => {}
        Some(other) => {
            return Err(csv_err(path, 1, format!("Rotation Type {other:?} is not supported; export quaternions")));
        }
    }
    let scale = match settings.get("Length Units").map(String::as_str) {
        Some("Meters") | None => 1.0,
        Some("Centimeters") => 0.01,
        Some("Millimeters") => 0.001,
        Some(other) => {
            return Err(csv_err(path, 1, format!("Length Units {other:?} is not Meters, Centimeters or Millimeters")));
        }
    };
    let expect = |row: usize, col: usize, want: &str| -> Result<()> {
        let got = rows[row].get(col).map(|s| s.trim()).unwrap_or("");
        if got == want { Ok(()) } else { Err(csv_err(path, row as u64 + 1, format!("column {} is {got:?}, expected {want:?}", col + 1))) }
    };
    expect(2, 1, "Type")?;
    expect(3, 1, "Name")?;
    expect(6, 0, "Frame")?;
    let cell = |row: usize, col: usize| rows[row].get(col).map(|s| s.trim()).unwrap_or("");
    let mut found: BTreeMap<String, [Option<usize>; 7]> = BTreeMap::new();
    let mut order = Vec::new();
    for col in 2..rows[6].len() {
        if cell(2, col) != "Rigid Body" {
            continue;
        }
        let name = cell(3, col).to_string();
        let slot = match (cell(5, col), cell(6, col)) {
            ("Rotation", "X") => 0,
            ("Rotation", "Y") => 1,
            ("Rotation", "Z") => 2,
            ("Rotation", "W") => 3,
            ("Position", "X") => 4,
            ("Position", "Y") => 5,
            ("Position", "Z") => 6,
            _ => continue,
        };
        if !found.contains_key(&name) {
            order.push(name.clone());
        }
        found.entry(name).or_default()[slot] = Some(col);
    }
    let mut bodies = Vec::new();
    for name in order {
        let slots = found[&name];
        let mut cols = [0; 7];
        for (i, s) in slots.iter().enumerate() {
            cols[i] = s.ok_or_else(|| {
                csv_err(
                    path,
                    7,
                    format!(
                        "rigid body {name}: no {} column",
                        ["Rotation X", "Rotation Y", "Rotation Z", "Rotation W", "Position X", "Position Y", "Position Z"][i]
                    ),
                )
            })?;
        }
        bodies.push(BodyColumns { name, cols });
    }
    if bodies.is_empty() {
        return Err(csv_err(path, 3, "no Rigid Body columns"));
    }
    Ok(MotiveHeader { settings, scale, bodies })
}

/// A Motive (Y-up) pose in file units turned into a Z-up pose in metres.
pub fn to_z_up(v: [f64; 7], scale: f64) -> Pose {
    let [qx, qy, qz, qw, px, py, pz] = v;
    Pose { position: Point { x: px * scale, y: -pz * scale, z: py * scale }, orientation: Quaternion { x: qx, y: -qz, z: qy, w: qw } }
}

fn pick<'a>(header: &'a MotiveHeader, path: &Path, wanted: Option<&str>, index: usize) -> Result<&'a BodyColumns> {
    let names = || header.bodies.iter().map(|b| b.name.as_str()).collect::<Vec<_>>().join(", ");
    match wanted {
        Some(w) => header.bodies.iter().find(|b| b.name == w).ok_or_else(|| csv_err(path, 4, format!("rigid body {w} not found; bodies present: {}", names()))),
        None if header.bodies.len() == 2 => Ok(&header.bodies[index]),
        None => Err(csv_err(path, 4, format!("{} rigid bodies; name A and B with --body-a/--body-b (present: {})", header.bodies.len(), names()))),
    }
}

/// Rows 1–7 of an export as cell vectors (the blank row 2 put back, which
/// the csv crate skips, so rows keep their numbers).
pub(crate) fn read_header_rows(path: &Path, rows: &mut impl Iterator<Item = csv::Result<csv::StringRecord>>) -> Result<Vec<Vec<String>>> {
    let mut head = Vec::new();
    while head.len() < 7 {
        match rows.next() {
            Some(Ok(r)) => head.push(r.iter().map(str::to_string).collect::<Vec<_>>()),
            Some(Err(e)) => return Err(csv_err(path, head.len() as u64 + 1, e.to_string())),
            None => break,
        }
        if head.len() == 2 && head[1].get(1).is_some_and(|c| c.trim() == "Type") {
            head.insert(1, Vec::new());
        }
    }
    Ok(head)
}

/// The stamp of a frame row whose time column is `time` at `line`, checked
/// against the frame before (`last`: its stamp, line and text), which it
/// then becomes: a time before the one before is the error.
pub(crate) fn check_frame_order(path: &Path, line: u64, time: &str, stamp: i64, last: &mut Option<(i64, u64, String)>) -> Result<()> {
    if let Some((prev, prev_line, prev_text)) = last.as_ref()
        && stamp < *prev
    {
        return Err(csv_err(
            path,
            line,
            format!(
                "column 2 (Time (Seconds)): {time} s is before row {prev_line}'s {prev_text} s: the frames are out of time order, and a Motive export out of order is refused (sort its frames by time)"
            ),
        ));
    }
    *last = Some((stamp, line, time.to_string()));
    Ok(())
}

/// Refuse a Motive export whose frames are not in time order (see
/// [`check_frame_order`]), by a pass over its time column. Rows that do not
/// parse are left to the reader, which skips and counts them.
pub fn check_time_order(path: &Path) -> Result<()> {
    let rdr = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_path(path).map_err(|e| csv_err(path, 0, e.to_string()))?;
    let mut rows = rdr.into_records();
    read_header_rows(path, &mut rows)?;
    let mut last = None;
    for (i, row) in rows.enumerate() {
        let Ok(row) = row else { continue };
        let time = row.get(1).map(str::trim).unwrap_or("");
        match time.parse::<f64>() {
            Ok(t) if t.is_finite() && t >= 0.0 => check_frame_order(path, i as u64 + 8, time, (t * 1e9).round() as i64, &mut last)?,
            _ => {}
        }
    }
    Ok(())
}

/// Import a Motive CSV: rows of A and B become pose messages.
pub fn import_csv(path: &Path, s: &PoseSources, out: &mut LogWriter) -> Result<ImportReport> {
    let mut rdr = csv::ReaderBuilder::new().has_headers(false).flexible(true).from_path(path).map_err(|e| csv_err(path, 0, e.to_string()))?;
    let mut rows = rdr.records();
    let head = read_header_rows(path, &mut rows)?;
    let header = parse_header(path, &head)?;
    let a = pick(&header, path, s.body_a.as_deref(), 0)?.clone();
    let b = pick(&header, path, s.body_b.as_deref(), 1)?.clone();
    let mut r = ImportReport {
        format: Format::MotiveCsv,
        poses_a: 0,
        poses_b: 0,
        other: 0,
        dropouts_a: 0,
        dropouts_b: 0,
        source_a: a.name.clone(),
        source_b: b.name.clone(),
        damage: Damage::default(),
    };
    let mut last = None;
    for (i, row) in rows.enumerate() {
        let line = i as u64 + 8;
        let row = row.map_err(|e| csv_err(path, line, e.to_string()))?;
        let time = row.get(1).map(str::trim).unwrap_or("");
        if time.is_empty() {
            return Err(csv_err(path, line, "column 2 (Time (Seconds)) is blank"));
        }
        let t: f64 = time.parse().map_err(|_| csv_err(path, line, format!("column 2 (Time (Seconds)): {time:?} is not a number")))?;
        if !t.is_finite() || t < 0.0 {
            return Err(csv_err(path, line, format!("column 2 (Time (Seconds)): {time:?} is not a time ≥ 0")));
        }
        let stamp = (t * 1e9).round() as i64;
        check_frame_order(path, line, time, stamp, &mut last)?;
        for (body, is_b) in [(&a, false), (&b, true)] {
            match body_cells(path, line, &row, body)? {
                Some(v) if v.iter().all(|x| x.is_finite()) => {
                    let pose = PoseStamped { header: Header::new(stamp, WORLD_FRAME), pose: to_z_up(v, header.scale) };
                    write_pose(out, is_b, &pose, stamp as u64)?;
                    *(if is_b { &mut r.poses_b } else { &mut r.poses_a }) += 1;
                }
                _ => *(if is_b { &mut r.dropouts_b } else { &mut r.dropouts_a }) += 1,
            }
        }
    }
    Ok(r)
}

/// A body's seven cells; `None` if any is blank (occluded).
pub(crate) fn body_cells(path: &Path, line: u64, row: &csv::StringRecord, body: &BodyColumns) -> Result<Option<[f64; 7]>> {
    let mut v = [0.0; 7];
    for (k, &col) in body.cols.iter().enumerate() {
        let cell = row.get(col).map(str::trim).unwrap_or("");
        if cell.is_empty() {
            return Ok(None);
        }
        v[k] = cell.parse().map_err(|_| {
            let field = ["Rotation X", "Rotation Y", "Rotation Z", "Rotation W", "Position X", "Position Y", "Position Z"][k];
            csv_err(path, line, format!("column {} ({} {field}): {cell:?} is not a number", col + 1, body.name))
        })?;
    }
    Ok(Some(v))
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "Format Version,1.23,Rotation Type,Quaternion,Length Units,Meters\n\n,Type,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body\n,Name,a,a,a,a,a,a,a\n,ID,1,1,1,1,1,1,1\n,,Rotation,Rotation,Rotation,Rotation,Position,Position,Position\nFrame,Time (Seconds),X,Y,Z,W,X,Y,Z\n";

    #[test]
    fn frames_out_of_time_order_are_refused_naming_the_first() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("take.csv");
        let rows = "0,0.00,0,0,0,1,0,1,0\n1,0.01,0,0,0,1,0,1,0\n2,x,0,0,0,1,0,1,0\n3,0.005,0,0,0,1,0,1,0\n4,0.001,0,0,0,1,0,1,0\n";
        std::fs::write(&path, format!("{HEAD}{rows}")).unwrap();
        let e = check_time_order(&path).unwrap_err().to_string();
        assert!(e.starts_with(&format!("{}:11: column 2 (Time (Seconds)): 0.005 s is before row 9's 0.01 s", path.display())), "{e}");
        assert!(e.contains("out of time order") && e.contains("refused"), "{e}");
        let e = crate::motive::reader::MotiveReader::open(&path).err().unwrap().to_string();
        assert!(e.contains("take.csv:11:"), "{e}");
        std::fs::write(&path, format!("{HEAD}0,0.00,0,0,0,1,0,1,0\n1,0.00,0,0,0,1,0,1,0\n2,x,0,0,0,1,0,1,0\n3,0.01,0,0,0,1,0,1,0\n")).unwrap();
        check_time_order(&path).unwrap();
    }

    #[test]
    fn y_up_becomes_z_up_keeping_x() {
        // A body 1 m forward (x), 2 m up (motive y), 3 m towards the viewer (motive z).
        let p = to_z_up([0.0, 0.0, 0.0, 1.0, 1000.0, 2000.0, 3000.0], 0.001);
        assert_eq!((p.position.x, p.position.y, p.position.z), (1.0, -3.0, 2.0));
        // A yaw about Motive's up axis (y) is a yaw about z after conversion.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let q = to_z_up([0.0, h, 0.0, h, 0.0, 0.0, 0.0], 1.0).orientation;
        assert_eq!((q.x, q.y, q.z, q.w), (0.0, -0.0, h, h));
    }
}
