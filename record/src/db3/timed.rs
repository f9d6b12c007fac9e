//! A file whose rows are not in time order in id order, read in time order
//! through SQLite: keyset batches along the timestamp index, into the same
//! [`Batch`] as the id path, and resuming past damaged rows.
//!
//! A batch is the rows at the last row's time past its id (`timestamp = ?
//! AND id > ?`, an index search on both), then those at later times
//! (`timestamp > ?`), `ORDER BY timestamp, id`. One `(timestamp, id) > (?,
//! ?)` would search the index on the time alone and step over every row
//! tied with the last one at each batch. A file without an index on
//! `timestamp` has its keys sorted by SQLite a stretch at a time (a table
//! scan and a top-n sort of `(timestamp, id)` alone, at most
//! [`MAX_STRETCH`] keys held), then its rows fetched by id.

use std::cmp::Ordering;
use std::collections::VecDeque;

use rusqlite::types::Value;

use super::*;

/// Where a file read in time order is: after the key (timestamp, id) of
/// the last row read, `None` before the first.
#[derive(Debug, Default)]
pub(super) struct TimeKey {
    last: Option<(Value, i64)>,
    /// Rows skipped one by one past damage (see [`MAX_ROWS_SKIPPED`]).
    skipped: u32,
    /// Without a timestamp index: the next keys, sorted a stretch at a
    /// time, and whether the last stretch reached the end.
    queue: VecDeque<(Value, i64)>,
    exhausted: bool,
}

/// Keys sorted at once for a file without a timestamp index: an eighth of
/// its rows (so a few table scans in all), within these bounds.
const MIN_STRETCH: usize = 1 << 16;
const MAX_STRETCH: usize = 1 << 22;
/// The next keys after a key, without an index (row values: one scan).
const KEYS_AFTER: &str = "SELECT timestamp, id FROM messages WHERE (timestamp, id) > (?1, ?2) ORDER BY timestamp, id LIMIT ?3";
const KEYS_FIRST: &str = "SELECT timestamp, id FROM messages ORDER BY timestamp, id LIMIT ?1";
const ROW_BY_ID: &str = "SELECT id, topic_id, timestamp, data FROM messages WHERE id = ?1";

impl TimeKey {
    /// A row the direct scan gave (in time order).
    pub(super) fn delivered(&mut self, timestamp: i64, id: i64) {
        self.last = Some((Value::Integer(timestamp), id));
    }
}

/// Rows of one file skipped one by one (each a failed query and a probe,
/// tens of µs) before its rest is given up.
const MAX_ROWS_SKIPPED: u32 = 100_000;

/// One query of a batch, or of a probe.
#[derive(Debug, Clone, Copy)]
pub(super) enum Step {
    /// From the first row.
    First,
    /// At the last row's time, past its id.
    Ties,
    /// At later times than the last row's.
    Later,
    /// At or after a time (probing past damage).
    From,
}

pub(super) const ROW: &str = "id, topic_id, timestamp, data";
/// The key alone: answered from the (covering) timestamp index.
pub(super) const KEY: &str = "timestamp, id";

pub(super) fn sql(cols: &str, step: Step) -> String {
    let (filter, limit) = match step {
        Step::First => ("", 1),
        Step::Ties => ("WHERE timestamp = ?1 AND id > ?2", 3),
        Step::Later => ("WHERE timestamp > ?1", 2),
        Step::From => ("WHERE timestamp >= ?1", 2),
    };
    format!("SELECT {cols} FROM messages {filter} ORDER BY timestamp, id LIMIT ?{limit}")
}

/// How one query of a batch ended.
enum StepEnd {
    /// As many rows as asked for (or the batch is full of payload): more may follow.
    Full,
    /// Fewer: the step's range is read to its end.
    Short(usize),
    /// SQLite's error, or rows that did not advance (a damaged index).
    Fail(String),
}

