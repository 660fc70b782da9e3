//! Persistent worker threads for the per-filter stage. Created once per
//! `set_threads`, fed each frame through bounded channels (a frame spawns
//! nothing and allocates nothing); the spectrum is shared read-only through
//! an `Arc` that every worker drops before it reports back, so the caller
//! can refill it in place for the next frame. The caller and the workers
//! claim filters from one queue per frame (most expensive first), so no
//! thread idles while another still has a static share to finish; each
//! filter is computed whole by one thread, so the output does not depend on
//! who claimed what.

use super::filters::{run_filter, FilterPlan, Scratch};
use super::split::{ErasedStage, Stage};
use crossbeam::channel::{bounded, Receiver, RecvError, Sender, TryRecvError};
use rustfft::num_complex::Complex32;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a thread polls for the next message of a frame before it
/// sleeps. A frame's split stages follow each other within tens of
/// microseconds, but waking a sleeping thread costs 70 to 110 us on these
/// virtual machines (measured), about a tenth of a stage; between frames
/// (after the filter stage) the worker sleeps at once, leaving the core to
/// other processes.
const SPIN: Duration = Duration::from_micros(500);

/// `rx.recv()`, polling for up to `spin` first.
fn recv_spinning<T>(rx: &Receiver<T>, spin: Duration) -> Result<T, RecvError> {
    let start = Instant::now();
    loop {
        match rx.try_recv() {
            Ok(v) => return Ok(v),
            Err(TryRecvError::Disconnected) => return Err(RecvError),
            Err(TryRecvError::Empty) if start.elapsed() < spin => std::hint::spin_loop(),
            Err(TryRecvError::Empty) => return rx.recv(),
        }
    }
}

/// The filter plans, shared by all threads.
pub(super) struct Bank {
    pub filters: Vec<FilterPlan>,
    pub blocks: usize,
    /// Filter indices, most expensive first: the order they are claimed in.
    pub order: Vec<usize>,
}

impl Bank {
    pub fn new(filters: Vec<FilterPlan>, blocks: usize) -> Self {
        let mut order: Vec<usize> = (0..filters.len()).collect();
        order.sort_by(|&a, &b| filters[b].cost.total_cmp(&filters[a].cost));
        Self { filters, blocks, order }
    }
}

/// One frame's spectrum in both layouts: column-major (`[kc * nr + kr]`)
/// and row-major (`[kr * nc + kc]`, only filled when a plan reads it).
pub(super) struct Frame {
    pub cols: Vec<Complex32>,
    pub rows: Vec<Complex32>,
    /// The next position of `Bank::order` to claim.
    pub next: AtomicUsize,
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

/// Computes filter `k` of the bank for one frame into `out` (all features).
pub(super) fn compute_filter(bank: &Bank, k: usize, frame: &Frame, scratch: &mut Scratch, out: &mut [f32]) {
    let f = &bank.filters[k];
    run_filter(f, k, frame.layout(f.transposed), bank.blocks, scratch, out);
}

/// Claims and computes filters until the frame's queue is empty; the
/// computed ones are appended to `done` (capacity: all filters).
pub(super) fn claim_filters(bank: &Bank, frame: &Frame, scratch: &mut Scratch, out: &mut [f32], done: &mut Vec<usize>) {
    loop {
        let i = frame.next.fetch_add(1, Ordering::Relaxed);
        let Some(&k) = bank.order.get(i) else { return };
        compute_filter(bank, k, frame, scratch, out);
        done.push(k);
    }
}

/// The CPUs this process may run on (all of them where that is unknown).
pub(super) fn allowed_cpus() -> Vec<usize> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: a zeroed cpu_set_t is a valid empty set; the call only
        // writes into it.
        let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        // SAFETY: `set` is a valid cpu_set_t of the size passed; the call writes into it only.
        if unsafe { libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set) } == 0 {
            // SAFETY: `c` < CPU_SETSIZE, the size of `set`.
            return (0..libc::CPU_SETSIZE as usize).filter(|&c| unsafe { libc::CPU_ISSET(c, &set) }).collect();
        }
    }
    (0..std::thread::available_parallelism().map_or(1, |n| n.get())).collect()
}

