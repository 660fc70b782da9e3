//! Persistent worker threads for the per-filter stage. Created once per
//! `set_threads`, fed each frame through bounded channels (a frame spawns
//! nothing and allocates nothing); the spectrum is shared read-only through
//! an `Arc` that every worker drops before it reports back, so the caller
//! can refill it in place for the next frame.

use super::filters::{run_filter, FilterPlan, Scratch};
use crossbeam::channel::{bounded, Receiver, Sender};
use rustfft::num_complex::Complex32;
use std::sync::Arc;
use std::thread::JoinHandle;

/// The filter plans, shared by all threads.
pub(super) struct Bank {
    pub filters: Vec<FilterPlan>,
    pub blocks: usize,
}

/// One frame's spectrum in both layouts: column-major (`[kc * nr + kr]`)
/// and row-major (`[kr * nc + kc]`, only filled when a plan reads it).
pub(super) struct Frame {
    pub cols: Vec<Complex32>,
    pub rows: Vec<Complex32>,
}

impl Frame {
    pub fn layout(&self, transposed: bool) -> &[Complex32] {
        if transposed {
            &self.rows
        } else {
            &self.cols
        }
    }
}

/// Runs `filters` of the bank for one frame into `out` (all features).
pub(super) fn run_filters(bank: &Bank, filters: &[usize], frame: &Frame, scratch: &mut Scratch, out: &mut [f32]) {
    for &k in filters {
        let f = &bank.filters[k];
        run_filter(f, k, frame.layout(f.transposed), bank.blocks, scratch, out);
    }
}

/// The CPUs this process may run on (all of them where that is unknown).
pub(super) fn allowed_cpus() -> Vec<usize> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: a zeroed cpu_set_t is a valid empty set; the call only
        // writes into it.
        let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        if unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) } == 0 {
            return (0..libc::CPU_SETSIZE as usize).filter(|&c| unsafe { libc::CPU_ISSET(c, &set) }).collect();
        }
    }
    (0..std::thread::available_parallelism().map_or(1, |n| n.get())).collect()
}

/// Pins the calling thread to one CPU (Linux; elsewhere a no-op).
pub(super) fn pin_current_thread(cpu: usize) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: as above; the set names one CPU below CPU_SETSIZE.
        let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        if cpu >= libc::CPU_SETSIZE as usize {
            return Err(std::io::Error::other(format!("CPU {cpu} out of range")));
        }
        unsafe { libc::CPU_SET(cpu, &mut set) };
        if unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = cpu;
    Ok(())
}

struct Job {
    frame: Arc<Frame>,
    features: Vec<f32>,
}

pub(super) struct Worker {
    /// The filters this worker computes.
    pub filters: Vec<usize>,
    tx: Option<Sender<Job>>,
    rx: Receiver<Vec<f32>>,
    handle: Option<JoinHandle<()>>,
    /// The result buffer while it is not with the worker.
    features: Option<Vec<f32>>,
    pending: bool,
}

impl Worker {
    /// A worker for `filters`, pinned to `cpu` when given.
    pub fn spawn(bank: Arc<Bank>, filters: Vec<usize>, n_features: usize, cpu: Option<usize>) -> std::io::Result<Self> {
        let (tx, job_rx) = bounded::<Job>(1);
        let (done_tx, rx) = bounded::<Vec<f32>>(1);
        let mine = filters.clone();
        let handle = std::thread::Builder::new().name("gist-worker".into()).spawn(move || {
            if let Some(cpu) = cpu {
                if let Err(e) = pin_current_thread(cpu) {
                    tracing::warn!("cannot pin a GIST worker to CPU {cpu}: {e}");
                }
            }
            let mut scratch = Scratch::new(&bank.filters, bank.blocks);
            while let Ok(Job { frame, mut features }) = job_rx.recv() {
                run_filters(&bank, &mine, &frame, &mut scratch, &mut features);
                drop(frame);
                if done_tx.send(features).is_err() {
                    break;
                }
            }
        })?;
        Ok(Self { filters, tx: Some(tx), rx, handle: Some(handle), features: Some(vec![0.0; n_features]), pending: false })
    }

    /// Hands the frame to the worker; false if it is gone.
    pub fn start(&mut self, frame: &Arc<Frame>) -> bool {
        let (Some(tx), Some(features)) = (&self.tx, self.features.take()) else {
            return false;
        };
        match tx.send(Job { frame: Arc::clone(frame), features }) {
            Ok(()) => {
                self.pending = true;
                true
            }
            Err(back) => {
                self.features = Some(back.0.features);
                false
            }
        }
    }

    /// Waits for the worker's results and copies its filters' features into
    /// `out`; false if it had none (the caller then computes them).
    pub fn finish(&mut self, out: &mut [f32], per_filter: usize) -> bool {
        if !std::mem::take(&mut self.pending) {
            return false;
        }
        let Ok(features) = self.rx.recv() else {
            tracing::warn!("GIST worker thread stopped; computing its filters on the caller");
            self.tx = None;
            return false;
        };
        for &k in &self.filters {
            let r = k * per_filter..(k + 1) * per_filter;
            out[r.clone()].copy_from_slice(&features[r]);
        }
        self.features = Some(features);
        true
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        self.tx = None;
        if let Some(h) = self.handle.take() {
            h.join().ok();
        }
    }
}
