use super::*;

/// A bag the way rosbag2 (Humble, schema 3) lays it out, written here.
pub(crate) fn humble_bag(path: &Path, rows: &[(i64, i64, Vec<u8>)]) {
    let c = Connection::open(path).unwrap();
    c.execute_batch(
        "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
         INSERT INTO schema VALUES (3, 'humble');
         CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);
         CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL);
         CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, data BLOB NOT NULL);
         CREATE INDEX timestamp_idx ON messages (timestamp ASC);
         INSERT INTO topics VALUES (1, '/cf1/pose', 'geometry_msgs/msg/PoseStamped', 'cdr', '- history: 3');
         INSERT INTO topics VALUES (2, '/cf2/pose', 'geometry_msgs/msg/PoseStamped', 'cdr', '');",
    )
    .unwrap();
    let tx = c.unchecked_transaction().unwrap();
    for (topic, t, data) in rows {
        tx.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (?1, ?2, ?3)", (topic, t, data)).unwrap();
    }
    tx.commit().unwrap();
}

fn read(r: &mut Db3Reader) -> Vec<(String, u64, Vec<u8>)> {
    let mut out = Vec::new();
    while let Some(m) = r.next_raw() {
        out.push((m.channel.topic.clone(), m.log_time, m.data.to_vec()));
    }
    out
}

#[test]
fn magic_and_folder_storage_are_found_from_content() {
    assert!(is_sqlite(b"SQLite format 3\0\x10\x00"));
    assert!(!is_sqlite(b"SQLite format 3"));
    assert!(!is_sqlite(b"\x89MCAP0\r\n"));
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(storage_of_folder(dir.path()), None);
    // No metadata.yaml: the file's bytes decide, whatever its name.
    humble_bag(&dir.path().join("bag_0.mcap"), &[]);
    assert_eq!(storage_of_folder(dir.path()).as_deref(), Some("sqlite3"));
    std::fs::write(dir.path().join("metadata.yaml"), "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n").unwrap();
    assert_eq!(storage_of_folder(dir.path()).as_deref(), Some("mcap"));
    let e = Db3Reader::open(dir.path()).err().unwrap().to_string();
    assert!(e.contains("not sqlite3"), "{e}");
}

#[test]
fn per_file_counts_are_read_from_the_metadata() {
    let y = "rosbag2_bagfile_information:\n  files:\n  - duration:\n      nanoseconds: 5\n    message_count: 26\n    path: t1_0.db3\n  - path: \"t1_1.db3\"\n    message_count: 4\n  message_count: 30\n  relative_file_paths:\n  - t1_0.db3\n";
    let c = yaml_file_counts(y);
    assert_eq!((c.get("t1_0.db3"), c.get("t1_1.db3"), c.len()), (Some(&26), Some(&4), 2));
}

#[test]
fn uris_escape_what_sqlite_would_parse() {
    assert_eq!(file_uri(Path::new("/tmp/a b?#%.db3"), true), "file:/tmp/a%20b%3F%23%25.db3?mode=ro&immutable=1");
    assert_eq!(file_uri(Path::new("rel/x.db3"), false), "file:rel/x.db3?mode=ro");
}