/// Pins the calling thread to one CPU (Linux; elsewhere a no-op).
pub(super) fn pin_current_thread(cpu: usize) -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        // SAFETY: a zeroed cpu_set_t is a valid empty set.
        let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
        if cpu >= libc::CPU_SETSIZE as usize {
            return Err(std::io::Error::other(format!("CPU {cpu} out of range")));
        }
        // SAFETY: `cpu` < CPU_SETSIZE (checked above), the size of `set`.
        unsafe { libc::CPU_SET(cpu, &mut set) };
        // SAFETY: `set` is a valid cpu_set_t of the size passed; the call only reads it.
        if unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) } != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = cpu;
    Ok(())
}

/// What a worker is asked to do.
enum Job {
    /// Claim filters of the frame; the buffers carry the results back.
    Filters { frame: Arc<Frame>, features: Vec<f32>, done: Vec<usize> },
    /// Run one part of a split stage.
    Stage { stage: ErasedStage, part: usize, parts: usize },
}

/// The buffers of a finished filter job: features and the filters computed.
type Results = (Vec<f32>, Vec<usize>);

enum Reply {
    Filters(Results),
    Stage,
}

pub(super) struct Worker {
    tx: Option<Sender<Job>>,
    rx: Receiver<Reply>,
    handle: Option<JoinHandle<()>>,
    /// The result buffers while they are not with the worker.
    buffers: Option<Results>,
    pending: bool,
}

impl Worker {
    /// A worker for the bank, pinned to `cpu` when given.
    pub fn spawn(bank: Arc<Bank>, cpu: Option<usize>) -> std::io::Result<Self> {
        let (tx, job_rx) = bounded::<Job>(1);
        let (done_tx, rx) = bounded::<Reply>(1);
        let buffers = (vec![0.0; bank.filters.len() * bank.blocks * bank.blocks], Vec::with_capacity(bank.filters.len()));
        let handle = std::thread::Builder::new().name("gist-worker".into()).spawn(move || {
            if let Some(cpu) = cpu {
                if let Err(e) = pin_current_thread(cpu) {
                    tracing::warn!("cannot pin a GIST worker to CPU {cpu}: {e}");
                }
            }
            let mut scratch = Scratch::new(&bank.filters, bank.blocks);
            // A split stage is followed by another stage or the filters of
            // the same frame; the filter stage ends the frame.
            let mut spin = Duration::ZERO;
            while let Ok(job) = recv_spinning(&job_rx, spin) {
                let reply = match job {
                    Job::Filters { frame, mut features, mut done } => {
                        done.clear();
                        claim_filters(&bank, &frame, &mut scratch, &mut features, &mut done);
                        drop(frame);
                        spin = Duration::ZERO;
                        Reply::Filters((features, done))
                    }
                    Job::Stage { stage, part, parts } => {
                        // SAFETY: `Pool::run` keeps the stage alive until this reply.
                        unsafe { stage.run(part, parts) };
                        spin = SPIN;
                        Reply::Stage
                    }
                };
                if done_tx.send(reply).is_err() {
                    break;
                }
            }
        })?;
        Ok(Self { tx: Some(tx), rx, handle: Some(handle), buffers: Some(buffers), pending: false })
    }

    /// Sends a job; false (and `pending` unset) if the worker is gone.
    fn send(&mut self, job: Job) -> Result<(), Job> {
        let Some(tx) = &self.tx else { return Err(job) };
        tx.send(job).map_err(|e| e.0)?;
        self.pending = true;
        Ok(())
    }

    /// The worker's reply to the pending job; `None` if there is none or
    /// the worker died (it is then dropped from the pool's work).
    fn reply(&mut self) -> Option<Reply> {
        if !std::mem::take(&mut self.pending) {
            return None;
        }
        let reply = recv_spinning(&self.rx, SPIN).ok();
        if reply.is_none() {
            tracing::warn!("GIST worker thread stopped; the caller takes over its work");
            self.tx = None;
        }
        reply
    }

    /// Hands the frame to the worker; false if it is gone.
    pub fn start(&mut self, frame: &Arc<Frame>) -> bool {
        let Some((features, done)) = self.buffers.take() else {
            return false;
        };
        match self.send(Job::Filters { frame: Arc::clone(frame), features, done }) {
            Ok(()) => true,
            Err(Job::Filters { features, done, .. }) => {
                self.buffers = Some((features, done));
                false
            }
            Err(Job::Stage { .. }) => false,
        }
    }

