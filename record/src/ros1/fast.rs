//! A ROS 1 PoseStamped read at its offsets: `uint32 seq`, `time stamp`
//! (u32 sec, u32 nsec), `string frame_id` (u32 length, bytes), then the
//! seven float64 of the pose, little-endian and packed. Only for a
//! definition whose plan reads that very layout ([`is_standard_pose`]);
//! a message that does not fit it exactly goes to the plan, which says why.

use crate::flight::Message;
use crate::msg::{Header, Point, Pose, PoseStamped, Quaternion};

/// The pose of `data` in the standard layout, using every byte; `None` if
/// it is not one. Without `frame_id` the frame id is left empty.
pub(super) fn pose_at_offsets(data: &[u8], frame_id: bool) -> Option<PoseStamped> {
    let word = |at: usize| data.get(at..at + 4).and_then(|b| b.try_into().ok()).map(u32::from_le_bytes);
    let (sec, nsec, len) = (word(4)?, word(8)?, word(12)? as usize);
    if nsec >= 1_000_000_000 || data.len() != 16 + len.checked_add(56)? {
        return None;
    }
    let frame_id = if frame_id { String::from_utf8_lossy(&data[16..16 + len]).into_owned() } else { String::new() };
    let doubles = &data[16 + len..];
    let v: [f64; 7] = std::array::from_fn(|k| f64::from_le_bytes(doubles[8 * k..8 * k + 8].try_into().expect("8 bytes")));
    let header = Header { stamp_ns: i64::from(sec) * 1_000_000_000 + i64::from(nsec), frame_id };
    Some(PoseStamped { header, pose: Pose { position: Point { x: v[0], y: v[1], z: v[2] }, orientation: Quaternion { x: v[3], y: v[4], z: v[5], w: v[6] } } })
}

/// A PoseStamped in the standard layout with every value distinct, and the
/// message it is: a plan that decodes these bytes to this message reads
/// the standard layout (a field more, less or elsewhere would use other
/// bytes, or put another value in a field).
fn probe() -> (Vec<u8>, PoseStamped) {
    let mut bytes = Vec::new();
    for w in [7u32, 1_700_000_123, 456_789, 3] {
        bytes.extend_from_slice(&w.to_le_bytes());
    }
    bytes.extend_from_slice(b"map");
    let v = [1.5, -2.25, 3.125, 0.1, 0.2, 0.3, 0.9];
    for x in v {
        bytes.extend_from_slice(&f64::to_le_bytes(x));
    }
    let header = Header { stamp_ns: 1_700_000_123_000_456_789, frame_id: "map".into() };
    let pose = Pose { position: Point { x: v[0], y: v[1], z: v[2] }, orientation: Quaternion { x: v[3], y: v[4], z: v[5], w: v[6] } };
    (bytes, PoseStamped { header, pose })
}

/// Whether `decode_by_plan` reads the standard layout: it decodes the probe
/// to the probe's message, as [`pose_at_offsets`] does.
pub(super) fn is_standard_pose(decode_by_plan: impl Fn(&[u8]) -> crate::Result<Message>) -> bool {
    let (bytes, want) = probe();
    let fast = pose_at_offsets(&bytes, true);
    matches!(decode_by_plan(&bytes), Ok(Message::Pose(p)) if p == want) && fast.as_ref() == Some(&want)
}