#[test]
fn a_humble_bag_streams_in_time_order_across_batches() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("odd name?#.db3");
    // Rows written newest first: read in time order, not id order.
    let rows: Vec<(i64, i64, Vec<u8>)> = (0..1000).map(|i| (1 + i % 2, 5_000 - i, vec![i as u8; (i % 7) as usize])).collect();
    humble_bag(&path, &rows);
    let mut r = Db3Reader::open(&path).unwrap().with_batch_rows(33);
    assert_eq!(r.damage().expected_messages, Some(1000));
    assert_eq!(r.schema_version(), Some(3));
    assert_eq!(crate::container::topics_line(r.topics()), "/cf1/pose (geometry_msgs/msg/PoseStamped), /cf2/pose (geometry_msgs/msg/PoseStamped)");
    let got = read(&mut r);
    let want: Vec<_> = rows.iter().rev().map(|(t, ts, d)| (format!("/cf{t}/pose"), *ts as u64, d.clone())).collect();
    assert_eq!(got, want);
    assert!(r.damage().is_clean(), "{}", r.damage().summary());
    let mut r = Db3Reader::open(&path).unwrap();
    let m = std::iter::from_fn(|| r.next_raw().map(|m| (*m.channel).clone())).find(|c| c.topic == "/cf1/pose").unwrap();
    assert_eq!((m.message_encoding.as_str(), m.schema_encoding.as_str(), m.schema_data.len()), ("cdr", "ros2msg", 0));
    assert_eq!(m.metadata.get("offered_qos_profiles").map(String::as_str), Some("- history: 3"));
    // Never written: no journal, WAL or shm file appeared.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn the_direct_scan_and_sqlite_give_the_same_rows() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("b.db3");
    // Small rows, rows of every integer width, and rows spilling onto
    // one or several overflow pages.
    let rows: Vec<(i64, i64, Vec<u8>)> = (0..3000)
        .map(|i: i64| {
            let len = match i % 50 {
                7 => 5000,
                13 => 20_000,
                21 => 0,
                _ => (i % 97) as usize,
            };
            // Stamps in order through every integer width (0, 1, then 1 to 8 bytes).
            (1 + i % 2, i.pow(5), (0..len).map(|k| (k as i64 * 31 + i) as u8).collect())
        })
        .collect();
    humble_bag(&path, &rows);
    let mut direct = Db3Reader::open(&path).unwrap();
    assert!(direct.next_raw().is_some());
    assert!(direct.cur.as_ref().unwrap().fast.is_some(), "read directly");
    let mut direct = Db3Reader::open(&path).unwrap();
    let fast = read(&mut direct);
    let slow = read(&mut Db3Reader::open(&path).unwrap().direct_scan(false));
    assert_eq!(fast.len(), rows.len());
    assert_eq!(fast, slow);
    assert_eq!(fast.iter().map(|r| r.2.len()).max(), Some(20_000));
    // A direct scan that meets something unusual hands over to SQLite
    // without losing or repeating a row: here a float where topic_id is.
    let c = Connection::open(&path).unwrap();
    c.execute("UPDATE messages SET topic_id = 1.5 WHERE id = 1500", ()).unwrap();
    drop(c);
    let mut r = Db3Reader::open(&path).unwrap();
    let got = read(&mut r);
    assert_eq!(got.len(), rows.len() - 1);
    assert_eq!(r.damage().messages_lost, 1, "{}", r.damage().summary());
    assert_eq!([&got[..1499], &got[1499..]].concat(), [&slow[..1499], &slow[1500..]].concat());
}

#[test]
fn unknown_topics_and_bad_rows_are_counted_not_fatal() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("b.db3");
    humble_bag(&path, &[(1, 10, vec![1]), (7, 11, vec![2]), (2, 12, vec![3])]);
    let c = Connection::open(&path).unwrap();
    c.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (1, -5, x'00')", ()).unwrap();
    c.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (1, 'soon', x'00')", ()).unwrap();
    drop(c);
    let mut r = Db3Reader::open(&path).unwrap();
    let got = read(&mut r);
    assert_eq!(got.iter().map(|m| m.1).collect::<Vec<_>>(), [10, 12]);
    let d = r.damage();
    assert_eq!((d.unknown_channel, d.messages_lost, d.expected_messages), (1, 2, Some(5)));
    assert!(d.errors.iter().any(|e| e.contains("b.db3") && e.contains("topic id 7")), "{:?}", d.errors);
}

