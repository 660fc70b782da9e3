//! The schema version every message header carries.
//!
//! It is a build-time constant; `QHEBB_SCHEMA_VERSION=<n>` at build time
//! overrides it, so a binary built against another schema can be produced
//! without editing the source. Receivers compare it with their own value and
//! refuse a mismatch (see [`crate::Header::check`]).

/// Version of the message layouts and their meaning. Bump it on any change
/// to a message type or to the meaning of a field.
pub const SCHEMA_VERSION: u32 = match option_env!("QHEBB_SCHEMA_VERSION") {
    Some(s) => parse_u32(s),
    // 2: sub-stage stamps (physics, auto-pilot, GIST, predict, train, logged).
    // 3: Features carries the GIST only (no channel coding).
    // 4: a person's hands in steps and frames; the viewer's Wheel message.
    // 5: every header carries the run key's tag; Status counts foreign messages.
    // 6: the record node's Recorded acknowledgement.
    None => 6,
};

/// `const` decimal parser for the build-time override (a bad value fails the build).
const fn parse_u32(s: &str) -> u32 {
    let b = s.as_bytes();
    assert!(!b.is_empty(), "QHEBB_SCHEMA_VERSION is empty");
    let mut v: u32 = 0;
    let mut i = 0;
    while i < b.len() {
        assert!(b[i].is_ascii_digit(), "QHEBB_SCHEMA_VERSION must be a decimal number");
        v = v * 10 + (b[i] - b'0') as u32;
        i += 1;
    }
    v
}

#[cfg(test)]
mod tests {
    #[test]
    fn parses_decimal() {
        assert_eq!(super::parse_u32("42"), 42);
        assert_eq!(super::parse_u32("0"), 0);
    }
}
