//! Running a sweep on a Slurm cluster: an sbatch script for a job array
//! (one array index per unfinished task, `--requeue` safe: a requeued or
//! pre-empted task runs `pedirl sweep task` again, which resumes from the
//! checkpoint), its submission, and the queue's view of the array
//! (`squeue`, and `sacct` when accounting is on).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde::{Deserialize, Serialize};

use super::plan::Plan;
use super::SweepError;
use crate::store::atomic::write_bytes_atomically;

/// The folder of the script, the job records and the array's output.
pub const SLURM_DIR: &str = "slurm";
/// The sbatch script.
pub const SCRIPT_FILE: &str = "sweep.sbatch";
/// The submitted jobs (`jobs.json`).
pub const JOBS_FILE: &str = "jobs.json";

/// What the job array asks of Slurm.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SlurmOptions {
    /// Partition (`--partition`; absent: the cluster's default).
    pub partition: Option<String>,
    /// Time limit per task (`--time`, e.g. `01:00:00`).
    pub time: Option<String>,
    /// CPUs per task (`--cpus-per-task`; IRL's rollouts use them all).
    pub cpus_per_task: u32,
    /// Memory per task (`--mem`, e.g. `2G`).
    pub mem: Option<String>,
    /// Most tasks running at once (`--array=...%K`).
    pub array_limit: Option<u32>,
    /// The job name.
    pub job_name: String,
    /// The pedirl binary the nodes run (absolute; it must be reachable
    /// from every node).
    pub program: PathBuf,
}

/// A submitted job array.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SubmittedJob {
    /// Slurm's job id of the array.
    pub job_id: String,
    /// The plan indices in it.
    pub indices: Vec<usize>,
}

/// `indices` (sorted) as Slurm's array ranges, e.g. `0-3,5,7-8`.
pub fn array_ranges(indices: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let start = indices[i];
        let mut end = start;
        while i + 1 < indices.len() && indices[i + 1] == end + 1 {
            i += 1;
            end = indices[i];
        }
        parts.push(if start == end { start.to_string() } else { format!("{start}-{end}") });
        i += 1;
    }
    parts.join(",")
}

/// Single-quotes `text` for sh.
fn quoted(text: &str) -> String {
    format!("'{}'", text.replace('\'', r"'\''"))
}

/// The sbatch script running the tasks `indices` of `plan`.
pub fn script(plan: &Plan, indices: &[usize], options: &SlurmOptions) -> String {
    let out = plan.root.join(SLURM_DIR).join("%A_%a.out");
    let array = match options.array_limit {
        Some(k) => format!("{}%{k}", array_ranges(indices)),
        None => array_ranges(indices),
    };
    let mut s = String::from("#!/bin/sh\n");
    s += &format!("#SBATCH --job-name={}\n", options.job_name);
    s += &format!("#SBATCH --array={array}\n");
    s += &format!("#SBATCH --cpus-per-task={}\n", options.cpus_per_task.max(1));
    s += "#SBATCH --ntasks=1\n";
    s += "#SBATCH --requeue\n";
    s += "#SBATCH --open-mode=append\n";
    s += &format!("#SBATCH --output={}\n", out.display());
    s += &format!("#SBATCH --chdir={}\n", plan.root.display());
    if let Some(p) = &options.partition {
        s += &format!("#SBATCH --partition={p}\n");
    }
    if let Some(t) = &options.time {
        s += &format!("#SBATCH --time={t}\n");
    }
    if let Some(m) = &options.mem {
        s += &format!("#SBATCH --mem={m}\n");
    }
    s += &format!(
        "\n# Written by `pedirl sweep slurm` for the {} tasks of {}.\n\
         # Array index = plan index (tasks.json). `pedirl sweep task` skips a\n\
         # finished task and resumes an unfinished one from its checkpoint, so a\n\
         # requeued or pre-empted array task continues where it stopped.\n\
         echo \"pedirl sweep: task $SLURM_ARRAY_TASK_ID on $(hostname), restart ${{SLURM_RESTART_COUNT:-0}}\"\n",
        plan.tasks.len(),
        plan.root.display()
    );
    s += &format!(
        "exec {} sweep task {} --index \"$SLURM_ARRAY_TASK_ID\"\n",
        quoted(&options.program.display().to_string()),
        quoted(&plan.root.display().to_string())
    );
    s
}

impl SlurmOptions {
    /// Refuses a value that would not stay one `#SBATCH` option (empty,
    /// or with white space or control characters), naming its flag.
    pub fn check(&self) -> Result<(), SweepError> {
        let values = [
            ("--partition", self.partition.as_deref()),
            ("--time", self.time.as_deref()),
            ("--mem", self.mem.as_deref()),
            ("--job-name", Some(self.job_name.as_str())),
        ];
        for (flag, value) in values {
            if let Some(v) = value {
                if v.is_empty() || v.chars().any(|c| c.is_whitespace() || c.is_control()) {
                    return Err(SweepError::Slurm {
                        command: format!("pedirl sweep slurm {flag}"),
                        message: format!("{v:?} is not one sbatch value (empty, or with spaces or control characters)"),
                    });
                }
            }
        }
        Ok(())
    }
}