#[test]
fn sqlite_files_that_are_not_bags_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[u8], &str); 3] = [
        ("text.db3", b"hello, this is not a bag at all\n", "not an SQLite database"),
        ("short.db3", b"SQLite form", "too short"),
        ("z.db3", &[0x28, 0xb5, 0x2f, 0xfd, 0, 0], "zstd-compressed"),
    ];
    for (name, bytes, want) in cases {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        let e = Db3Reader::open(&p).err().unwrap().to_string();
        assert!(e.contains(name) && e.contains(want) && !e.contains('\n'), "{e}");
    }
    let p = dir.path().join("other.db3");
    Connection::open(&p).unwrap().execute_batch("CREATE TABLE t(x); CREATE TABLE topics(id, name, type);").unwrap();
    let e = Db3Reader::open(&p).err().unwrap().to_string();
    assert!(e.contains("other.db3") && e.contains("no messages table"), "{e}");
    let e = Db3Reader::open(dir.path().join("absent.db3")).err().unwrap().to_string();
    assert!(e.contains("absent.db3"), "{e}");
}

#[test]
fn a_folder_reads_its_files_in_metadata_order() {
    let dir = tempfile::tempdir().unwrap();
    humble_bag(&dir.path().join("b_0.db3"), &[(1, 1, vec![0])]);
    humble_bag(&dir.path().join("a_1.db3"), &[(2, 2, vec![1]), (1, 3, vec![2])]);
    std::fs::write(dir.path().join("notes.txt"), "x").unwrap();
    let yaml = "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n  relative_file_paths:\n    - b_0.db3\n    - a_1.db3\n";
    std::fs::write(dir.path().join("metadata.yaml"), yaml).unwrap();
    let mut r = Db3Reader::open(dir.path()).unwrap();
    assert_eq!(read(&mut r).iter().map(|m| m.1).collect::<Vec<_>>(), [1, 2, 3]);
    assert_eq!(r.damage().expected_messages, Some(3));
    // Without metadata.yaml: every SQLite file, by name.
    std::fs::remove_file(dir.path().join("metadata.yaml")).unwrap();
    let mut r = Db3Reader::open(dir.path()).unwrap();
    assert_eq!(read(&mut r).iter().map(|m| m.1).collect::<Vec<_>>(), [2, 3, 1]);
}

#[test]
fn message_compressed_bags_are_decompressed() {
    let dir = tempfile::tempdir().unwrap();
    let payload = b"\x00\x01\x00\x00 a payload".to_vec();
    humble_bag(&dir.path().join("c_0.db3"), &[(1, 1, zstd::encode_all(&payload[..], 3).unwrap()), (1, 2, b"not zstd".to_vec())]);
    let yaml = "rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n  relative_file_paths:\n  - c_0.db3\n  compression_format: zstd\n  compression_mode: MESSAGE\n";
    std::fs::write(dir.path().join("metadata.yaml"), yaml).unwrap();
    let mut r = Db3Reader::open(dir.path()).unwrap();
    let got = read(&mut r);
    assert_eq!(got, [("/cf1/pose".to_string(), 1, payload)]);
    assert_eq!(r.damage().undecodable, 1);
}

#[test]
fn every_integer_serial_type_reads_as_sqlite_wrote_it() {
    // Serial types 1–6 are big-endian two's complement of 1, 2, 3, 4, 6 and
    // 8 bytes; 8 and 9 are the constants 0 and 1 (no bytes).
    let widths = [(1u64, 1usize), (2, 2), (3, 3), (4, 4), (5, 6), (6, 8)];
    let values = [0i64, 1, -1, 127, -128, 300, -300, 1 << 40, -(1 << 40), 1_700_000_000_123_456_789, i64::MIN, i64::MAX];
    for (t, w) in widths {
        for v in values {
            let fits = w == 8 || (-(1i64 << (8 * w - 1))..(1i64 << (8 * w - 1))).contains(&v);
            if fits {
                assert_eq!(pages::serial_int(t, &v.to_be_bytes()[8 - w..]), v, "type {t}, {v}");
            }
        }
    }
    assert_eq!((pages::serial_int(8, &[]), pages::serial_int(9, &[])), (0, 1));
}

