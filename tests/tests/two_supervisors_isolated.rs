//! Two supervisors at once: each run has its own prefix, both complete with
//! every frame accounted, no message of the other run is met (0 foreign-header
//! rejections), and neither leaves anything in /dev/shm.

use e2e_tests::{assert_all_accounted, assert_no_shm_left, Drive};

const FRAMES: u64 = 25;

#[test]
fn two_supervisors_isolated() {
    let args = ["--mode", "lockstep", "--frames", "25"];
    let drives = [Drive::start(&args), Drive::start(&args)];
    let ids: Vec<String> = drives.iter().map(|d| d.run_id()).collect();
    assert_ne!(ids[0], ids[1], "runs share a prefix");
    for (drive, id) in drives.into_iter().zip(&ids) {
        let run = drive.finish();
        run.assert_success();
        let r = run.report();
        assert_eq!(&r.run_id, id);
        assert_all_accounted(r, FRAMES);
        for (stage, rej) in &r.rejected {
            assert_eq!(rej.header, 0, "{stage} refused foreign headers in run {id}");
        }
        for (topic, rej) in &r.refused {
            assert_eq!(rej.header, 0, "the supervisor refused foreign {topic} headers in run {id}");
        }
        assert_no_shm_left(r);
    }
}