/// SQLite's order of values (NULL, numbers, text, blobs); for the keys.
fn cmp_values(a: ValueRef<'_>, b: ValueRef<'_>) -> Ordering {
    let rank = |v: &ValueRef<'_>| match v {
        ValueRef::Null => 0,
        ValueRef::Integer(_) | ValueRef::Real(_) => 1,
        ValueRef::Text(_) => 2,
        ValueRef::Blob(_) => 3,
    };
    match (a, b) {
        (ValueRef::Integer(x), ValueRef::Integer(y)) => x.cmp(&y),
        (ValueRef::Integer(x), ValueRef::Real(y)) => (x as f64).total_cmp(&y),
        (ValueRef::Real(x), ValueRef::Integer(y)) => x.total_cmp(&(y as f64)),
        (ValueRef::Real(x), ValueRef::Real(y)) => x.total_cmp(&y),
        (ValueRef::Text(x), ValueRef::Text(y)) | (ValueRef::Blob(x), ValueRef::Blob(y)) => x.cmp(y),
        _ => rank(&a).cmp(&rank(&b)),
    }
}

/// A key's value, owned (text that is no UTF-8 made so, lossily).
fn owned(v: ValueRef<'_>) -> Value {
    match v {
        ValueRef::Null => Value::Null,
        ValueRef::Integer(i) => Value::Integer(i),
        ValueRef::Real(r) => Value::Real(r),
        ValueRef::Text(t) => Value::Text(String::from_utf8_lossy(t).into_owned()),
        ValueRef::Blob(b) => Value::Blob(b.to_vec()),
    }
}

/// Whether the key `(time, id)` comes after `last`.
fn after(time: ValueRef<'_>, id: i64, last: Option<&(Value, i64)>) -> bool {
    last.is_none_or(|(t, i)| cmp_values(time, t.into()).then(id.cmp(i)) == Ordering::Greater)
}

fn describe(last: &Option<(Value, i64)>) -> String {
    match last {
        None => "the start".into(),
        Some((Value::Integer(t), id)) => format!("time {t} ns, id {id}"),
        Some((t, id)) => format!("time {t:?}, id {id}"),
    }
}

/// Copy the next rows of `cur` in time order into `batch`; on an SQLite
/// error, note it and move past the unreadable rows (or end the file).
/// `cur.next_id` is `None` once the file is read.
pub(super) fn fill_by_time(cur: &mut Cursor, meta: &FileMeta, batch: &mut Batch, limit: usize, damage: &mut Damage) {
    if cur.next_id.is_none() {
        return;
    }
    if meta.index.is_none() {
        fill_unindexed(cur, meta, batch, limit, damage);
        return;
    }
    let steps: &[Step] = if cur.time.as_ref().is_some_and(|k| k.last.is_some()) { &[Step::Ties, Step::Later] } else { &[Step::First] };
    let mut want = limit;
    for &step in steps {
        match run_step(cur, meta, batch, step, want, damage) {
            StepEnd::Full => return,
            StepEnd::Short(n) if matches!(step, Step::Ties) => want -= n,
            StepEnd::Short(_) => {
                cur.next_id = None;
                return;
            }
            StepEnd::Fail(e) => {
                resume_by_time(cur, meta, &e, damage);
                return;
            }
        }
    }
}

/// One query of a batch: at most `want` rows after the last key.
fn run_step(cur: &mut Cursor, meta: &FileMeta, batch: &mut Batch, step: Step, want: usize, damage: &mut Damage) -> StepEnd {
    let key = cur.time.get_or_insert_with(TimeKey::default);
    let mut stmt = match cur.conn.prepare(&sql(ROW, step)) {
        Ok(s) => s,
        Err(e) => return StepEnd::Fail(e.to_string()),
    };
    let n = want as i64;
    let rows = match (step, &key.last) {
        (Step::Ties, Some((t, id))) => stmt.query((t, id, n)),
        (Step::Later | Step::From, Some((t, _))) => stmt.query((t, n)),
        _ => stmt.query((n,)),
    };
    let mut rows = match rows {
        Ok(r) => r,
        Err(e) => return StepEnd::Fail(e.to_string()),
    };
    let (mut fetched, mut advanced) = (0usize, false);
    loop {
        let row = match rows.next() {
            Ok(Some(row)) => row,
            Ok(None) => break,
            Err(e) => return StepEnd::Fail(e.to_string()),
        };
        fetched += 1;
        // The statement has its four columns: `_unwrap` cannot panic.
        let (ValueRef::Integer(id), time) = (row.get_ref_unwrap(0), row.get_ref_unwrap(2)) else {
            continue;
        };
        if !after(time, id, key.last.as_ref()) {
            continue; // out of order: a damaged index; never go back
        }
        advanced = true;
        key.last = Some((owned(time), id));
        cur.rows_seen += 1;
        take(row, id, time, meta, batch, damage);
        if batch.data.len() >= BATCH_BYTES {
            return StepEnd::Full;
        }
    }
    if fetched > 0 && !advanced {
        return StepEnd::Fail("rows that do not come after it (a damaged index)".into());
    }
    if fetched < want { StepEnd::Short(fetched) } else { StepEnd::Full }
}