#[test]
fn a_file_the_direct_scan_can_read_is_counted_when_its_reading_ends() {
    // Ten rows deleted: the ids (1 to 1000) stand for the count until the
    // file is read; then the rows read (direct scan to the end) or
    // count(*) (SQLite) give 990, and the gap is no loss.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("gaps.db3");
    let rows: Vec<(i64, i64, Vec<u8>)> = (0..1000).map(|i| (1 + i % 2, i, vec![i as u8; 3])).collect();
    humble_bag(&path, &rows);
    Connection::open(&path).unwrap().execute("DELETE FROM messages WHERE id BETWEEN 101 AND 110", ()).unwrap();
    for direct in [true, false] {
        let mut r = Db3Reader::open(&path).unwrap().direct_scan(direct);
        assert_eq!(r.damage().expected_messages, Some(1000), "direct {direct}");
        assert_eq!(read(&mut r).len(), 990, "direct {direct}");
        let d = r.damage();
        assert_eq!((d.expected_messages, d.messages_lost, d.row_ranges_skipped), (Some(990), 0, 1), "direct {direct}: {}", d.summary());
        assert!(d.errors.iter().any(|e| e.contains("ids 101 to 110 missing")), "{:?}", d.errors);
    }
}

// ---- time order ----

use crate::order::OrderMethod;

/// A row as written: (topic id, timestamp, data).
type Written = (i64, i64, Vec<u8>);
/// What a check measured: (time ordered, rows, late rows, streams, rows counted).
type Measured = (Option<bool>, u64, u64, u64, Option<u64>);

/// `n` rows of each of two topics over one span (A at 10 k µs, B 5 µs
/// later), in time order; payloads of varied sizes (some overflow pages).
fn two_topics(n: i64) -> Vec<(i64, i64, Vec<u8>)> {
    let row = |topic: i64, k: i64| {
        let len = if k % 97 == 3 { 6000 } else { (k % 40) as usize };
        (topic, 1_000_000 + 10_000 * k + 5_000 * (topic - 1), (0..len).map(|b| (b as i64 * 7 + k + topic) as u8).collect::<Vec<u8>>())
    };
    (0..n).flat_map(|k| [row(1, k), row(2, k)]).collect()
}

/// What a reader of `rows` in time order gives: by (timestamp, id).
fn in_time_order(rows: &[(i64, i64, Vec<u8>)]) -> Vec<(String, u64, Vec<u8>)> {
    let mut v: Vec<(usize, &Written)> = rows.iter().enumerate().collect();
    v.sort_by_key(|(i, r)| (r.1, *i));
    v.into_iter().map(|(_, (t, ts, d))| (format!("/cf{t}/pose"), *ts as u64, d.clone())).collect()
}

fn order_of(path: &Path) -> (Option<bool>, u64, u64, u64, OrderMethod) {
    let o = Db3Reader::open(path).unwrap().time_order();
    (o.time_ordered, o.chunks, o.overlapping_chunks, o.max_overlap, o.method)
}

