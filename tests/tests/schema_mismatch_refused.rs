//! A vision-proc speaking schema version 999 (what a build with
//! QHEBB_SCHEMA_VERSION=999 does) is refused with a clear error.

#[test]
fn schema_mismatch_refused() {
    let run = e2e_tests::drive(&["--frames", "10", "--child-arg", "vision=--schema-version=999"]);
    let stderr = &run.stderr;
    assert_eq!(run.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("schema version mismatch"), "{stderr}");
    assert!(stderr.contains("999"), "{stderr}");
    assert!(stderr.contains("vision-proc"), "{stderr}");
}