    /// Waits for the worker's results, copies the features of the filters
    /// it computed into `out` and marks them in `computed`. A filter the
    /// worker claimed but never reported (it died) stays unmarked, for the
    /// caller to compute.
    pub fn finish(&mut self, out: &mut [f32], per_filter: usize, computed: &mut [bool]) {
        let Some(Reply::Filters((features, done))) = self.reply() else {
            return;
        };
        for &k in &done {
            let r = k * per_filter..(k + 1) * per_filter;
            out[r.clone()].copy_from_slice(&features[r]);
            computed[k] = true;
        }
        self.buffers = Some((features, done));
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

/// The caller's helpers: the persistent workers.
#[derive(Default)]
pub(super) struct Pool {
    pub workers: Vec<Worker>,
}

impl Pool {
    /// Parts a split stage is cut into: the caller and one per worker.
    pub fn parts(&self) -> usize {
        1 + self.workers.len()
    }

    /// Runs every part of `stage`: part 0 on the caller, part `i + 1` on
    /// worker `i` (or on the caller where that worker is gone), and returns
    /// when all are done. False if a worker died while running its part,
    /// which may then be half done: the caller must redo the stages from
    /// inputs they do not overwrite.
    pub fn run(&mut self, stage: &Stage<'_>) -> bool {
        let parts = self.parts();
        for (i, w) in self.workers.iter_mut().enumerate() {
            // SAFETY: this function waits below for every worker's reply
            // (or its death) before `stage` can go out of scope.
            let job = Job::Stage { stage: unsafe { ErasedStage::new(stage) }, part: i + 1, parts };
            w.send(job).ok();
        }
        // Waits for the workers even if a part on this thread panics.
        let mut join = Join(&mut self.workers);
        stage(0, parts);
        for (i, w) in join.0.iter().enumerate() {
            if !w.pending {
                stage(i + 1, parts);
            }
        }
        join.wait()
    }
}

/// Waits for every pending worker, on drop too.
struct Join<'a>(&'a mut [Worker]);

impl Join<'_> {
    /// False if a pending worker died instead of replying.
    fn wait(&mut self) -> bool {
        let mut all = true;
        for w in self.0.iter_mut() {
            if w.pending && w.reply().is_none() {
                all = false;
            }
        }
        all
    }
}

impl Drop for Join<'_> {
    fn drop(&mut self) {
        self.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::{Bank, Pool, Worker};
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::{Arc, Mutex};
    use std::thread::{self, ThreadId};

    fn pool(threads: usize) -> Pool {
        let bank = Arc::new(Bank::new(Vec::new(), 8));
        Pool { workers: (1..threads).map(|_| Worker::spawn(Arc::clone(&bank), None).expect("spawn")).collect() }
    }

    #[test]
    fn a_split_stage_runs_every_part_once() {
        let mut pool = pool(3);
        let hits: Vec<AtomicUsize> = (0..3).map(|_| AtomicUsize::new(0)).collect();
        assert!(pool.run(&|part, parts| {
            assert_eq!(parts, 3);
            hits[part].fetch_add(1, Ordering::SeqCst);
        }));
        assert!(hits.iter().all(|h| h.load(Ordering::SeqCst) == 1));
    }

    #[test]
    fn a_worker_that_dies_in_a_stage_leaves_its_part_to_the_caller() {
        let mut pool = pool(2);
        let caller = thread::current().id();
        // The worker panics in its part: the stage reports it, not the caller.
        assert!(!pool.run(&|part, _| {
            if part == 1 && thread::current().id() != caller {
                panic!("injected worker fault");
            }
        }));
        let ran: Mutex<Vec<(usize, ThreadId)>> = Mutex::new(Vec::new());
        assert!(pool.run(&|part, _| ran.lock().expect("lock").push((part, thread::current().id()))));
        let mut ran = ran.into_inner().expect("lock");
        ran.sort_by_key(|r| r.0);
        assert_eq!(ran, vec![(0, caller), (1, caller)]);
    }
}