#[test]
fn rows_inserted_topic_by_topic_read_as_the_same_rows_in_time_order() {
    let dir = tempfile::tempdir().unwrap();
    let rows = two_topics(3000);
    let (ordered, by_topic) = (dir.path().join("ordered.db3"), dir.path().join("by_topic.db3"));
    humble_bag(&ordered, &rows);
    let mut written: Vec<_> = rows.clone();
    written.sort_by_key(|r| r.0); // A's rows, then B's
    humble_bag(&by_topic, &written);
    let want = in_time_order(&rows);
    for direct in [true, false] {
        let got = read(&mut Db3Reader::open(&ordered).unwrap().direct_scan(direct));
        assert_eq!(got, want, "ordered, direct {direct}");
    }
    // Along the index straight from the pages, or through SQLite.
    let mut r = Db3Reader::open(&by_topic).unwrap();
    assert!(r.next_raw().is_some());
    assert!(r.cur.as_ref().unwrap().fast.as_ref().is_some_and(|f| f.by_time.is_some()), "read directly in time order");
    for (direct, batch) in [(true, BATCH_ROWS), (false, BATCH_ROWS), (false, 33)] {
        let mut r = Db3Reader::open(&by_topic).unwrap().direct_scan(direct).with_batch_rows(batch);
        assert_eq!(read(&mut r), want, "by topic, direct {direct}, batches of {batch}");
        assert!(r.damage().is_clean(), "{}", r.damage().summary());
        assert_eq!(r.damage().expected_messages, Some(6000));
    }
    assert_eq!(order_of(&ordered), (Some(true), 6000, 0, 1, OrderMethod::FileOrder));
    // B's rows all come before A's last one in time but after it in the
    // file, but for B's last; A and B are the two streams.
    assert_eq!(order_of(&by_topic), (Some(false), 6000, 2999, 2, OrderMethod::Query));
    let line = Db3Reader::open(&by_topic).unwrap().time_order().summary();
    assert!(line.starts_with("not in time order (2999 of 6000 rows logged before a row ahead of them"), "{line}");
}

#[test]
fn rows_of_interleaved_writers_and_ties_read_in_time_order_ties_by_id() {
    let dir = tempfile::tempdir().unwrap();
    // Two writers flushing 50 rows each in turn, over the same spans.
    let rows = two_topics(1000);
    let mut written = Vec::new();
    for block in rows.chunks(100) {
        written.extend(block.iter().filter(|r| r.0 == 1).cloned());
        written.extend(block.iter().filter(|r| r.0 == 2).cloned());
    }
    let path = dir.path().join("interleaved.db3");
    humble_bag(&path, &written);
    assert_eq!(read(&mut Db3Reader::open(&path).unwrap().with_batch_rows(16)), in_time_order(&written));
    let (ordered, n, late, streams, method) = order_of(&path);
    assert_eq!((ordered, n, streams, method), (Some(false), 2000, 2, OrderMethod::Query));
    assert_eq!(late, 20 * 49, "B's rows but the last of each block");

    // Ties: a tie group longer than a batch, and ties across topics
    // written apart: equal stamps keep their id order.
    let mut tied: Vec<(i64, i64, Vec<u8>)> = (0..100).map(|i| (1, [500, 700, 900][(i / 40) as usize], vec![i as u8])).collect();
    tied.extend((0..100).map(|i| (2, [100, 500, 900][(i % 3) as usize], vec![100 + i as u8])));
    let path = dir.path().join("ties.db3");
    humble_bag(&path, &tied);
    let mut r = Db3Reader::open(&path).unwrap().with_batch_rows(7);
    let got = read(&mut r);
    assert_eq!(got, in_time_order(&tied));
    assert_eq!(got.iter().filter(|m| m.1 == 500).count(), 40 + 33);
    assert!(r.damage().is_clean(), "{}", r.damage().summary());
    assert_eq!(r.time_order().time_ordered, Some(false));
    // All stamps equal: in order (id order), read directly.
    let path = dir.path().join("flat.db3");
    humble_bag(&path, &(0..500).map(|i| (1 + i % 2, 42, vec![i as u8])).collect::<Vec<_>>());
    assert_eq!(order_of(&path), (Some(true), 500, 0, 1, OrderMethod::FileOrder));
}

/// The order as each check measures it: the index's pages, SQLite over the
/// index, SQLite over the table (without an index, the table's thrice).
fn checks(path: &Path) -> [Measured; 3] {
    let conn = connect(path, true).unwrap();
    let one = |d: &Disorder| {
        let o = d.order();
        (o.time_ordered, o.chunks, o.overlapping_chunks, o.max_overlap, Some(d.rows))
    };
    let (table, complete) = table_pass(&conn, &HashSet::new());
    assert!(complete);
    let Some(root) = timestamp_index(&conn) else {
        return [one(&table); 3];
    };
    let walked = walk_index(&FastScan::open(path, 0).unwrap(), root).unwrap();
    [one(&walked), one(&index_pass(&conn).unwrap()), one(&table)]
}

