//! Monotonic timestamps comparable across processes (`CLOCK_MONOTONIC`, ns).

/// Nanoseconds on `CLOCK_MONOTONIC`; the same clock in every process of the
/// machine, so stage timestamps written by different processes subtract.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid out-pointer; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}