/// The next rows of a file without a timestamp index: the next stretch of
/// keys sorted when the last is used up, then the rows fetched by id.
fn fill_unindexed(cur: &mut Cursor, meta: &FileMeta, batch: &mut Batch, limit: usize, damage: &mut Damage) {
    let key = cur.time.get_or_insert_with(TimeKey::default);
    if key.queue.is_empty() {
        if key.exhausted {
            cur.next_id = None;
            return;
        }
        let n = meta.count.map_or(MIN_STRETCH, |c| usize::try_from(c / 8).unwrap_or(MAX_STRETCH)).clamp(MIN_STRETCH, MAX_STRETCH);
        if let Err(e) = next_keys(&cur.conn, key, n) {
            // Each stretch is a scan of the whole table: past a failure no
            // other would read (the order check read it whole, though).
            cur.next_id = None;
            damage.row_ranges_skipped += 1;
            damage.note(format!("{}: messages in time order after {}: {e}; the file's rest given up", meta.path.display(), describe(&key.last)));
            return;
        }
    }
    let Ok(mut stmt) = cur.conn.prepare(ROW_BY_ID) else {
        cur.next_id = None;
        return;
    };
    while batch.rows.len() < limit && batch.data.len() < BATCH_BYTES {
        let Some((time, id)) = key.queue.pop_front() else { break };
        key.last = Some((time, id));
        let failed = match stmt.query([id]) {
            Ok(mut rows) => match rows.next() {
                Ok(Some(row)) => {
                    cur.rows_seen += 1;
                    take(row, id, row.get_ref_unwrap(2), meta, batch, damage);
                    None
                }
                Ok(None) => Some("not found".to_string()),
                Err(e) => Some(e.to_string()),
            },
            Err(e) => Some(e.to_string()),
        };
        if let Some(what) = failed {
            // Counted lost here, settled by the row count at the end.
            key.skipped += 1;
            cur.lost_by_id += 1;
            damage.messages_lost += 1;
            damage.row_ranges_skipped += 1;
            damage.note(format!("{}: row id {id}: {what}; skipped", meta.path.display()));
            if key.skipped >= MAX_ROWS_SKIPPED {
                cur.next_id = None;
                return;
            }
        }
    }
}

/// The next `n` keys after the last into the queue (`exhausted` when fewer).
fn next_keys(conn: &Connection, key: &mut TimeKey, n: usize) -> rusqlite::Result<()> {
    let limit = n as i64;
    let mut stmt = conn.prepare(if key.last.is_some() { KEYS_AFTER } else { KEYS_FIRST })?;
    let mut rows = match &key.last {
        Some((t, id)) => stmt.query((t, id, limit))?,
        None => stmt.query((limit,))?,
    };
    let mut got = 0;
    while let Some(row) = rows.next()? {
        got += 1;
        // Never back (a damaged table): keys only grow.
        if let (time, ValueRef::Integer(id)) = (row.get_ref_unwrap(0), row.get_ref_unwrap(1))
            && after(time, id, key.queue.back().or(key.last.as_ref()))
        {
            key.queue.push_back((owned(time), id));
        }
    }
    key.exhausted = got < n;
    Ok(())
}

/// What a key probe found.
enum KeyProbe {
    Key(Value, i64),
    End,
    Fail,
}

/// The key of the first row of `step` (a key-only query, answered from the
/// index without the table), if it comes after `last`.
fn probe_key(conn: &Connection, step: Step, time: Option<&Value>, id: i64, last: &Option<(Value, i64)>) -> KeyProbe {
    let Ok(mut stmt) = conn.prepare(&sql(KEY, step)) else {
        return KeyProbe::Fail;
    };
    let rows = match (step, time) {
        (Step::Ties, Some(t)) => stmt.query((t, id, 1i64)),
        (Step::Later | Step::From, Some(t)) => stmt.query((t, 1i64)),
        _ => stmt.query((1i64,)),
    };
    let Ok(mut rows) = rows else {
        return KeyProbe::Fail;
    };
    match rows.next() {
        Ok(Some(row)) => match (row.get_ref_unwrap(0), row.get_ref_unwrap(1)) {
            (t, ValueRef::Integer(i)) if after(t, i, last.as_ref()) => KeyProbe::Key(owned(t), i),
            _ => KeyProbe::Fail,
        },
        Ok(None) => KeyProbe::End,
        Err(_) => KeyProbe::Fail,
    }
}