#[test]
fn every_check_measures_the_same_order_and_a_bag_without_index_reads_in_order() {
    let dir = tempfile::tempdir().unwrap();
    // Three writers apart, the third over half the span, with ties.
    let mut rows: Vec<(i64, i64, Vec<u8>)> = Vec::new();
    for w in 1..=3 {
        rows.extend((0..(if w == 3 { 400 } else { 800 })).map(|k| (1 + w % 2, 1000 * k + 7 * (k % 3) * (w - 1), vec![w as u8; 3])));
    }
    let path = dir.path().join("three.db3");
    humble_bag(&path, &rows);
    let [walked, by_index, by_table] = checks(&path);
    assert_eq!(walked, by_index);
    assert_eq!(walked, by_table);
    assert_eq!((walked.0, walked.1, walked.3, walked.4), (Some(false), 2000, 3, Some(2000)));
    assert!(timestamp_index(&connect(&path, true).unwrap()).is_some());

    // Without the index: the table is checked, and read in time order all the same.
    Connection::open(&path).unwrap().execute_batch("DROP INDEX timestamp_idx; VACUUM;").unwrap();
    assert_eq!(timestamp_index(&connect(&path, true).unwrap()), None);
    assert_eq!(checks(&path), [by_table; 3]);
    let mut r = Db3Reader::open(&path).unwrap().with_batch_rows(100);
    assert_eq!(read(&mut r), in_time_order(&rows));
    assert!(r.damage().is_clean(), "{}", r.damage().summary());
    // An ordered bag without the index: read directly, as before.
    let mut sorted = rows.clone();
    sorted.sort_by_key(|r| r.1);
    let path = dir.path().join("sorted.db3");
    humble_bag(&path, &sorted);
    Connection::open(&path).unwrap().execute("DROP INDEX timestamp_idx", ()).unwrap();
    assert_eq!(checks(&path)[2], (Some(true), 2000, 0, 1, Some(2000)));
    let mut r = Db3Reader::open(&path).unwrap();
    assert!(r.next_raw().is_some());
    assert!(r.cur.as_ref().unwrap().fast.is_some(), "read directly");
    assert_eq!(order_of(&path), (Some(true), 2000, 0, 1, OrderMethod::FileOrder));
}

#[test]
fn a_bag_with_wal_data_is_checked_by_sqlite() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("w.db3");
    humble_bag(&path, &(0..200).map(|k| (1, 10 * k, vec![1])).collect::<Vec<_>>());
    // B's rows land in the WAL, over A's span: copied while the writer holds them.
    let c = Connection::open(&path).unwrap();
    c.execute_batch("PRAGMA journal_mode = WAL; PRAGMA wal_autocheckpoint = 0;").unwrap();
    for k in 0..200 {
        c.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (2, ?1, x'02')", [10 * k + 5]).unwrap();
    }
    let copy = dir.path().join("copy");
    std::fs::create_dir(&copy).unwrap();
    for ext in ["", "-wal"] {
        std::fs::copy(format!("{}{ext}", path.display()), copy.join(format!("w.db3{ext}"))).unwrap();
    }
    drop(c);
    let copied = copy.join("w.db3");
    assert!(wal_has_data(&copied));
    let mut r = Db3Reader::open(&copied).unwrap();
    let got: Vec<u64> = read(&mut r).iter().map(|m| m.1).collect();
    assert_eq!(got, (0..400).map(|k| 5 * k).collect::<Vec<_>>());
    let o = r.time_order();
    assert_eq!((o.time_ordered, o.chunks, o.overlapping_chunks, o.max_overlap), (Some(false), 400, 199, 2));
}

