//! CDR encoding of the messages: the 4-byte encapsulation header `00 01 00 00`
//! (CDR, little-endian) followed by the plain-CDR body, alignment counted from
//! after the header, as ROS 2 middleware writes it. Decoding never allocates
//! more than the input holds: string and sequence lengths are checked against
//! the remaining bytes before anything is read.

use byteorder::LittleEndian;

use crate::error::{RecordError, Result};
use crate::msg::RosMessage;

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
}
