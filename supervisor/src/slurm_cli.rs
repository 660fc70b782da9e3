//! `--slurm` for `supervisor suite` and `supervisor tune`: the options of
//! the submission, and what every array task reruns (docs/cluster.md).

use std::path::Path;

use grids::slurm::{self, ArrayJob, Resources};

#[derive(clap::Args, Debug, Clone)]
pub struct SlurmArgs {
    /// Submit to Slurm instead of running here: a job array of the tasks
    /// not yet finished, and a collect job after it (docs/cluster.md).
    #[arg(long)]
    pub slurm: bool,
    /// With --slurm: write the sbatch scripts, submit nothing.
    #[arg(long, requires = "slurm")]
    dry_run: bool,
    /// Slurm partition.
    #[arg(long, requires = "slurm")]
    partition: Option<String>,
    /// Time limit per task (Slurm syntax: 30, 1:00:00, 1-0).
    #[arg(long, requires = "slurm")]
    time: Option<String>,
    /// CPUs per task (a pipeline uses about 2: sim's renderer, vision's GIST).
    #[arg(long, requires = "slurm", default_value_t = 2)]
    cpus_per_task: u32,
    /// Memory per task (Slurm syntax: 4G).
    #[arg(long, requires = "slurm")]
    mem: Option<String>,
    /// A further sbatch option for every job, e.g. --sbatch-arg=--account=lab (repeatable).
    #[arg(long = "sbatch-arg", requires = "slurm", allow_hyphen_values = true)]
    sbatch_args: Vec<String>,
}

/// The submission options, dropped from the command every task reruns.
const FLAGS: &[&str] = &["--slurm", "--dry-run"];
const WITH_VALUE: &[&str] = &["--partition", "--time", "--cpus-per-task", "--mem", "--sbatch-arg"];

impl SlurmArgs {
    /// Writes and (unless --dry-run) submits `tasks` of this invocation:
    /// each task reruns it with `task_args` (where `slurm::TASK` becomes
    /// the index), the collect job with `collect_args`. `drop` names more
    /// options of this invocation that the tasks must not see.
    pub fn submit(&self, name: &str, dir: &Path, tasks: Vec<usize>, drop: &[&str], task_args: &[&str], collect_args: &[&str]) -> anyhow::Result<()> {
        let argv: Vec<String> = std::env::args().collect();
        let with_value: Vec<&str> = WITH_VALUE.iter().chain(drop).copied().collect();
        let base = slurm::rerun_args(&argv, FLAGS, &with_value);
        let with = |extra: &[&str]| base.iter().cloned().chain(extra.iter().map(|s| s.to_string())).collect::<Vec<_>>();
        let n = tasks.len();
        let job = ArrayJob { name: name.into(), dir: dir.to_path_buf(), tasks, task_command: with(task_args), collect_command: with(collect_args) };
        let res = Resources {
            partition: self.partition.clone(),
            time: self.time.clone(),
            cpus_per_task: self.cpus_per_task,
            mem: self.mem.clone(),
            extra: self.sbatch_args.clone(),
        };
        let sub = job.submit(&res, self.dry_run)?;
        match (&sub.array_job, &sub.collect_job) {
            (Some(a), Some(c)) => {
                println!("slurm: submitted job array {a} ({n} tasks) and collect job {c} (after the array)");
                println!("slurm: logs in {}", dir.join("logs").display());
            }
            _ => println!(
                "slurm: dry run, {n} tasks; submit with: jid=$(sbatch --parsable {}) && sbatch --dependency=afterany:$jid {}",
                sub.array_script.display(),
                sub.collect_script.display()
            ),
        }
        Ok(())
    }
}
