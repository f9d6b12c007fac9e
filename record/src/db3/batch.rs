//! Batches of rows through SQLite, and resuming past damaged rows by
//! probing and bisection.

use super::*;

/// The table names of a database (`type = 'table'`).
pub(super) fn table_names(path: &Path, conn: &Connection) -> Result<Vec<String>> {
    let err = |e: rusqlite::Error| RecordError::bad_file(path, format!("cannot read the SQLite schema: {e}"));
    let mut stmt = conn.prepare("SELECT name FROM sqlite_master WHERE type = 'table'").map_err(err)?;
    let names = stmt.query_map((), |r| r.get::<_, String>(0)).map_err(err)?;
    names.collect::<std::result::Result<Vec<_>, _>>().map_err(err)
}

pub(super) fn column_names(conn: &Connection, table: &str) -> rusqlite::Result<Vec<String>> {
    let mut stmt = conn.prepare(&format!("PRAGMA table_info({table})"))?;
    let names = stmt.query_map((), |r| r.get::<_, String>(1))?;
    names.collect()
}

/// Count the ids between the one expected and `id` as lost: rosbag2 numbers
/// its rows 1, 2, 3, … and never deletes one, so a gap is rows a damaged
/// b-tree no longer reaches (SQLite passes over such cells without an error).
/// The file's row count, when known, settles the number at the end.
pub(super) fn id_gap(next_id: Option<i64>, lost_by_id: &mut u64, path: &Path, id: i64, damage: &mut Damage) {
    let Some(expected) = next_id.filter(|&n| id > n) else {
        return;
    };
    let gap = (i128::from(id) - i128::from(expected)) as u64;
    *lost_by_id += gap;
    damage.messages_lost += gap;
    damage.row_ranges_skipped += 1;
    damage.note(format!("{}: ids {expected} to {} missing (read past without an error)", path.display(), id - 1));
}

/// Copy the next rows of `cur` into `batch`; on an SQLite error, note it and
/// move `cur.next_id` past the unreadable rows (or end the file).
pub(super) fn fill_batch(cur: &mut Cursor, meta: &FileMeta, batch: &mut Batch, limit: usize, damage: &mut Damage) {
    let Some(from) = cur.next_id else { return };
    let path = &meta.path;
    let mut failure = None;
    let mut fetched = 0usize;
    let mut advanced = false;
    match cur.conn.prepare(SELECT_FROM) {
        Err(e) => failure = Some(e),
        Ok(mut stmt) => match stmt.query((from, limit as i64)) {
            Err(e) => failure = Some(e),
            Ok(mut rows) => loop {
                match rows.next() {
                    Ok(Some(row)) => {
                        fetched += 1;
                        // The statement has its four columns: `_unwrap` cannot panic
                        // (and spares building a Result per column).
                        let ValueRef::Integer(id) = row.get_ref_unwrap(0) else {
                            continue;
                        };
                        if cur.next_id.is_none_or(|n| id < n) {
                            continue; // out of order: a damaged b-tree; never go back
                        }
                        advanced = true;
                        id_gap(cur.next_id, &mut cur.lost_by_id, path, id, damage);
                        cur.next_id = id.checked_add(1);
                        cur.rows_seen += 1;
                        take(row, id, row.get_ref_unwrap(2), meta, batch, damage);
                        if batch.data.len() >= BATCH_BYTES {
                            break;
                        }
                    }
                    Ok(None) => {
                        if fetched < limit {
                            cur.next_id = None;
                        }
                        break;
                    }
                    Err(e) => {
                        failure = Some(e);
                        break;
                    }
                }
            },
        },
    }
    if failure.is_none() && fetched > 0 && !advanced {
        failure = Some(rusqlite::Error::InvalidQuery); // rows, but none past `from`: treat as damage
    }
    let Some(e) = failure else { return };
    let Some(at) = cur.next_id else { return };
    let resumed = resume(cur, meta, at);
    let text = match resumed {
        Some(next) => {
            let skipped = (next as i128 - at as i128) as u64;
            if skipped > 0 {
                damage.row_ranges_skipped += 1;
            }
            cur.lost_by_id += skipped;
            damage.messages_lost += skipped;
            cur.next_id = Some(next);
            format!("{}: messages from id {at}: {e}; resumed at id {next} ({skipped} ids skipped)", path.display())
        }
        None => {
            cur.next_id = None;
            damage.row_ranges_skipped += 1;
            let skipped = meta.max_id.filter(|&m| m >= at).map(|m| (m as i128 - at as i128 + 1) as u64);
            if let Some(n) = skipped {
                cur.lost_by_id += n;
                damage.messages_lost += n;
            }
            let n = skipped.map_or("an unknown number of".to_string(), |n| n.to_string());
            format!("{}: messages from id {at}: {e}; nothing readable after it ({n} ids lost)", path.display())
        }
    };
    damage.note(text);
}

