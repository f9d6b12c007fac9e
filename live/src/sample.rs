//! One sample off the network, decoded: the path every byte from a DDS
//! publisher takes (and the fuzz target `live_sample`). Bounded by the
//! payload: record's CDR decoder checks every length against the bytes
//! present, so a hostile or truncated sample is an error, never a panic or
//! a large allocation.

use record::msg::PoseStamped;

/// A PoseStamped from its CDR payload (the 4-byte encapsulation header
/// included), or why it is not one.
pub fn decode_pose(payload: &[u8]) -> Result<PoseStamped, record::RecordError> {
    record::cdr::decode::<PoseStamped>(payload)
}

#[cfg(test)]
mod tests {
    use record::msg::Header;

    use super::*;

    #[test]
    fn a_pose_decodes_and_every_cut_of_it_is_an_error() {
        let p = PoseStamped { header: Header::new(1_700_000_000_123_456_789, "world"), ..Default::default() };
        let bytes = record::cdr::encode(&p).unwrap();
        assert_eq!(decode_pose(&bytes).unwrap(), p);
        for cut in 0..bytes.len() - 1 {
            assert!(decode_pose(&bytes[..cut]).is_err(), "cut at {cut}");
        }
        let mut big_endian = bytes.clone();
        big_endian[1] = 0;
        assert!(decode_pose(&big_endian).is_err());
    }
}
