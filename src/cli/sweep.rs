//! `pedirl sweep plan|run|slurm|status|collect|remeasure|task`: sweeps of studies
//! over recordings, settings and seeds (docs/sweeps.md).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context};
use clap::{Args, Parser, Subcommand};

use pedirl::store::lock::DirLock;
use pedirl::sweep::file::LoadedSweep;
use pedirl::sweep::local::{LocalEvent, LocalRunner};
use pedirl::sweep::slurm::{self, SlurmOptions};
use pedirl::sweep::task::run_import;
use pedirl::sweep::{collect, remeasure, Plan, SweepStatus, TaskResult, TaskState};

#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Expand a sweep file into numbered tasks and write the plan
    /// (DIR/tasks.json, a folder with config.toml per task).
    Plan(PlanArgs),
    /// Run the unfinished tasks here, N at a time (finished ones are
    /// skipped, interrupted ones resume).
    Run(RunArgs),
    /// Write an sbatch script for a job array of the unfinished tasks and
    /// submit it.
    Slurm(SlurmArgs),
    /// What every task is doing: done, running, pending, failed (with its
    /// error), interrupted.
    Status(StatusArgs),
    /// Aggregate the finished tasks into sweep.csv, tasks.csv, sweep.md and
    /// box plots.
    Collect(CollectArgs),
    /// Measure the finished tasks again from their run folders with this
    /// binary (fills in measures added after they ran) and rewrite their
    /// result.json; collect afterwards.
    Remeasure(RemeasureArgs),
    /// Run one task (what `sweep run` and every Slurm array task run):
    /// import, then `pedirl run` into DIR/tasks/NAME/run, resuming an
    /// interrupted run; a finished task is skipped.
    Task(TaskArgs),
}

#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Sweep file (TOML, docs/sweeps.md).
    file: PathBuf,
    /// Sweep folder to write the plan into.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// Sweep folder (from `pedirl sweep plan`).
    dir: PathBuf,
    /// Tasks run at once.
    #[arg(long, default_value_t = 1, value_parser = super::count::<usize, 1, 4096>)]
    jobs: usize,
    /// Run only these task indices (e.g. `--only 0,3`).
    #[arg(long, value_delimiter = ',')]
    only: Vec<usize>,
}

#[derive(Debug, Args)]
pub struct SlurmArgs {
    /// Sweep folder (from `pedirl sweep plan`).
    dir: PathBuf,
    /// Partition.
    #[arg(long)]
    partition: Option<String>,
    /// Time limit per task (e.g. 01:00:00).
    #[arg(long)]
    time: Option<String>,
    /// CPUs per task.
    #[arg(long, default_value_t = 1, value_parser = super::count::<u32, 1, 4096>)]
    cpus_per_task: u32,
    /// Memory per task (e.g. 2G).
    #[arg(long)]
    mem: Option<String>,
    /// Most array tasks running at once.
    #[arg(long, value_parser = super::count::<u32, 1, 1_000_000>)]
    array_limit: Option<u32>,
    /// Job name.
    #[arg(long, default_value = "pedirl-sweep")]
    job_name: String,
    /// The pedirl binary the nodes run (default: this one).
    #[arg(long)]
    pedirl: Option<PathBuf>,
    /// Write the script, do not submit it.
    #[arg(long)]
    dry_run: bool,
}

#[derive(Debug, Args)]
pub struct StatusArgs {
    /// Sweep folder.
    dir: PathBuf,
}

#[derive(Debug, Args)]
pub struct CollectArgs {
    /// Sweep folder.
    dir: PathBuf,
    /// Output folder (default: the sweep folder).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct RemeasureArgs {
    /// Sweep folder.
    dir: PathBuf,
}

#[derive(Debug, Args)]
pub struct TaskArgs {
    /// Sweep folder.
    dir: PathBuf,
    /// Task index (tasks.json; the Slurm array index).
    #[arg(long)]
    index: usize,
}

pub fn run(cmd: SweepCommand) -> anyhow::Result<()> {
    match cmd {
        SweepCommand::Plan(args) => plan(args),
        SweepCommand::Run(args) => run_local(args),
        SweepCommand::Slurm(args) => submit(args),
        SweepCommand::Status(args) => status(args),
        SweepCommand::Collect(args) => collect_results(args),
        SweepCommand::Remeasure(args) => remeasure_results(args),
        SweepCommand::Task(args) => task(args),
    }
}