/// The pages of `path` of b-tree type `kind`, and the rowids on each
/// (table leaves) or none (index pages).
fn pages_of(path: &Path, kind: u8) -> Vec<(u32, Vec<i64>)> {
    let bytes = std::fs::read(path).unwrap();
    let size = page_size(&bytes).unwrap() as usize;
    let conn = Connection::open(path).unwrap();
    let other_roots: Vec<u32> =
        conn.prepare("SELECT rootpage FROM sqlite_master WHERE name != 'messages'").unwrap().query_map((), |r| r.get(0)).unwrap().map(|r| r.unwrap()).collect();
    let mut out = Vec::new();
    for n in 2..=(bytes.len() / size) as u32 {
        let p = &bytes[(n as usize - 1) * size..n as usize * size];
        if p[0] != kind || other_roots.contains(&n) {
            continue;
        }
        let cells = be16(p, 3);
        let ids = (0..cells)
            .filter(|_| kind == 0x0d)
            .map(|k| {
                let at = be16(p, 8 + 2 * k);
                let (_, a) = varint(&p[at..]).unwrap();
                varint(&p[at + a..]).unwrap().0 as i64
            })
            .collect();
        out.push((n, ids));
    }
    out
}

/// Reads a damaged bag: no panic, every row as written and (if `timed`)
/// in time order.
fn read_damaged(path: &Path, written: &[Written], timed: bool) -> (Vec<i64>, Damage) {
    let mut r = Db3Reader::open(path).unwrap().with_batch_rows(64);
    let mut ids = Vec::new();
    let mut last = 0;
    while let Some(m) = r.next_raw() {
        let (topic, ts, data) = &written[m.sequence as usize - 1];
        assert_eq!((m.channel.topic.as_str(), m.log_time, m.data), (format!("/cf{topic}/pose").as_str(), *ts as u64, &data[..]));
        assert!(!timed || m.log_time >= last, "in time order");
        last = m.log_time;
        ids.push(i64::from(m.sequence));
    }
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    assert!(r.damage().errors.iter().all(|e| e.contains(&name)), "{:?}", r.damage().errors);
    (ids, r.damage().clone())
}

