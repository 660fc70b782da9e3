//! One IPC hop with a 525 KB camera frame: iceoryx2 zero-copy (loan, write
//! in place, send + notify, WaitSet-style wake-up, receive) against the same
//! frame through a Unix domain socket, between two processes, side by side.
//!
//! `cargo bench -p shm-schemas --bench ipc_hop` prints p50/p99/max of each and
//! the ratio; the target is an iceoryx2 p99 of at most 0.2 ms (runtime.md).
//! The latency is one way: the receiver stamps its receive time (same
//! CLOCK_MONOTONIC in both processes) into a small acknowledgement.

use std::io::{Read, Write};
use std::os::unix::net::{UnixListener, UnixStream};
use std::process::{Child, Command};
use std::time::Duration;

use hdrhistogram::Histogram;
use shm_schemas::clock::monotonic_ns;
use shm_schemas::run::Topic;
use shm_schemas::{CameraFrame, Control, Endpoint, MessageKind, RunIdentity, FRAME_BYTES, SCHEMA_VERSION};

const FRAME: Topic = Topic { data: "bench/frame", event: "bench/frame/ev", buffer: 2, publishers: 1 };
const ACK: Topic = Topic { data: "bench/ack", event: "bench/ack/ev", buffer: 2, publishers: 1 };
const ROLE: &str = "QHEBB_BENCH_ROLE";
const WARMUP: usize = 200;
const ITERS: usize = 3000;
const TIMEOUT: Duration = Duration::from_secs(5);

type BoxError = Box<dyn std::error::Error>;

fn main() -> Result<(), BoxError> {
    match std::env::var(ROLE).as_deref() {
        Ok("iox") => return iox_echo(),
        Ok("uds") => return uds_echo(),
        _ => {}
    }
    let iox = iox_bench()?;
    let uds = uds_bench()?;
    let us = |h: &Histogram<u64>, q: f64| h.value_at_quantile(q) as f64 / 1000.0;
    println!("one IPC hop, {FRAME_BYTES} B frame, {ITERS} frames, one way (us):");
    for (name, h) in [("iceoryx2 zero-copy", &iox), ("unix domain socket", &uds)] {
        println!("  {name:<20} p50 {:>8.1}  p99 {:>8.1}  max {:>8.1}", us(h, 0.5), us(h, 0.99), h.max() as f64 / 1000.0);
    }
    println!(
        "  ratio uds/iceoryx2: p50 {:.1}x  p99 {:.1}x   (target: iceoryx2 p99 <= 200 us: {})",
        us(&uds, 0.5) / us(&iox, 0.5),
        us(&uds, 0.99) / us(&iox, 0.99),
        if us(&iox, 0.99) <= 200.0 { "met" } else { "NOT met" }
    );
    Ok(())
}

fn spawn(role: &str, run: &RunIdentity, extra: &[(&str, String)]) -> Result<Child, BoxError> {
    let mut cmd = Command::new(std::env::current_exe()?);
    cmd.env(ROLE, role);
    let _key = run.hand_down(&mut cmd)?;
    for (k, v) in extra {
        cmd.env(k, v);
    }
    Ok(cmd.spawn()?)
}

fn iox_bench() -> Result<Histogram<u64>, BoxError> {
    let run = RunIdentity::fresh()?;
    let ep = Endpoint::new(&run, "bench-sender", SCHEMA_VERSION)?;
    let frames = ep.sender::<CameraFrame>(&FRAME)?;
    let acks = ep.receiver::<Control>(&ACK)?;
    let mut child = spawn("iox", &run, &[])?;
    let mut hist = Histogram::<u64>::new(3)?;
    let mut n: u64 = 0;
    // The echo is up when it acknowledges a frame.
    let res = (|| -> Result<(), BoxError> {
        loop {
            send_frame(&frames, &run, n)?;
            if let Some(t) = wait_ack(&acks, n, Duration::from_millis(50))? {
                let _ = t;
                break;
            }
            n += 1;
        }
        for i in 0..WARMUP + ITERS {
            n += 1;
            let sent = send_frame(&frames, &run, n)?;
            let recv = wait_ack(&acks, n, TIMEOUT)?.ok_or("iceoryx2 echo timed out")?;
            if i >= WARMUP {
                hist.record(recv.saturating_sub(sent))?;
            }
        }
        Ok(())
    })();
    // Frame id u64::MAX tells the echo to exit.
    send_frame(&frames, &run, u64::MAX)?;
    child.wait()?;
    drop((frames, acks, ep));
    let _ = std::fs::remove_dir_all(&run.root);
    res.map(|()| hist)
}

