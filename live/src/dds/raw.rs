//! Samples as raw CDR ([`RawCdr`]): the readers keep the bytes as they
//! came (decoding, and counting what does not decode, is the source's),
//! and the writers send bytes record's encoder made, the very bytes the
//! log holds.

use std::convert::Infallible;

use rustdds::RepresentationIdentifier;
use rustdds::no_key::{Decode, DefaultDecoder, DeserializerAdapter, SerializerAdapter};

/// A sample's CDR payload, the 4-byte encapsulation header included.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawCdr(pub Vec<u8>);

/// Reads and writes [`RawCdr`]: no decoding on the network thread.
pub struct RawAdapter;

/// The decoder of [`RawAdapter`]: the header put back in front of the bytes.
#[derive(Clone, Copy)]
pub struct RawDecoder;

/// Every representation is taken, so that what cannot be read is counted, not dropped unseen.
const ENCODINGS: [RepresentationIdentifier; 8] = [
    RepresentationIdentifier::CDR_LE,
    RepresentationIdentifier::CDR_BE,
    RepresentationIdentifier::PL_CDR_LE,
    RepresentationIdentifier::PL_CDR_BE,
    RepresentationIdentifier::CDR2_LE,
    RepresentationIdentifier::CDR2_BE,
    RepresentationIdentifier::D_CDR_LE,
    RepresentationIdentifier::D_CDR_BE,
];

impl DeserializerAdapter<RawCdr> for RawAdapter {
    type Error = Infallible;
    type Decoded = RawCdr;
    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &ENCODINGS
    }
    fn transform_decoded(decoded: RawCdr) -> RawCdr {
        decoded
    }
}

impl DefaultDecoder<RawCdr> for RawAdapter {
    type Decoder = RawDecoder;
    const DECODER: RawDecoder = RawDecoder;
}

impl<'de> Decode<'de, RawCdr> for RawDecoder {
    type Error = Infallible;
    fn decode_bytes(self, input: &'de [u8], encoding: RepresentationIdentifier) -> Result<RawCdr, Infallible> {
        let mut bytes = Vec::with_capacity(input.len() + 4);
        bytes.extend_from_slice(&encoding.to_bytes());
        bytes.extend_from_slice(&[0, 0]);
        bytes.extend_from_slice(input);
        Ok(RawCdr(bytes))
    }
}

impl SerializerAdapter<RawCdr> for RawAdapter {
    type Error = Infallible;
    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::CDR_LE
    }
    fn to_bytes(value: &RawCdr) -> Result<rustdds::bytes::Bytes, Infallible> {
        Ok(rustdds::bytes::Bytes::copy_from_slice(value.0.get(4..).unwrap_or_default()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raw_cdr_keeps_the_bytes_and_puts_the_header_back() {
        let RawCdr(bytes) = RawDecoder.decode_bytes(&[9, 8, 7], RepresentationIdentifier::CDR_LE).unwrap();
        assert_eq!(bytes, [0, 1, 0, 0, 9, 8, 7]);
        assert_eq!(&RawAdapter::to_bytes(&RawCdr(bytes)).unwrap()[..], [9, 8, 7]);
        assert!(RawAdapter::to_bytes(&RawCdr(vec![0, 1])).unwrap().is_empty());
    }
}
