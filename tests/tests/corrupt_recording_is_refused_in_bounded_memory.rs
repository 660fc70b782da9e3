//! A recording whose first chunk declares a 4 GiB compression string (one
//! corrupt length prefix) is refused by `supervisor replay` with an error
//! that says where, in bounded memory (`ulimit -v`, where the `mcap` crate
//! once reserved the declared length and aborted), and the refused replay
//! leaves no folder.

use std::process::{Command, Output};

use e2e_tests::bin_dir;

/// Byte offset of the first chunk record (opcode 0x06) of an MCAP file.
fn first_chunk(bytes: &[u8]) -> usize {
    let mut at = 8;
    while at + 9 <= bytes.len() {
        let len = u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        if bytes[at] == 0x06 {
            return at;
        }
        at += 9 + len;
    }
    panic!("no chunk record");
}

#[test]
fn corrupt_recording_is_refused_in_bounded_memory() {
    let dir = tempfile::tempdir().unwrap();
    let sh = |script: &str| -> Output {
        let out = Command::new("sh")
            .arg("-c")
            .arg(script)
            .current_dir(dir.path())
            .env("NO_COLOR", "1")
            .env("SUPERVISOR", bin_dir().join("supervisor"))
            .output()
            .unwrap();
        eprintln!("+ {script}\n{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        out
    };
    let recorded = sh(r#""$SUPERVISOR" --quiet record --town town1 --segments 0 --max-frames-per-segment 20 --out rec"#);
    assert!(recorded.status.success());
    let mcap = dir.path().join("rec/recording.mcap");
    let mut bytes = std::fs::read(&mcap).unwrap();
    // Chunk body: start, end, uncompressed size (u64 each), CRC (u32), then
    // the compression string's u32 length.
    let length = first_chunk(&bytes) + 9 + 28;
    bytes[length..length + 4].copy_from_slice(&u32::MAX.to_le_bytes());
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();

    let out = sh(r#"ulimit -v 4000000; "$SUPERVISOR" --quiet replay bad.mcap --out replayed"#);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let at = length - 9 - 28;
    assert!(stderr.contains(&format!("corrupt chunk record at byte {at}")) && stderr.contains("compression"), "{stderr}");
    assert!(!stderr.contains("memory allocation") && !stderr.contains("panicked"), "{stderr}");
    assert!(!dir.path().join("replayed").exists(), "a refused replay left its folder");
}