/// Writes a full frame in place (pattern bytes), stamps and sends it; returns the send stamp.
fn send_frame(frames: &shm_schemas::Sender<CameraFrame>, run: &RunIdentity, n: u64) -> Result<u64, BoxError> {
    let mut loan = frames.loan()?;
    let msg = loan.msg();
    msg.header = shm_schemas::Header::new(SCHEMA_VERSION, MessageKind::Frame, run.run_id, n);
    msg.info = Default::default();
    msg.width = shm_schemas::FRAME_WIDTH as u32;
    msg.height = shm_schemas::FRAME_HEIGHT as u32;
    msg.pixels.fill(n as u8);
    let t = monotonic_ns();
    msg.header.stamps[0] = t;
    loan.send()?;
    Ok(t)
}

fn wait_ack(acks: &shm_schemas::Receiver<Control>, n: u64, timeout: Duration) -> Result<Option<u64>, BoxError> {
    let deadline = monotonic_ns() + timeout.as_nanos() as u64;
    loop {
        while let Some(ack) = acks.receive()? {
            let ack = ack.map_err(|r| r.error)?;
            if ack.header.frame_id == n {
                return Ok(Some(ack.header.stamps[1]));
            }
        }
        let now = monotonic_ns();
        if now >= deadline {
            return Ok(None);
        }
        acks.wait(Duration::from_nanos(deadline - now))?;
    }
}

fn iox_echo() -> Result<(), BoxError> {
    let run = RunIdentity::from_env()?;
    let ep = Endpoint::new(&run, "bench-echo", SCHEMA_VERSION)?;
    let frames = ep.receiver::<CameraFrame>(&FRAME)?;
    let acks = ep.sender::<Control>(&ACK)?;
    loop {
        frames.wait(Duration::from_secs(10))?;
        while let Some(f) = frames.receive()? {
            let f = f.map_err(|r| r.error)?;
            let t = monotonic_ns();
            let id = f.header.frame_id;
            if id == u64::MAX {
                return Ok(());
            }
            // Touch the payload as a consumer would.
            std::hint::black_box(f.pixels[FRAME_BYTES / 2]);
            let mut loan = acks.loan()?;
            let m = loan.msg();
            m.header = shm_schemas::Header::new(SCHEMA_VERSION, MessageKind::Control, run.run_id, id);
            m.header.stamps[1] = t;
            loan.send()?;
        }
    }
}

fn uds_bench() -> Result<Histogram<u64>, BoxError> {
    let dir = tempfile::tempdir()?;
    let path = dir.path().join("hop.sock");
    let listener = UnixListener::bind(&path)?;
    let run = RunIdentity::fresh()?;
    let mut child = spawn("uds", &run, &[("QHEBB_BENCH_SOCK", path.display().to_string())])?;
    let (mut stream, _) = listener.accept()?;
    let mut frame = vec![0u8; FRAME_BYTES];
    let mut hist = Histogram::<u64>::new(3)?;
    let mut ack = [0u8; 8];
    for i in 0..WARMUP + ITERS {
        frame[8..].fill(i as u8);
        let t = monotonic_ns();
        frame[..8].copy_from_slice(&t.to_le_bytes());
        stream.write_all(&frame)?;
        stream.read_exact(&mut ack)?;
        if i >= WARMUP {
            hist.record(u64::from_le_bytes(ack).saturating_sub(t))?;
        }
    }
    drop(stream);
    child.wait()?;
    Ok(hist)
}

fn uds_echo() -> Result<(), BoxError> {
    let path = std::env::var("QHEBB_BENCH_SOCK")?;
    let mut stream = UnixStream::connect(path)?;
    let mut frame = vec![0u8; FRAME_BYTES];
    loop {
        match stream.read_exact(&mut frame) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(()),
            Err(e) => return Err(e.into()),
        }
        let t = monotonic_ns();
        std::hint::black_box(frame[FRAME_BYTES / 2]);
        stream.write_all(&t.to_le_bytes())?;
    }
}