/// Past an error `e` after the last key: when the index still names the
/// next row, only that row is unreadable (its table page is damaged): it
/// is skipped, counted lost. Else the index is damaged there: reading
/// resumes at the first readable key at a later time, found by probing
/// (times growing by powers of two, then bisection; the rows passed over
/// are counted by the file's row count at its end). Without one, or past
/// the probe budget, the file's rest is given up.
fn resume_by_time(cur: &mut Cursor, meta: &FileMeta, e: &str, damage: &mut Damage) {
    let path = meta.path.display();
    let key = cur.time.get_or_insert_with(TimeKey::default);
    let at = describe(&key.last);
    damage.row_ranges_skipped += 1;
    if key.skipped >= MAX_ROWS_SKIPPED || cur.probes >= MAX_PROBES_PER_FILE {
        cur.next_id = None;
        damage.note(format!("{path}: messages in time order after {at}: {e}; too much damage, the file's rest given up"));
        return;
    }
    let (time, id) = (key.last.as_ref().map(|(t, _)| t.clone()), key.last.as_ref().map_or(0, |(_, i)| *i));
    let next = match time {
        None => probe_key(&cur.conn, Step::First, None, 0, &key.last),
        Some(ref t) => match probe_key(&cur.conn, Step::Ties, Some(t), id, &key.last) {
            KeyProbe::End => probe_key(&cur.conn, Step::Later, Some(t), id, &key.last),
            other => other,
        },
    };
    match next {
        KeyProbe::Key(t, i) => {
            key.skipped += 1;
            cur.lost_by_id += 1;
            damage.messages_lost += 1;
            damage.note(format!("{path}: messages in time order after {at}: {e}; the row at {} skipped", describe(&Some((t.clone(), i)))));
            key.last = Some((t, i));
            return;
        }
        KeyProbe::End => {
            cur.next_id = None;
            damage.note(format!("{path}: messages in time order after {at}: {e}; no row after it"));
            return;
        }
        KeyProbe::Fail => {}
    }
    let from = match time {
        None => Some(i64::MIN),
        Some(Value::Integer(t)) => t.checked_add(1),
        Some(_) => None,
    };
    match from.and_then(|from| probe_later(cur, from)) {
        Some((t, i)) => {
            // The next batch starts at this key.
            let key = cur.time.get_or_insert_with(TimeKey::default);
            key.last = Some((Value::Integer(t), i - 1));
            damage.note(format!("{path}: messages in time order after {at}: {e}; resumed at time {t} ns, id {i}"));
        }
        None => {
            cur.next_id = None;
            damage.note(format!("{path}: messages in time order after {at}: {e}; nothing readable after it"));
        }
    }
}

/// The key of the first row readable at or after time `from`, probing
/// with key-only queries: `None` if none is (or the budget is spent).
fn probe_later(cur: &mut Cursor, from: i64) -> Option<(i64, i64)> {
    let mut spent = 0u32;
    let last = cur.time.as_ref().and_then(|k| k.last.clone());
    let (conn, probes) = (&cur.conn, &mut cur.probes);
    let mut probe = |t: i64| -> Option<KeyProbe> {
        if spent >= MAX_PROBES_PER_HOLE || *probes >= MAX_PROBES_PER_FILE {
            return None;
        }
        spent += 1;
        *probes += 1;
        Some(probe_key(conn, Step::From, Some(&Value::Integer(t)), 0, &last))
    };
    // Grow the step until a probe reads (or finds the end): `lo` fails, `hi` does not.
    let (mut lo, mut hi, mut step) = (from, from, 1i64);
    let mut found = loop {
        match probe(hi)? {
            KeyProbe::Fail if hi == i64::MAX => return None,
            KeyProbe::Fail => {
                lo = hi;
                hi = hi.saturating_add(step);
                step = step.saturating_mul(2);
            }
            other => break other,
        }
    };
    if hi > from {
        found = narrow(lo, hi, found, probe, |p| matches!(p, KeyProbe::Fail))?;
    }
    match found {
        KeyProbe::Key(Value::Integer(t), i) if i > i64::MIN => Some((t, i)),
        _ => None,
    }
}