/// The first id at or after `at` whose row reads, or `None` when no
/// readable row remains (or the probe budget is spent).
pub(super) fn resume(cur: &mut Cursor, meta: &FileMeta, at: i64) -> Option<i64> {
    let Ok(mut stmt) = cur.conn.prepare(SELECT_FROM) else {
        return None;
    };
    let mut spent = 0u32;
    let mut probe = |s: i64| -> Option<Probe> {
        if spent >= MAX_PROBES_PER_HOLE || cur.probes >= MAX_PROBES_PER_FILE {
            return None;
        }
        spent += 1;
        cur.probes += 1;
        let Ok(mut rows) = stmt.query((s, 1i64)) else {
            return Some(Probe::Fail);
        };
        Some(match rows.next() {
            Ok(Some(row)) => match (row.get_ref(0), row.get_ref(3)) {
                (Ok(ValueRef::Integer(id)), Ok(_)) if id >= s => Probe::Row(id),
                _ => Probe::Fail,
            },
            Ok(None) => Probe::End,
            Err(_) => Probe::Fail,
        })
    };
    // The last id worth asking for: past the largest id there is nothing.
    let end = meta.max_id.map_or(i64::MAX, |m| m.saturating_add(1));
    // Grow the step until a probe reads (or finds the end).
    let (mut lo, mut hi) = (at, at);
    let mut step: i64 = 1;
    let mut found = loop {
        match probe(hi)? {
            Probe::Fail => {
                lo = hi;
                if hi >= end {
                    return None;
                }
                // rosbag2's ids start at 1: from below, try 1 first.
                let next = if hi < 1 {
                    1
                } else {
                    let n = hi.saturating_add(step);
                    step = step.saturating_mul(2);
                    n
                };
                hi = next.min(end);
            }
            other => break other,
        }
    };
    if hi > at {
        found = narrow(lo, hi, found, probe, |p| matches!(p, Probe::Fail))?;
    }
    match found {
        Probe::Row(id) => Some(id),
        _ => None,
    }
}

/// Narrow a search past damage down to the first start that reads, by
/// bisection: `lo` fails, `hi` reads (giving `found`). `None` when a probe
/// gives up (its budget spent).
pub(super) fn narrow<P>(mut lo: i64, mut hi: i64, mut found: P, mut probe: impl FnMut(i64) -> Option<P>, fails: impl Fn(&P) -> bool) -> Option<P> {
    while i128::from(hi) - i128::from(lo) > 1 {
        let mid = ((i128::from(lo) + i128::from(hi)) / 2) as i64;
        let p = probe(mid)?;
        if fails(&p) {
            lo = mid;
        } else {
            hi = mid;
            found = p;
        }
    }
    Some(found)
}

/// A row read (`id, topic_id, timestamp, data`) into the batch, or counted
/// lost (bytes past the end of a file cut short, unusable columns).
pub(super) fn take(row: &rusqlite::Row<'_>, id: i64, time: ValueRef<'_>, meta: &FileMeta, batch: &mut Batch, damage: &mut Damage) {
    if meta.past_end.contains(&id) {
        damage.messages_lost += 1;
        return;
    }
    match (row.get_ref_unwrap(1), time, row.get_ref_unwrap(3)) {
        (ValueRef::Integer(topic_id), ValueRef::Integer(t), ValueRef::Blob(d) | ValueRef::Text(d)) if t >= 0 => {
            let start = batch.data.len();
            batch.data.extend_from_slice(d);
            batch.rows.push(Row { id, topic_id, timestamp: t as u64, start, end: batch.data.len() });
        }
        _ => {
            damage.messages_lost += 1;
            damage.note(format!("{}: row id {id}: topic_id, timestamp or data unusable; skipped", meta.path.display()));
        }
    }
}