fn plan(args: PlanArgs) -> anyhow::Result<()> {
    let sweep = LoadedSweep::load(&args.file)?;
    let root = std::path::absolute(&args.out).with_context(|| format!("resolving {}", args.out.display()))?;
    if root.is_file() {
        bail!("{}: is a file; --out needs a folder", root.display());
    }
    let plan = Plan::expand(&sweep, &root)?;
    plan.write()?;
    outln!(
        "planned {} tasks ({} x {} x {}{}) from {} into {}",
        plan.tasks.len(),
        counted(plan.task_names().len(), "task"),
        counted(plan.setting_names().len(), "setting"),
        counted(sweep.file.seeds.len(), "seed"),
        sweep.file.folds.map_or(String::new(), |k| format!(" x {k} folds")),
        args.file.display(),
        root.join(pedirl::sweep::plan::PLAN_FILE).display()
    );
    for t in &plan.tasks {
        let import = t.import.as_ref().map_or(String::new(), |i| format!(", imports {}", i.file.display()));
        let fold = t.fold.map_or(String::new(), |f| format!(", fold {f}"));
        outln!("  {:>3} {} (seed {}{fold}{import})", t.index, t.name, t.seed);
    }
    outln!(
        "run them here with `pedirl sweep run {} --jobs N`, or on Slurm with `pedirl sweep slurm {}`",
        root.display(),
        root.display()
    );
    Ok(())
}

fn run_local(args: RunArgs) -> anyhow::Result<()> {
    let plan = Plan::read(&args.dir)?;
    for &i in &args.only {
        plan.task(i)?;
    }
    let program = std::env::current_exe().context("locating the pedirl binary")?;
    let runner = LocalRunner::new(program, args.jobs);
    let total = if args.only.is_empty() { plan.tasks.len() } else { args.only.len() };
    let mut ended = 0usize;
    let only = (!args.only.is_empty()).then_some(args.only.as_slice());
    let summary = runner.run(&plan, only, &mut |event| match event {
        LocalEvent::Skipped { task } => {
            ended += 1;
            noteln!("[{ended}/{total}] {}: done before, skipped", task.name);
        }
        LocalEvent::Started { task, resume } => {
            let how = if resume { "resuming from its checkpoint" } else { "started" };
            noteln!("[{ended}/{total}] {}: {how}", task.name);
        }
        LocalEvent::Finished { task, seconds, error } => {
            ended += 1;
            match error {
                None => noteln!("[{ended}/{total}] {}: done in {seconds:.1} s", task.name),
                Some(e) => noteln!("[{ended}/{total}] {}: FAILED after {seconds:.1} s: {e}", task.name),
            }
        }
    })?;
    outln!(
        "sweep {}: {} tasks run, {} done before, {} failed, in {:.1} s",
        args.dir.display(),
        summary.finished,
        summary.skipped,
        summary.failed.len(),
        summary.wall_time_s
    );
    if !summary.failed.is_empty() {
        bail!("{} tasks failed: {} (logs in their folders' log.txt)", summary.failed.len(), summary.failed.join(", "));
    }
    outln!("collect the results with `pedirl sweep collect {}`", args.dir.display());
    Ok(())
}

fn submit(args: SlurmArgs) -> anyhow::Result<()> {
    let plan = Plan::read(&args.dir)?;
    let indices: Vec<usize> = plan.tasks.iter().filter(|t| !plan.files(t).is_done()).map(|t| t.index).collect();
    if indices.is_empty() {
        outln!("all {} tasks of {} are done; nothing to submit", plan.tasks.len(), args.dir.display());
        return Ok(());
    }
    let program = match args.pedirl {
        Some(p) => std::path::absolute(&p).with_context(|| format!("resolving {}", p.display()))?,
        None => std::env::current_exe().context("locating the pedirl binary")?,
    };
    let options = SlurmOptions {
        partition: args.partition,
        time: args.time,
        cpus_per_task: args.cpus_per_task,
        mem: args.mem,
        array_limit: args.array_limit,
        job_name: args.job_name,
        program,
    };
    let script = slurm::write_script(&plan, &indices, &options)?;
    outln!("wrote {} (array {}, {} tasks)", script.display(), slurm::array_ranges(&indices), indices.len());
    if args.dry_run {
        outln!("not submitted (--dry-run); submit with `sbatch {}`", script.display());
        return Ok(());
    }
    let job = slurm::submit(&plan, &script, &indices)?;
    outln!("submitted job array {} ({} tasks)", job.job_id, job.indices.len());
    outln!("follow it with `pedirl sweep status {}`; output in {}/slurm/", args.dir.display(), plan.root.display());
    Ok(())
}

fn status(args: StatusArgs) -> anyhow::Result<()> {
    let plan = Plan::read(&args.dir)?;
    let status = SweepStatus::read(&plan);
    let counts: Vec<String> =
        status.counts().into_iter().filter(|(_, n)| *n > 0).map(|(w, n)| format!("{n} {w}")).collect();
    outln!("sweep {}: {} tasks: {}", args.dir.display(), status.tasks.len(), counts.join(", "));
    for t in &status.tasks {
        let detail = match &t.state {
            TaskState::Done => String::new(),
            TaskState::Running { iterations } | TaskState::Interrupted { iterations } => {
                format!(" ({iterations} IRL iterations recorded)")
            }
            TaskState::Pending { reason } => reason.as_ref().map_or(String::new(), |r| format!(" ({r})")),
            TaskState::Failed { error } => format!(": {error}"),
            TaskState::NotStarted => String::new(),
        };
        let queue = t.queue.as_ref().map_or(String::new(), |q| format!(" [slurm {} {}]", q.job, q.state));
        outln!("  {:>3} {} {}{detail}{queue}", t.index, t.name, t.state.word());
    }
    Ok(())
}