#[test]
fn a_damaged_bag_written_topic_by_topic_reads_in_time_order_and_counts_its_loss() {
    let dir = tempfile::tempdir().unwrap();
    let mut written = two_topics(3000);
    written.sort_by_key(|r| r.0);
    let full = dir.path().join("full.db3");
    humble_bag(&full, &written);
    let bytes = std::fs::read(&full).unwrap();
    let size = page_size(&bytes).unwrap() as usize;
    let n = written.len() as u64;
    let smash = |name: &str, page: u32| {
        let mut b = bytes.clone();
        b[(page as usize - 1) * size..page as usize * size].fill(0xa5);
        let p = dir.path().join(name);
        std::fs::write(&p, b).unwrap();
        p
    };

    // A table leaf in the middle: exactly its rows are lost, each named.
    let leaves = pages_of(&full, 0x0d);
    let (page, lost) = &leaves[leaves.len() / 2];
    let bad = smash("leaf.db3", *page);
    let (ids, d) = read_damaged(&bad, &written, true);
    assert_eq!(Db3Reader::open(&bad).unwrap().time_order().time_ordered, Some(false));
    assert_eq!(ids.len() as u64, n - lost.len() as u64, "{}", d.summary());
    assert!(ids.iter().all(|id| !lost.contains(id)));
    assert_eq!((d.messages_lost, d.expected_messages), (lost.len() as u64, Some(n)), "{}", d.summary());
    assert!(d.errors.iter().any(|e| e.contains("malformed")), "{:?}", d.errors);

    // An index leaf in the middle: the check falls back to the table, and
    // the reading resumes past the stretch the index lost.
    let index = pages_of(&full, 0x0a);
    let bad = smash("index.db3", index[index.len() / 2].0);
    let (ids, d) = read_damaged(&bad, &written, true);
    assert_eq!(Db3Reader::open(&bad).unwrap().time_order().time_ordered, Some(false));
    assert!(ids.len() as u64 > n / 2 && (ids.len() as u64) < n, "{}", d.summary());
    assert_eq!((d.messages_lost, d.expected_messages), (n - ids.len() as u64, Some(n)), "{}", d.summary());

    // Cut anywhere: no panic, no hang; what is not read is reported.
    let cut = dir.path().join("cut.db3");
    for k in 1..20 {
        std::fs::write(&cut, &bytes[..bytes.len() * k / 20]).unwrap();
        let Ok(r) = Db3Reader::open(&cut) else { continue };
        drop(r);
        let (ids, d) = read_damaged(&cut, &written, true);
        assert!((ids.len() as u64) < n && !d.is_clean(), "cut {k}/20: {}", d.summary());
    }

    // Without the index: a leaf the order check meets is read past in id
    // order (SQLite cannot sort a table it cannot read whole), and said so.
    let plain = dir.path().join("plain.db3");
    std::fs::copy(&full, &plain).unwrap();
    Connection::open(&plain).unwrap().execute_batch("DROP INDEX timestamp_idx; VACUUM;").unwrap();
    let leaves = pages_of(&plain, 0x0d);
    let (page, lost) = &leaves[leaves.len() / 3];
    let mut b = std::fs::read(&plain).unwrap();
    b[(*page as usize - 1) * size..*page as usize * size].fill(0);
    let bad = dir.path().join("plain_leaf.db3");
    std::fs::write(&bad, b).unwrap();
    let o = Db3Reader::open(&bad).unwrap().time_order();
    assert_eq!((o.time_ordered, o.method), (Some(false), OrderMethod::FileOrder));
    let (ids, d) = read_damaged(&bad, &written, false);
    assert_eq!(ids.len() as u64, n - lost.len() as u64, "{}", d.summary());
    assert_eq!(d.messages_lost, lost.len() as u64, "{}", d.summary());
}

#[test]
fn time_order_queries_search_the_timestamp_index_without_sorting() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plan.db3");
    humble_bag(&path, &two_topics(100));
    let conn = connect(&path, true).unwrap();
    let plan = |sql: &str, n: usize| {
        let sql = format!("EXPLAIN QUERY PLAN {sql}");
        let mut stmt = conn.prepare(&sql).unwrap();
        let params: Vec<i64> = vec![0; n];
        let rows = stmt.query_map(rusqlite::params_from_iter(params), |r| r.get::<_, String>(3)).unwrap();
        rows.map(|r| r.unwrap()).collect::<Vec<_>>().join("; ")
    };
    for (cols, step, n, want) in [
        (ROW, Step::First, 1, "SCAN messages USING INDEX timestamp_idx"),
        (ROW, Step::Ties, 3, "SEARCH messages USING INDEX timestamp_idx (timestamp=? AND rowid>?)"),
        (ROW, Step::Later, 2, "SEARCH messages USING INDEX timestamp_idx (timestamp>?)"),
        (KEY, Step::Ties, 3, "SEARCH messages USING COVERING INDEX timestamp_idx (timestamp=? AND rowid>?)"),
        (KEY, Step::From, 2, "SEARCH messages USING COVERING INDEX timestamp_idx (timestamp>?)"),
    ] {
        assert_eq!(plan(&sql(cols, step), n), want, "{step:?}");
    }
    // The order checks: the index backwards, without a sort; the table itself.
    assert_eq!(plan(INDEX_PASS, 0), "SCAN messages USING COVERING INDEX timestamp_idx");
    assert_eq!(plan(TABLE_PASS, 1), "SEARCH messages USING INTEGER PRIMARY KEY (rowid>?)");
}
