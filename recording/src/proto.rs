//! The GIST channel in protobuf (datasets.md): `qhebb.Gist { uint64 frame
//! = 1; repeated float gist = 2; }` (proto3, so the floats are packed), 8.2
//! KB a frame where the same features as JSON numbers took about 20 KB.
//! Protobuf because MCAP tools decode it from the schema the file carries
//! (a `FileDescriptorSet`, written here by hand: the message is two fields,
//! which needs no protobuf code generator).

/// The message's full name, which is its MCAP schema name.
pub const GIST_MESSAGE: &str = "qhebb.Gist";

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// A length-delimited field (wire type 2).
fn bytes_field(out: &mut Vec<u8>, field: u64, bytes: &[u8]) {
    varint(out, field << 3 | 2);
    varint(out, bytes.len() as u64);
    out.extend_from_slice(bytes);
}

/// A varint field (wire type 0).
fn varint_field(out: &mut Vec<u8>, field: u64, v: u64) {
    varint(out, field << 3);
    varint(out, v);
}

/// One frame's features as a `qhebb.Gist` message.
pub fn encode_gist(frame: u64, gist: &[f32]) -> Vec<u8> {
    let mut out = Vec::with_capacity(16 + 4 * gist.len());
    varint_field(&mut out, 1, frame);
    let packed: Vec<u8> = gist.iter().flat_map(|v| v.to_le_bytes()).collect();
    bytes_field(&mut out, 2, &packed);
    out
}

/// Why a `qhebb.Gist` message could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ProtoError {
    #[error("the message ends inside a field")]
    Truncated,
    #[error("a varint longer than 10 bytes")]
    LongVarint,
    #[error("field {field} has wire type {wire}, which protobuf does not have")]
    WireType { field: u64, wire: u64 },
    #[error("{len} bytes of packed floats is not a whole number of floats")]
    Ragged { len: usize },
}

struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Cursor<'_> {
    fn varint(&mut self) -> Result<u64, ProtoError> {
        let mut v = 0u64;
        for i in 0..10 {
            let b = *self.data.get(self.pos).ok_or(ProtoError::Truncated)?;
            self.pos += 1;
            v |= u64::from(b & 0x7f) << (7 * i);
            if b & 0x80 == 0 {
                return Ok(v);
            }
        }
        Err(ProtoError::LongVarint)
    }

    fn take(&mut self, n: usize) -> Result<&[u8], ProtoError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.data.len()).ok_or(ProtoError::Truncated)?;
        let s = &self.data[self.pos..end];
        self.pos = end;
        Ok(s)
    }
}

/// Reads a `qhebb.Gist` message: its frame and features. Fields in any
/// order, unknown fields skipped, the floats packed or not.
pub fn decode_gist(data: &[u8]) -> Result<(u64, Vec<f32>), ProtoError> {
    let mut c = Cursor { data, pos: 0 };
    let (mut frame, mut gist) = (0u64, Vec::new());
    let float = |b: &[u8]| f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    while c.pos < data.len() {
        let key = c.varint()?;
        let (field, wire) = (key >> 3, key & 7);
        match (field, wire) {
            (1, 0) => frame = c.varint()?,
            (2, 2) => {
                let n = c.varint()? as usize;
                let b = c.take(n)?;
                if !n.is_multiple_of(4) {
                    return Err(ProtoError::Ragged { len: n });
                }
                gist.extend(b.chunks_exact(4).map(float));
            }
            (2, 5) => gist.push(float(c.take(4)?)),
            (_, 0) => {
                c.varint()?;
            }
            (_, 1) => {
                c.take(8)?;
            }
            (_, 2) => {
                let n = c.varint()? as usize;
                c.take(n)?;
            }
            (_, 5) => {
                c.take(4)?;
            }
            _ => return Err(ProtoError::WireType { field, wire }),
        }
    }
    Ok((frame, gist))
}

/// The `FileDescriptorSet` of `qhebb/gist.proto`: the schema MCAP readers
/// decode the channel with.
pub fn descriptor_set() -> Vec<u8> {
    // FieldDescriptorProto: name 1, number 3, label 4 (1 optional, 3
    // repeated), type 5 (2 float, 4 uint64), json_name 10.
    let field = |name: &str, number: u64, label: u64, ty: u64| {
        let mut f = Vec::new();
        bytes_field(&mut f, 1, name.as_bytes());
        varint_field(&mut f, 3, number);
        varint_field(&mut f, 4, label);
        varint_field(&mut f, 5, ty);
        bytes_field(&mut f, 10, name.as_bytes());
        f
    };
    // DescriptorProto: name 1, field 2.
    let mut message = Vec::new();
    bytes_field(&mut message, 1, b"Gist");
    bytes_field(&mut message, 2, &field("frame", 1, 1, 4));
    bytes_field(&mut message, 2, &field("gist", 2, 3, 2));
    // FileDescriptorProto: name 1, package 2, message_type 4, syntax 12.
    let mut file = Vec::new();
    bytes_field(&mut file, 1, b"qhebb/gist.proto");
    bytes_field(&mut file, 2, b"qhebb");
    bytes_field(&mut file, 4, &message);
    bytes_field(&mut file, 12, b"proto3");
    // FileDescriptorSet: file 1.
    let mut set = Vec::new();
    bytes_field(&mut set, 1, &file);
    set
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gist_round_trips_bit_for_bit() {
        let gist: Vec<f32> = (0..2048).map(|i| (i as f32 * 0.37).sin() * 1e-3).collect();
        let m = encode_gist(300, &gist);
        assert_eq!(m.len(), 1 + 2 + 1 + 2 + 4 * 2048);
        let (frame, back) = decode_gist(&m).unwrap();
        assert_eq!(frame, 300);
        assert!(back.iter().zip(&gist).all(|(a, b)| a.to_bits() == b.to_bits()));
    }

    #[test]
    fn unpacked_floats_and_unknown_fields_are_read_and_damage_is_refused() {
        // Field 9 (unknown, varint), then two unpacked floats, then the frame.
        let mut m = vec![9 << 3, 5];
        for v in [1.5f32, -2.0] {
            m.push(2 << 3 | 5);
            m.extend(v.to_le_bytes());
        }
        m.extend([1 << 3, 7]);
        assert_eq!(decode_gist(&m).unwrap(), (7, vec![1.5, -2.0]));
        let good = encode_gist(1, &[1.0, 2.0]);
        assert_eq!(decode_gist(&good[..good.len() - 1]), Err(ProtoError::Truncated));
        assert_eq!(decode_gist(&[2 << 3 | 2, 3, 0, 0, 0]), Err(ProtoError::Ragged { len: 3 }));
        assert!(matches!(decode_gist(&[1 << 3 | 7]), Err(ProtoError::WireType { .. })));
    }

    #[test]
    fn the_descriptor_names_the_message() {
        let d = descriptor_set();
        let text = String::from_utf8_lossy(&d);
        assert!(text.contains("qhebb/gist.proto") && text.contains("Gist") && text.contains("proto3"));
    }
}
