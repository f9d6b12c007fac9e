//! CDR encoding of the messages: the 4-byte encapsulation header `00 01 00 00`
//! (CDR, little-endian) followed by the plain-CDR body, alignment counted from
//! after the header, as ROS 2 middleware writes it. Decoding never allocates
//! more than the input holds: string and sequence lengths are checked against
//! the remaining bytes before anything is read.

use byteorder::LittleEndian;

use crate::error::{RecordError, Result};
use crate::msg::{Header, Point, Pose, PoseStamped, Quaternion, RosMessage, from_ros_time};

/// The encapsulation header for little-endian plain CDR.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Append the CDR encoding of `msg` (header included) to `out`.
pub fn encode_into<T: RosMessage>(msg: &T, out: &mut Vec<u8>) -> Result<()> {
    out.extend_from_slice(&CDR_LE_HEADER);
    cdr_encoding::to_writer::<T, LittleEndian, _>(&mut *out, msg).map_err(|e| RecordError::Cdr { type_name: T::TYPE, what: e.to_string() })
}

/// The CDR encoding of `msg`, header included.
pub fn encode<T: RosMessage>(msg: &T) -> Result<Vec<u8>> {
    let mut out = Vec::with_capacity(128);
    encode_into(msg, &mut out)?;
    Ok(out)
}

/// Decode a CDR payload (header included). Accepts the little-endian header
/// (`00 01`); a big-endian payload (`00 00`) is refused with an error.
pub fn decode<T: RosMessage>(data: &[u8]) -> Result<T> {
    let err = |what: String| RecordError::Cdr { type_name: T::TYPE, what };
    let Some((head, body)) = data.split_first_chunk::<4>() else {
        return Err(err(format!("payload of {} bytes is shorter than the 4-byte encapsulation header", data.len())));
    };
    match head[..2] {
        [0x00, 0x01] => {}
        [0x00, 0x00] => return Err(err("big-endian CDR is not supported".into())),
        _ => {
            return Err(err(format!("unknown encapsulation {:02x} {:02x}", head[0], head[1])));
        }
    }
    let (msg, _used) = cdr_encoding::from_bytes::<T, LittleEndian>(body).map_err(|e| err(e.to_string()))?;
    Ok(msg)
}

/// [`decode`] for `geometry_msgs/msg/PoseStamped`, the message of every
/// mocap stream: read at its offsets (stamp, frame id, then seven doubles
/// at the next multiple of 8), as the benches' decode-only floor reads it;
/// serde's decoding was a third of the reader's time. A payload it does
/// not recognise as a well-formed pose (short, big-endian, a frame id
/// without its NUL or not UTF-8, nanoseconds ≥ 10⁹) goes to [`decode`],
/// so errors, and what is accepted, stay serde's.
pub fn decode_pose_stamped(data: &[u8]) -> Result<PoseStamped> {
    pose_stamped_at_offsets(data, true).map_or_else(|| decode(data), Ok)
}

/// [`decode_pose_stamped`] with the frame id left empty (it is checked, not
/// kept): the same poses and the same errors, without an allocation per
/// message, for a reader whose consumer places poses by their topic.
pub fn decode_pose_stamped_unframed(data: &[u8]) -> Result<PoseStamped> {
    let mut pose = pose_stamped_at_offsets(data, false).map_or_else(|| decode::<PoseStamped>(data), Ok)?;
    pose.header.frame_id = String::new();
    Ok(pose)
}

