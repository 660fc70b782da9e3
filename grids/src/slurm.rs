//! Grids as Slurm job arrays (docs/cluster.md): one array task per unit of
//! work (an experiment of the suite, a shard of the tuning grid), each
//! running the local command with its task index, and a collect job that
//! depends on the whole array (`afterany`) and writes the tables exactly
//! as a local run does. The scripts are plain `sbatch` files kept beside
//! the results, so a run can be inspected, edited and resubmitted by hand.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Why a job array was not written or submitted.
#[derive(Debug, thiserror::Error)]
pub enum SlurmError {
    #[error("{what} {path}: {source}")]
    Io { what: &'static str, path: PathBuf, source: std::io::Error },
    #[error("cannot run sbatch ({source}); is Slurm installed here? --dry-run writes the scripts only")]
    NoSbatch { source: std::io::Error },
    #[error("sbatch refused {script}: {stderr}")]
    Refused { script: PathBuf, stderr: String },
    #[error("sbatch printed no job id for {script}: {stdout:?}")]
    NoJobId { script: PathBuf, stdout: String },
    #[error("nothing to submit: every task has finished")]
    NothingToDo,
}

/// What every task asks of the scheduler.
#[derive(Debug, Clone, Default)]
pub struct Resources {
    pub partition: Option<String>,
    /// Wall-clock limit per task, in Slurm's syntax (`30`, `1:00:00`, `1-0`).
    pub time: Option<String>,
    pub cpus_per_task: u32,
    /// Memory per node, in Slurm's syntax (`4G`).
    pub mem: Option<String>,
    /// More `#SBATCH` lines, each an sbatch option (`--account=lab`).
    pub extra: Vec<String>,
}

/// One array and its collect step.
#[derive(Debug, Clone)]
pub struct ArrayJob {
    /// Job name; the collect job is `NAME-collect`.
    pub name: String,
    /// Where the scripts go; task logs go to `dir/logs`.
    pub dir: PathBuf,
    /// The array's task indices (those not yet finished).
    pub tasks: Vec<usize>,
    /// The command of one task; [`TASK`] in an argument becomes the task index.
    pub task_command: Vec<String>,
    /// The command of the collect step.
    pub collect_command: Vec<String>,
}

/// The argument of [`ArrayJob::task_command`] that becomes the task index.
pub const TASK: &str = "{task}";

/// What was written and, unless a dry run, submitted.
#[derive(Debug, Clone)]
pub struct Submission {
    pub array_script: PathBuf,
    pub collect_script: PathBuf,
    /// Job ids (`None` on a dry run).
    pub array_job: Option<String>,
    pub collect_job: Option<String>,
}

/// `0-3,7,9-10`: Slurm's `--array` syntax for `tasks` (sorted, deduplicated).
pub fn array_spec(tasks: &[usize]) -> String {
    let mut t = tasks.to_vec();
    t.sort_unstable();
    t.dedup();
    let mut out = String::new();
    let mut i = 0;
    while i < t.len() {
        let mut j = i;
        while j + 1 < t.len() && t[j + 1] == t[j] + 1 {
            j += 1;
        }
        if !out.is_empty() {
            out.push(',');
        }
        if j == i {
            let _ = write!(out, "{}", t[i]);
        } else {
            let _ = write!(out, "{}-{}", t[i], t[j]);
        }
        i = j + 1;
    }
    out
}

/// Single-quotes `s` for bash.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

fn script(name: &str, log: &Path, workdir: &Path, array: Option<&str>, res: &Resources, command: &str) -> String {
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(s, "#SBATCH --job-name={name}");
    if let Some(a) = array {
        let _ = writeln!(s, "#SBATCH --array={a}");
    }
    let _ = writeln!(s, "#SBATCH --output={}", log.display());
    let _ = writeln!(s, "#SBATCH --chdir={}", workdir.display());
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", res.cpus_per_task.max(1));
    let _ = writeln!(s, "#SBATCH --ntasks=1");
    for (key, v) in [("partition", &res.partition), ("time", &res.time), ("mem", &res.mem)] {
        if let Some(v) = v {
            let _ = writeln!(s, "#SBATCH --{key}={v}");
        }
    }
    for e in &res.extra {
        let _ = writeln!(s, "#SBATCH {e}");
    }
    s.push_str("set -euo pipefail\n");
    s.push_str(command);
    s.push('\n');
    s
}

impl ArrayJob {
    /// The two scripts' text: the array's and the collect step's.
    pub fn scripts(&self, res: &Resources) -> Result<(String, String), SlurmError> {
        let workdir = std::env::current_dir().map_err(|source| SlurmError::Io { what: "reading", path: ".".into(), source })?;
        let logs = self.dir.join("logs");
        // Each piece quoted, the task index spliced in between: `'--shard' ''"$SLURM_ARRAY_TASK_ID"'/8'`.
        let task: Vec<String> = self.task_command.iter().map(|a| a.split(TASK).map(quote).collect::<Vec<_>>().join("\"$SLURM_ARRAY_TASK_ID\"")).collect();
        let collect: Vec<String> = self.collect_command.iter().map(|a| quote(a)).collect();
        let array = script(&self.name, &logs.join("task-%a.out"), &workdir, Some(&array_spec(&self.tasks)), res, &format!("exec {}", task.join(" ")));
        let collect = script(
            &format!("{}-collect", self.name),
            &logs.join("collect.out"),
            &workdir,
            None,
            &Resources { cpus_per_task: 1, ..res.clone() },
            &format!("exec {}", collect.join(" ")),
        );
        Ok((array, collect))
    }

