//! Checks the length prefixes inside a record's body before the `mcap`
//! crate parses it: the crate reserves a string's declared length up front,
//! so one corrupt prefix (0xFFFFFFFF) would ask for 4 GiB and abort the
//! process instead of giving a damage report.

use mcap::records::op;

/// A length prefix in `record` that claims more bytes than the body holds.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("the {field} at byte {at} of the record claims {claimed} bytes, the record has {left} left")]
pub struct BadLength {
    pub field: &'static str,
    pub at: usize,
    pub claimed: u64,
    pub left: usize,
}

struct Walk<'a> {
    body: &'a [u8],
    at: usize,
}

impl Walk<'_> {
    fn skip(&mut self, n: usize, field: &'static str) -> Result<(), BadLength> {
        let left = self.body.len() - self.at;
        if n > left {
            return Err(BadLength { field, at: self.at, claimed: n as u64, left });
        }
        self.at += n;
        Ok(())
    }

    fn u32(&mut self, field: &'static str) -> Result<u32, BadLength> {
        let at = self.at;
        self.skip(4, field)?;
        Ok(u32::from_le_bytes(self.body[at..at + 4].try_into().expect("4 bytes")))
    }

    /// A `u32` length followed by that many bytes.
    fn prefixed(&mut self, field: &'static str) -> Result<(), BadLength> {
        let at = self.at;
        let n = self.u32(field)?;
        let left = self.body.len() - self.at;
        if n as usize > left {
            return Err(BadLength { field, at, claimed: n.into(), left });
        }
        self.at += n as usize;
        Ok(())
    }

    /// A `u32` byte length followed by string pairs.
    fn map(&mut self, field: &'static str) -> Result<(), BadLength> {
        let at = self.at;
        let n = self.u32(field)? as usize;
        let left = self.body.len() - self.at;
        if n > left {
            return Err(BadLength { field, at, claimed: n as u64, left });
        }
        let end = self.at + n;
        let mut inner = Walk { body: &self.body[..end], at: self.at };
        while inner.at < end {
            inner.prefixed(field)?;
            inner.prefixed(field)?;
        }
        self.at = end;
        Ok(())
    }
}

/// Checks every length prefix of the records that hold strings (header,
/// schema, channel, metadata, chunk); other records have fixed layouts or
/// are sliced by the crate itself.
pub fn check(opcode: u8, body: &[u8]) -> Result<(), BadLength> {
    let mut w = Walk { body, at: 0 };
    match opcode {
        op::HEADER => {
            w.prefixed("profile")?;
            w.prefixed("library")
        }
        op::SCHEMA => {
            w.skip(2, "schema id")?;
            w.prefixed("schema name")?;
            w.prefixed("schema encoding")?;
            w.prefixed("schema data")
        }
        op::CHANNEL => {
            w.skip(4, "channel ids")?;
            w.prefixed("topic")?;
            w.prefixed("message encoding")?;
            w.map("channel metadata")
        }
        op::METADATA => {
            w.prefixed("metadata name")?;
            w.map("metadata")
        }
        op::CHUNK => {
            w.skip(8 + 8 + 8 + 4, "chunk header")?;
            w.prefixed("compression")?;
            let at = w.at;
            w.skip(8, "compressed size")?;
            let size = u64::from_le_bytes(body[at..at + 8].try_into().expect("8 bytes"));
            let left = body.len() - w.at;
            if size > left as u64 {
                return Err(BadLength { field: "compressed size", at, claimed: size, left });
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

/// The records of an uncompressed chunk's data, each checked as [`check`]
/// does, so that the `mcap` crate never parses a record that lies about a
/// length.
pub fn check_records(data: &[u8]) -> Result<(), BadLength> {
    let mut at = 0;
    while at < data.len() {
        let left = data.len() - at;
        if left < 9 {
            return Err(BadLength { field: "record header", at, claimed: 9, left });
        }
        let opcode = data[at];
        let len = u64::from_le_bytes(data[at + 1..at + 9].try_into().expect("8 bytes"));
        if len > (left - 9) as u64 {
            return Err(BadLength { field: "record length", at, claimed: len, left: left - 9 });
        }
        let body = &data[at + 9..at + 9 + len as usize];
        check(opcode, body).map_err(|e| BadLength { at: at + 9 + e.at, ..e })?;
        at += 9 + len as usize;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn string(s: &str) -> Vec<u8> {
        let mut v = (s.len() as u32).to_le_bytes().to_vec();
        v.extend_from_slice(s.as_bytes());
        v
    }

    #[test]
    fn a_length_past_the_body_is_named() {
        let mut chunk = vec![0u8; 28];
        chunk.extend_from_slice(&u32::MAX.to_le_bytes());
        chunk.extend_from_slice(b"zstd");
        let e = check(op::CHUNK, &chunk).unwrap_err();
        assert_eq!((e.field, e.at, e.claimed), ("compression", 28, u64::from(u32::MAX)), "{e}");
        let mut header = string("qhebb");
        header.extend_from_slice(&string("lib"));
        assert_eq!(check(op::HEADER, &header), Ok(()));
        header.truncate(header.len() - 1);
        assert_eq!(check(op::HEADER, &header).unwrap_err().field, "library");
    }

    #[test]
    fn a_map_entry_past_the_map_is_named() {
        let mut meta = string("qhebb.recording");
        let mut pairs = string("town");
        pairs.extend_from_slice(&string("town1"));
        meta.extend_from_slice(&(pairs.len() as u32).to_le_bytes());
        meta.extend_from_slice(&pairs);
        assert_eq!(check(op::METADATA, &meta), Ok(()));
        let at = meta.len() - 5 - 4;
        meta[at..at + 4].copy_from_slice(&99u32.to_le_bytes());
        assert_eq!(check(op::METADATA, &meta).unwrap_err().field, "metadata");
    }
}