/// The pose at its offsets, its frame id kept if `frame_id`.
fn pose_stamped_at_offsets(data: &[u8], keep_frame_id: bool) -> Option<PoseStamped> {
    let body = data.strip_prefix(&CDR_LE_HEADER[..2])?.get(2..)?;
    let word = |at: usize| body.get(at..at + 4).and_then(|b| b.try_into().ok()).map(u32::from_le_bytes);
    let (sec, nanosec, len) = (word(0)? as i32, word(4)?, word(8)? as usize);
    let (0, frame_id) = body.get(12..12 + len)?.split_last()? else {
        return None;
    };
    // An ASCII frame id (as every one seen) is valid UTF-8 without the general check.
    let frame_id = match keep_frame_id {
        true => std::str::from_utf8(frame_id).ok()?.to_owned(),
        false if frame_id.is_ascii() || std::str::from_utf8(frame_id).is_ok() => String::new(),
        false => return None,
    };
    let start = (12 + len).next_multiple_of(8);
    let doubles = body.get(start..start + 56)?;
    let v: [f64; 7] = std::array::from_fn(|k| f64::from_le_bytes(doubles[8 * k..8 * k + 8].try_into().expect("8 bytes")));
    let header = Header { stamp_ns: from_ros_time(sec, nanosec)?, frame_id };
    let pose = Pose { position: Point { x: v[0], y: v[1], z: v[2] }, orientation: Quaternion { x: v[3], y: v[4], z: v[5], w: v[6] } };
    Some(PoseStamped { header, pose })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::*;

    #[test]
    fn pose_stamped_bytes_match_the_ros2_layout() {
        let msg = PoseStamped {
            header: Header::new(1_500_000_002, "world"),
            pose: Pose { position: Point { x: 1.0, y: 2.0, z: 3.0 }, orientation: Quaternion::default() },
        };
        let bytes = encode(&msg).unwrap();
        let mut want = vec![0, 1, 0, 0];
        want.extend_from_slice(&1i32.to_le_bytes());
        want.extend_from_slice(&500_000_002u32.to_le_bytes());
        want.extend_from_slice(&6u32.to_le_bytes());
        want.extend_from_slice(b"world\0");
        want.extend_from_slice(&[0, 0]); // pad the string end (offset 18) to 8-byte alignment (20 → 24)
        want.extend_from_slice(&[0; 4]);
        for v in [1.0f64, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0] {
            want.extend_from_slice(&v.to_le_bytes());
        }
        assert_eq!(bytes, want);
        assert_eq!(decode::<PoseStamped>(&bytes).unwrap(), msg);
        // docs/PERFORMANCE.md quotes this size for the benches' poses (frame "world").
        assert_eq!(bytes.len(), 84);
    }

    #[test]
    fn negative_stamps_split_into_floor_seconds() {
        let msg = PointStamped { header: Header::new(-1, "w"), point: Point::default() };
        let bytes = encode(&msg).unwrap();
        assert_eq!(&bytes[4..8], &(-1i32).to_le_bytes());
        assert_eq!(&bytes[8..12], &999_999_999u32.to_le_bytes());
        assert_eq!(decode::<PointStamped>(&bytes).unwrap(), msg);
    }

    #[test]
    fn stamps_beyond_int32_seconds_are_refused() {
        let msg = PointStamped { header: Header::new(i64::MAX, "w"), point: Point::default() };
        assert!(encode(&msg).unwrap_err().to_string().contains("outside ROS time"));
    }

    #[test]
    fn hostile_lengths_fail_without_allocating() {
        // A string length of 4 GiB in a 20-byte payload.
        let mut data = vec![0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0];
        data.extend_from_slice(&u32::MAX.to_le_bytes());
        data.extend_from_slice(b"abcd");
        assert!(decode::<PoseStamped>(&data).is_err());
        // A sequence of 4 billion transforms in an 8-byte payload.
        let mut data = vec![0, 1, 0, 0];
        data.extend_from_slice(&u32::MAX.to_le_bytes());
        assert!(decode::<TfMessage>(&data).is_err());
        // A curve of 4 billion points after a valid CatenaryState prefix.
        let mut good = encode(&CatenaryState::default()).unwrap();
        let n = good.len();
        good[n - 4..].copy_from_slice(&u32::MAX.to_le_bytes());
        assert!(decode::<CatenaryState>(&good).is_err());
    }

    #[test]
    fn short_or_foreign_payloads_are_errors() {
        assert!(decode::<PoseStamped>(&[0, 1]).is_err());
        assert!(decode::<PoseStamped>(&[0, 0, 0, 0, 1, 2, 3]).unwrap_err().to_string().contains("big-endian"));
        let bytes = encode(&PoseStamped::default()).unwrap();
        assert!(decode::<PoseStamped>(&bytes[..bytes.len() - 1]).is_err());
    }

    #[test]
    fn poses_at_offsets_decode_as_serde_does() {
        let as_text = |r: Result<PoseStamped>| r.map_err(|e| e.to_string());
        let mut payloads = Vec::new();
        for frame in ["", "w", "world", "mocap_w", "a_frame_of_nine"] {
            for stamp_ns in [0, 1_700_000_000_123_456_789, -1] {
                let q = Quaternion { x: 0.1, y: -0.2, z: 0.3, w: 0.9 };
                let msg = PoseStamped { header: Header::new(stamp_ns, frame), pose: Pose { position: Point { x: 1.5, y: -2.0, z: 1e-300 }, orientation: q } };
                let bytes = encode(&msg).unwrap();
                assert_eq!(decode_pose_stamped(&bytes).unwrap(), msg);
                payloads.extend((0..bytes.len()).map(|n| bytes[..n].to_vec()));
                payloads.push([bytes.as_slice(), &[7; 9]].concat());
                payloads.push(bytes);
            }
        }
        let good = encode(&PoseStamped { header: Header::new(5, "world"), pose: Pose::default() }).unwrap();
        let with = |at: usize, b: u8| {
            let mut d = good.clone();
            d[at] = b;
            d
        };
        // Big-endian, another encapsulation, options set; nanoseconds ≥ 1e9;
        // a frame id without its NUL, not UTF-8, longer than the payload, empty.
        payloads.extend([with(1, 0), with(1, 2), with(3, 1), with(11, 0x3c), with(21, b'x'), with(16, 0xff), with(12, 200)]);
        payloads.push([&good[..12], &0u32.to_le_bytes(), &[0; 60]].concat());
        let unframed = |r: Result<PoseStamped>| as_text(r.map(|mut m| (m.header.frame_id = String::new(), m).1));
        for p in &payloads {
            assert_eq!(as_text(decode_pose_stamped(p)), as_text(decode::<PoseStamped>(p)), "{p:?}");
            // Without the frame id: the same poses and errors, the frame id empty.
            assert_eq!(as_text(decode_pose_stamped_unframed(p)), unframed(decode::<PoseStamped>(p)), "{p:?}");
        }
    }
}