    /// Writes the scripts into `dir` and, unless `dry_run`, submits the
    /// array and then the collect job with `--dependency=afterany:ARRAY`.
    pub fn submit(&self, res: &Resources, dry_run: bool) -> Result<Submission, SlurmError> {
        if self.tasks.is_empty() {
            return Err(SlurmError::NothingToDo);
        }
        let logs = self.dir.join("logs");
        std::fs::create_dir_all(&logs).map_err(|source| SlurmError::Io { what: "creating", path: logs.clone(), source })?;
        let (array, collect) = self.scripts(res)?;
        let array_script = self.dir.join(format!("{}.sbatch", self.name));
        let collect_script = self.dir.join(format!("{}-collect.sbatch", self.name));
        for (path, text) in [(&array_script, &array), (&collect_script, &collect)] {
            std::fs::write(path, text).map_err(|source| SlurmError::Io { what: "writing", path: path.clone(), source })?;
        }
        if dry_run {
            return Ok(Submission { array_script, collect_script, array_job: None, collect_job: None });
        }
        let array_job = sbatch(&array_script, &[])?;
        let collect_job = sbatch(&collect_script, &[format!("--dependency=afterany:{array_job}")])?;
        Ok(Submission { array_script, collect_script, array_job: Some(array_job), collect_job: Some(collect_job) })
    }
}

/// `sbatch --parsable [args] script`; the job id it prints (`ID` or `ID;CLUSTER`).
fn sbatch(script: &Path, args: &[String]) -> Result<String, SlurmError> {
    let out = Command::new("sbatch").arg("--parsable").args(args).arg(script).output().map_err(|source| SlurmError::NoSbatch { source })?;
    if !out.status.success() {
        return Err(SlurmError::Refused { script: script.to_path_buf(), stderr: String::from_utf8_lossy(&out.stderr).trim().to_string() });
    }
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let id = stdout.trim().split(';').next().unwrap_or_default().to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(SlurmError::NoJobId { script: script.to_path_buf(), stdout });
    }
    Ok(id)
}

/// The running command line without the options that only submit (each
/// `--NAME VALUE` or `--NAME=VALUE` in `with_value`, each `--NAME` in
/// `flags`), with the executable made absolute: what every task reruns.
pub fn rerun_args(argv: &[String], flags: &[&str], with_value: &[&str]) -> Vec<String> {
    let mut out = Vec::with_capacity(argv.len());
    let mut it = argv.iter().enumerate();
    while let Some((i, a)) = it.next() {
        if i == 0 {
            let exe = std::env::current_exe().map_or_else(|_| a.clone(), |p| p.display().to_string());
            out.push(exe);
            continue;
        }
        let name = a.split_once('=').map_or(a.as_str(), |(n, _)| n);
        if flags.contains(&a.as_str()) {
            continue;
        }
        if with_value.contains(&name) {
            if !a.contains('=') {
                it.next();
            }
            continue;
        }
        out.push(a.clone());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_spec_compresses_runs() {
        assert_eq!(array_spec(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_spec(&[7, 0, 1, 9, 10, 3]), "0-1,3,7,9-10");
        assert_eq!(array_spec(&[5]), "5");
    }

    #[test]
    fn rerun_drops_the_submission_options_only() {
        let argv: Vec<String> =
            ["supervisor", "suite", "--slurm", "--partition", "debug", "--time=10", "--out", "runs/x", "--dry-run"].map(String::from).to_vec();
        let r = rerun_args(&argv, &["--slurm", "--dry-run"], &["--partition", "--time"]);
        assert_eq!(&r[1..], ["suite", "--out", "runs/x"]);
        assert!(Path::new(&r[0]).is_absolute());
    }

    #[test]
    fn scripts_quote_every_argument_and_take_the_task_index() {
        let job = ArrayJob {
            name: "qhebb-suite".into(),
            dir: "/tmp/x/slurm".into(),
            tasks: vec![0, 1, 4],
            task_command: ["/bin/supervisor", "suite", "--vary", "noisy N(0,0.251^2)", "--task", TASK, "--shard", "{task}/8"].map(String::from).to_vec(),
            collect_command: ["/bin/supervisor", "suite", "--status"].map(String::from).to_vec(),
        };
        let res = Resources { partition: Some("debug".into()), cpus_per_task: 2, ..Default::default() };
        let (array, collect) = job.scripts(&res).unwrap();
        assert!(array.contains("#SBATCH --array=0-1,4\n"), "{array}");
        assert!(array.contains("#SBATCH --partition=debug\n"), "{array}");
        assert!(array.contains("#SBATCH --output=/tmp/x/slurm/logs/task-%a.out\n"));
        let tail =
            "exec '/bin/supervisor' 'suite' '--vary' 'noisy N(0,0.251^2)' '--task' ''\"$SLURM_ARRAY_TASK_ID\"'' '--shard' ''\"$SLURM_ARRAY_TASK_ID\"'/8'\n";
        assert!(array.ends_with(tail), "{array}");
        // What bash makes of it: the index in place.
        let line = array.lines().last().unwrap().replacen("exec ", "printf '%s|' ", 1);
        let out = Command::new("bash").args(["-c", &line]).env("SLURM_ARRAY_TASK_ID", "5").output().unwrap();
        assert_eq!(String::from_utf8_lossy(&out.stdout), "/bin/supervisor|suite|--vary|noisy N(0,0.251^2)|--task|5|--shard|5/8|");
        assert!(!collect.contains("--array") && collect.contains("--cpus-per-task=1"), "{collect}");
        assert!(collect.ends_with("exec '/bin/supervisor' 'suite' '--status'\n"));
    }
}