fn collect_results(args: CollectArgs) -> anyhow::Result<()> {
    let plan = Plan::read(&args.dir)?;
    let out = args.out.unwrap_or_else(|| args.dir.clone());
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let collected = collect(&plan, &out)?;
    outln!("collected {} of {} tasks", collected.finished, collected.planned);
    if !collected.missing.is_empty() {
        noteln!("not finished ({}): {}", collected.missing.len(), collected.missing.join(", "));
    }
    outln!("  table:   {}", collected.markdown.display());
    outln!(
        "  csv:     {} (per recording and setting), {} (per task)",
        collected.csv.display(),
        collected.tasks_csv.display()
    );
    if let Some(path) = &collected.crossval_csv {
        outln!("  crossval: {} (per recording, setting and seed, pooled over its folds)", path.display());
    }
    if let Some(path) = &collected.iterations_csv {
        outln!("  iterations: {} (every iteration of the runs with iteration_fidelity)", path.display());
    }
    for f in &collected.figures {
        outln!("  figure:  {}", f.display());
    }
    Ok(())
}

fn remeasure_results(args: RemeasureArgs) -> anyhow::Result<()> {
    let plan = Plan::read(&args.dir)?;
    let finished = plan.tasks.iter().filter(|t| plan.files(t).is_done()).count();
    let bar = super::progress_bar(finished as u64, "tasks");
    let mut measured = 0;
    let done = remeasure(&plan, |task| {
        bar.set_position(measured);
        bar.set_message(task.name.clone());
        measured += 1;
    });
    bar.finish_and_clear();
    let done = done?;
    outln!(
        "measured {} finished tasks of {} again; {} not finished",
        done.remeasured,
        plan.tasks.len(),
        done.unfinished
    );
    if done.changed.is_empty() {
        outln!("  every measure as before");
    } else {
        for (measure, tasks) in &done.changed {
            if tasks.len() == done.remeasured {
                outln!("  {measure} changed in all {} tasks", tasks.len());
            } else {
                outln!("  {measure} changed in {} tasks: {}", tasks.len(), tasks.join(", "));
            }
        }
    }
    outln!("  aggregate with `pedirl sweep collect {}`", args.dir.display());
    Ok(())
}

/// `pedirl run` flags, parsed as on the command line.
#[derive(Debug, Parser)]
#[command(name = "pedirl run")]
struct RunCommand {
    #[command(flatten)]
    run: super::run::RunArgs,
}

fn task(args: TaskArgs) -> anyhow::Result<()> {
    let plan = Plan::read(&args.dir)?;
    let task = plan.task(args.index)?;
    let files = plan.files(task);
    if files.is_done() {
        outln!("task {} ({}) is done; skipping", task.index, task.name);
        return Ok(());
    }
    std::fs::create_dir_all(files.dir()).with_context(|| format!("creating {}", files.dir().display()))?;
    let lock = DirLock::acquire(files.dir())?;
    files.clear_error()?;
    let started = Instant::now();
    let outcome = (|| -> anyhow::Result<TaskResult> {
        if let Some(imported) = run_import(task, &files)? {
            noteln!(
                "task {}: imported {} pedestrians into {} ({} trajectories)",
                task.name,
                imported.pedestrians_read,
                imported.out.display(),
                imported.trajectories
            );
        }
        let config = files.config();
        let run_dir = files.run_dir();
        let resume = files.has_checkpoint();
        let mut argv = vec![
            "run".into(),
            "--config".into(),
            config.into_os_string(),
            "--out".into(),
            run_dir.clone().into_os_string(),
        ];
        if resume {
            argv.push("--resume".into());
        }
        noteln!(
            "task {}: pedirl {}",
            task.name,
            argv.iter().map(|a| a.to_string_lossy()).collect::<Vec<_>>().join(" ")
        );
        let run = RunCommand::try_parse_from(argv)?.run;
        // The task's settings are its plan entry: refuse a config.toml that
        // was edited since.
        if run.study.config()? != task.config {
            bail!("{} differs from the task's settings in tasks.json; plan the sweep again", files.config().display());
        }
        super::run::run(run)?;
        let result = TaskResult::compute(task, &files, started.elapsed().as_secs_f64(), &host())?;
        result.write(&files)?;
        Ok(result)
    })();
    match outcome {
        Ok(result) => {
            drop(lock);
            outln!(
                "task {} done in {:.1} s{}: success {:.0}%, route {:.0}%",
                task.name,
                result.wall_time_s,
                if result.resumed_from > 0 {
                    format!(" (resumed from iteration {})", result.resumed_from)
                } else {
                    String::new()
                },
                100.0 * result.measures.success_irl,
                100.0 * result.measures.route_irl
            );
            Ok(())
        }
        Err(e) => {
            let line = format!("{e:#}");
            let _ = files.write_error(line.lines().next().unwrap_or(&line));
            drop(lock);
            Err(e)
        }
    }
}

/// This machine's name, for the task's result.
fn host() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_string())
        .ok()
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown".to_string())
}

/// `n` and `noun`, plural unless `n` is 1.
fn counted(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}