/// Writes `DIR/slurm/sweep.sbatch` for `indices`; returns its path.
pub fn write_script(plan: &Plan, indices: &[usize], options: &SlurmOptions) -> Result<PathBuf, SweepError> {
    options.check()?;
    let dir = plan.root.join(SLURM_DIR);
    std::fs::create_dir_all(&dir).map_err(|source| SweepError::Write { path: dir.clone(), source })?;
    let path = dir.join(SCRIPT_FILE);
    write_bytes_atomically(&path, script(plan, indices, options).as_bytes())
        .map_err(|source| SweepError::Write { path: path.clone(), source })?;
    Ok(path)
}

/// Runs `program args`, returning its standard output.
fn command_output(program: &str, args: &[&str]) -> Result<String, SweepError> {
    let shown = format!("{program} {}", args.join(" "));
    let output = Command::new(program)
        .args(args)
        .output()
        .map_err(|e| SweepError::Slurm { command: shown.clone(), message: e.to_string() })?;
    if !output.status.success() {
        let message = String::from_utf8_lossy(&output.stderr).trim().to_string();
        return Err(SweepError::Slurm { command: shown, message: format!("{} ({message})", output.status) });
    }
    Ok(String::from_utf8_lossy(&output.stdout).into_owned())
}

/// Submits `script` with `sbatch --parsable` and records the job in
/// `DIR/slurm/jobs.json`.
pub fn submit(plan: &Plan, script: &Path, indices: &[usize]) -> Result<SubmittedJob, SweepError> {
    let script_text = script.display().to_string();
    let out = command_output("sbatch", &["--parsable", &script_text])?;
    // `--parsable` prints `JOBID` or `JOBID;CLUSTER`.
    let job_id = out.trim().split(';').next().unwrap_or_default().to_string();
    if job_id.is_empty() || !job_id.chars().all(|c| c.is_ascii_digit()) {
        return Err(SweepError::Slurm {
            command: "sbatch".into(),
            message: format!("unexpected output `{}`", out.trim()),
        });
    }
    let job = SubmittedJob { job_id, indices: indices.to_vec() };
    let mut jobs = submitted_jobs(plan)?;
    jobs.push(job.clone());
    let path = plan.root.join(SLURM_DIR).join(JOBS_FILE);
    let json = serde_json::to_vec_pretty(&jobs)
        .map_err(|e| SweepError::Parse { path: path.clone(), message: e.to_string() })?;
    write_bytes_atomically(&path, &json).map_err(|source| SweepError::Write { path, source })?;
    Ok(job)
}

/// The job arrays submitted for `plan`, oldest first.
pub fn submitted_jobs(plan: &Plan) -> Result<Vec<SubmittedJob>, SweepError> {
    let path = plan.root.join(SLURM_DIR).join(JOBS_FILE);
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text).map_err(|e| SweepError::Parse { path, message: e.to_string() }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Vec::new()),
        Err(source) => Err(SweepError::Read { path, source }),
    }
}

/// Slurm's state of an array task (e.g. `PENDING`, `RUNNING`, `FAILED`),
/// with its reason when pending.
#[derive(Debug, Clone, PartialEq)]
pub struct QueueState {
    /// `JOBID_INDEX`.
    pub job: String,
    /// The state.
    pub state: String,
    /// The reason (squeue's `%r`), if any.
    pub reason: Option<String>,
}

/// The queue's view of the plan's array tasks, by plan index: the newest
/// submission's `squeue` entries, then `sacct` for tasks that left the
/// queue. Empty when the Slurm commands are absent or say nothing.
pub fn queue_states(plan: &Plan) -> BTreeMap<usize, QueueState> {
    let mut states = BTreeMap::new();
    let Ok(jobs) = submitted_jobs(plan) else { return states };
    for job in &jobs {
        // sacct first, so that squeue's live view wins.
        if let Ok(out) = command_output("sacct", &["-n", "-P", "-X", "-j", &job.job_id, "-o", "JobID,State"]) {
            for line in out.lines() {
                let mut fields = line.split('|');
                if let (Some(id), Some(state)) = (fields.next(), fields.next()) {
                    if let Some(index) = id.split_once('_').and_then(|(_, i)| i.parse::<usize>().ok()) {
                        let state = state.split_whitespace().next().unwrap_or(state).to_string();
                        states.insert(index, QueueState { job: id.to_string(), state, reason: None });
                    }
                }
            }
        }
        if let Ok(out) = command_output("squeue", &["-h", "-r", "-j", &job.job_id, "-o", "%i|%K|%T|%r"]) {
            for line in out.lines() {
                let fields: Vec<&str> = line.split('|').collect();
                if let [id, index, state, reason] = fields[..] {
                    if let Ok(index) = index.parse::<usize>() {
                        let reason = (!reason.is_empty() && reason != "None").then(|| reason.to_string());
                        states.insert(index, QueueState { job: id.to_string(), state: state.to_string(), reason });
                    }
                }
            }
        }
    }
    states
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_become_array_ranges() {
        assert_eq!(array_ranges(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_ranges(&[0, 2, 3, 5]), "0,2-3,5");
        assert_eq!(array_ranges(&[7]), "7");
    }

    #[test]
    fn an_option_cannot_add_script_lines() {
        let options =
            SlurmOptions { time: Some("1:00:00\n#SBATCH --x".into()), job_name: "j".into(), ..Default::default() };
        assert!(options.check().unwrap_err().to_string().contains("--time"));
        let fine = SlurmOptions { mem: Some("2G".into()), job_name: "j".into(), ..Default::default() };
        assert!(fine.check().is_ok());
    }

    #[test]
    fn quoting_survives_quotes() {
        assert_eq!(quoted("/a b/it's"), r"'/a b/it'\''s'");
    }
}
