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
fn a_humble_bag_streams_in_id_order_across_batches() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("odd name?#.db3");
    let rows: Vec<(i64, i64, Vec<u8>)> = (0..1000).map(|i| (1 + i % 2, 5_000 - i, vec![i as u8; (i % 7) as usize])).collect();
    humble_bag(&path, &rows);
    let mut r = Db3Reader::open(&path).unwrap().with_batch_rows(33);
    assert_eq!(r.damage().expected_messages, Some(1000));
    assert_eq!(r.schema_version(), Some(3));
    assert_eq!(r.topics_line(), "/cf1/pose (geometry_msgs/msg/PoseStamped), /cf2/pose (geometry_msgs/msg/PoseStamped)");
    let got = read(&mut r);
    // File (id) order, not timestamp order.
    let want: Vec<_> = rows.iter().map(|(t, ts, d)| (format!("/cf{t}/pose"), *ts as u64, d.clone())).collect();
    assert_eq!(got, want);
    assert!(r.damage().is_clean(), "{}", r.damage().summary());
    let m = Db3Reader::open(&path).unwrap().next_raw().map(|m| (*m.channel).clone()).unwrap();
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
            let t = [0, 1, 127, -3, 40_000, 1 << 40, i64::MAX, 1_700_000_000_000_000_000 + i][(i % 8) as usize];
            (1 + i % 2, t.max(0), (0..len).map(|k| (k as i64 * 31 + i) as u8).collect())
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
