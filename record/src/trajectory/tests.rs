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
    let euroc =
        "#timestamp [ns],p_x [m],p_y [m],p_z [m],q_w [],q_x [],q_y [],q_z []\n1403636579758555699,1,2,3,1,0,0,0\n1403636579763555584,1,2,3,0.5,0.5,0.5,0.5,9\n";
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

#[test]
fn a_pair_with_a_row_out_of_time_order_is_refused_at_open_naming_the_row() {
    let dir = tempfile::tempdir().unwrap();
    let a = write(dir.path(), "cf1.tum", "0.010 1 0 0 0 0 0 1\n0.030 2 0 0 0 0 0 1\n");
    // Row 3 goes back; the bad line 4 and a comment do not matter; equal stamps are in order.
    let b = write(dir.path(), "cf2.tum", "# t x y z qx qy qz qw\n0.020 1 0 0 0 0 0 1\n0.015 1 0 0 0 0 0 1\nbad\n0.015 1 0 0 0 0 0 1\n");
    for e in [TrajectoryPair::open(&a, &b).err().unwrap(), TrajectoryPair::single(&b).err().unwrap(), check_time_order(&b).unwrap_err()] {
        let e = e.to_string();
        assert!(e.starts_with(&format!("{}:3: stamp 0.015 s is before row 2's 0.020 s", b.display())), "{e}");
        assert!(e.contains("out of time order") && e.contains("refused") && !e.contains('\n'), "{e}");
    }
    let sorted = write(dir.path(), "ok.tum", "0.010 1 0 0 0 0 0 1\nbad line\n0.010 1 0 0 0 0 0 1\n0.020 1 0 0 0 0 0 1\n");
    check_time_order(&sorted).unwrap();
    let mut pair = TrajectoryPair::open(&a, &sorted).unwrap();
    while pair.next_raw().is_some() {}
    assert_eq!(pair.damage().undecodable, 1, "other bad lines stay skipped and counted");
    assert_eq!(pair.time_order().time_ordered, Some(true));
}
