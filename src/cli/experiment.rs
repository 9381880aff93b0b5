//! `traco-sumo experiment`: run a grid of scenarios x algorithms x seeds (locally, or as a
//! SLURM array), follow it, and report it (see `traco_sumo::experiment` and
//! docs/experiments.md).

use std::collections::HashMap;
use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::{Args, Subcommand, ValueEnum};
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};
use traco_sumo::experiment::cell::{die_with_parent, CellLock, CellOutcome, CellRunner, CellState};
use traco_sumo::experiment::grid::Grid;
use traco_sumo::experiment::plan::{why_changed, ExperimentDir, Plan};
use traco_sumo::experiment::report::{self, FigureCheckpoint};
use traco_sumo::experiment::slurm::{self, SlurmOptions};
use traco_sumo::experiment::status::{CellStatus, Snapshot};

/// Run, follow and report a grid of training runs.
#[derive(Debug, Args)]
pub struct ExperimentArgs {
    #[command(subcommand)]
    pub command: ExperimentCommand,
}

#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// Run every cell of a grid here (re-run to continue: finished cells are skipped,
    /// interrupted ones resume).
    Run(RunArgs),
    /// Write report.md and the pictures from the cells' files.
    Report(ReportArgs),
    /// Submit the grid's unfinished cells as a SLURM array job.
    Submit(SubmitArgs),
    /// Show what every cell is doing (local or SLURM).
    Status(StatusArgs),
    /// Run one cell (what `run` and each SLURM task do for a cell).
    Cell(CellArgs),
}

#[derive(Debug, Args)]
pub struct RunArgs {
    /// The grid file (TOML; configs/experiments/ has examples, docs/experiments.md the keys).
    pub grid: PathBuf,
    /// The experiment folder (default: experiments/<grid name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Cells run side by side (each cell's train uses one core and a SUMO process).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum FiguresFrom {
    Last,
    Best,
}

#[derive(Debug, Args)]
pub struct ReportArgs {
    /// The experiment folder.
    pub dir: PathBuf,
    /// Where report.md and the pictures go (default: DIR/report).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Which evaluation the radar, ablation and interval table show.
    #[arg(long, value_enum, default_value_t = FiguresFrom::Last)]
    pub figures: FiguresFrom,
    /// Also put the report into this markdown file (e.g. docs/results.md), between
    /// `<!-- experiment NAME -->` markers, replacing an earlier copy.
    #[arg(long)]
    pub into: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct SubmitArgs {
    /// The grid file.
    pub grid: PathBuf,
    /// Submit to SLURM (the only scheduler so far).
    #[arg(long, required = true)]
    pub slurm: bool,
    /// The experiment folder (default: experiments/<grid name>); on a file system the
    /// compute nodes share.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// sbatch --partition.
    #[arg(long)]
    pub partition: Option<String>,
    /// sbatch --time per cell, e.g. 12:00:00.
    #[arg(long)]
    pub time: Option<String>,
    /// sbatch --cpus-per-task.
    #[arg(long)]
    pub cpus_per_task: Option<u32>,
    /// sbatch --mem, e.g. 4G.
    #[arg(long)]
    pub mem: Option<String>,
    /// sbatch --account.
    #[arg(long)]
    pub account: Option<String>,
    /// sbatch --qos.
    #[arg(long)]
    pub qos: Option<String>,
    /// At most this many cells at once (--array=...%K).
    #[arg(long)]
    pub max_parallel: Option<usize>,
    /// Another sbatch option for the script, e.g. --sbatch-arg=--constraint=avx2 (repeatable).
    #[arg(long = "sbatch-arg", allow_hyphen_values = true)]
    pub sbatch_args: Vec<String>,
    /// The traco-sumo binary the tasks run (default: this one).
    #[arg(long)]
    pub bin: Option<PathBuf>,
    /// Write the script but do not submit it.
    #[arg(long)]
    pub dry_run: bool,
}

#[derive(Debug, Args)]
pub struct StatusArgs {
    /// The experiment folder.
    pub dir: PathBuf,
}

#[derive(Debug, Args)]
#[group(required = true, multiple = false)]
pub struct CellSelect {
    /// The cell's name (`<scenario>-<variant>-s<seed>`).
    #[arg(long)]
    pub id: Option<String>,
    /// The cell's index in plan.json (a SLURM array task id).
    #[arg(long)]
    pub index: Option<usize>,
}

#[derive(Debug, Args)]
pub struct CellArgs {
    /// The experiment folder.
    pub dir: PathBuf,
    #[command(flatten)]
    pub select: CellSelect,
}

pub fn run(args: ExperimentArgs) -> anyhow::Result<()> {
    match args.command {
        ExperimentCommand::Run(a) => run_grid(a),
        ExperimentCommand::Report(a) => report(a),
        ExperimentCommand::Submit(a) => submit(a),
        ExperimentCommand::Status(a) => status(a),
        ExperimentCommand::Cell(a) => cell(a),
    }
}

/// Parses the grid, plans it into its folder and refuses a grid that changed under
/// started cells (before anything is written).
fn plan_grid(grid_path: &Path, out: Option<&Path>) -> anyhow::Result<Plan> {
    let text = std::fs::read_to_string(grid_path)
        .with_context(|| format!("cannot read grid file {}", grid_path.display()))?;
    let origin = grid_path.display().to_string();
    let grid = Grid::from_toml_str(&text, &origin)?;
    let dir = match out {
        Some(o) => o.to_path_buf(),
        None => PathBuf::from("experiments").join(&grid.name),
    };
    let plan = grid.plan(&origin, &dir)?;
    let exp = ExperimentDir::new(&dir);
    let mut changed = Vec::new();
    for c in &plan.cells {
        let state = CellState::load(&exp.state_path(&c.id))?;
        if let Some(was) = &state.identity {
            if !c.is_same_training(was) && c.run_dir.join("config.toml").is_file() {
                changed.push(format!(
                    "  {}:\n    was: {was}\n    now: {}{}",
                    c.id,
                    c.train_identity(),
                    why_changed(was).replace("\n  ", "\n    ")
                ));
            }
        }
    }
    if !changed.is_empty() {
        anyhow::bail!(
            "{} cell(s) of {} were started with another train command or config than {} now \
             gives; nothing was run. Choose another --out for the changed grid, or delete those \
             cells' run folders (runs/<cell>) and state files (state/<cell>.json):\n{}",
            changed.len(),
            dir.display(),
            grid_path.display(),
            changed.join("\n")
        );
    }
    plan.write(&text)?;
    Ok(plan)
}

fn this_binary() -> anyhow::Result<PathBuf> {
    std::env::current_exe().context("cannot find the traco-sumo binary to run the cells with")
}

/// The progress view: cells done / running / left, one line per running cell.
struct View {
    multi: Option<(MultiProgress, ProgressBar, Vec<ProgressBar>)>,
    last_line: Option<Instant>,
    /// (env steps, when) of running cells, for a speed when progress.csv has none.
    seen: HashMap<String, (u64, Instant)>,
}

impl View {
    fn new(total: usize, jobs: usize) -> Self {
        let multi = std::io::stderr().is_terminal().then(|| {
            let multi = MultiProgress::new();
            let main = multi.add(ProgressBar::new(total as u64));
            main.set_style(
                ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {msg}")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            let slots = (0..jobs)
                .map(|_| {
                    let b = multi.add(ProgressBar::new_spinner());
                    b.set_style(ProgressStyle::with_template("  {msg}").expect("valid template"));
                    b
                })
                .collect();
            (multi, main, slots)
        });
        Self {
            multi,
            last_line: None,
            seen: HashMap::new(),
        }
    }

    fn with_speeds(&mut self, snapshot: &mut Snapshot) {
        let now = Instant::now();
        for (id, s) in &mut snapshot.cells {
            if let CellStatus::Running {
                phase,
                env_steps,
                steps_per_second,
                ..
            } = s
            {
                if phase == "train" && steps_per_second.is_none() {
                    if let Some((steps, t)) = self.seen.get(id) {
                        let dt = now.duration_since(*t).as_secs_f64();
                        if dt > 0.5 && *env_steps > *steps {
                            *steps_per_second = Some((*env_steps - steps) as f64 / dt);
                        }
                    }
                }
                self.seen.insert(id.clone(), (*env_steps, now));
            }
        }
    }

    fn show(&mut self, snapshot: &mut Snapshot, force: bool) {
        self.with_speeds(snapshot);
        let summary = snapshot.summary();
        let lines = snapshot.running_lines();
        match &self.multi {
            Some((_, main, slots)) => {
                let (done, ..) = snapshot.counts();
                main.set_position(done as u64);
                main.set_message(summary);
                for (i, slot) in slots.iter().enumerate() {
                    slot.set_message(lines.get(i).cloned().unwrap_or_default());
                }
            }
            None => {
                let due = self
                    .last_line
                    .is_none_or(|t| t.elapsed() >= Duration::from_secs(10));
                if due || force {
                    eprintln!("{summary}");
                    for l in &lines {
                        eprintln!("  {l}");
                    }
                    self.last_line = Some(Instant::now());
                }
            }
        }
    }

    fn println(&self, line: &str) {
        match &self.multi {
            Some((multi, ..)) => {
                let _ = multi.println(line);
            }
            None => eprintln!("{line}"),
        }
    }

    fn finish(&self) {
        if let Some((_, main, slots)) = &self.multi {
            for s in slots {
                s.finish_and_clear();
            }
            main.finish();
        }
    }
}

fn run_grid(args: RunArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.jobs >= 1, "--jobs must be >= 1");
    let plan = plan_grid(&args.grid, args.out.as_deref())?;
    let bin = this_binary()?;
    let exp = ExperimentDir::new(&plan.dir);
    let first = Snapshot::of(&plan);
    let (done, ..) = first.counts();
    eprintln!(
        "experiment {} in {}: {} cells, {done} already done, {} side by side",
        plan.name,
        plan.dir.display(),
        plan.cells.len(),
        args.jobs
    );
    let mut queue: Vec<usize> = first
        .cells
        .iter()
        .enumerate()
        .filter(|(_, (_, s))| !s.is_done())
        .map(|(i, _)| i)
        .collect();
    queue.reverse();
    let mut running: Vec<(usize, Child)> = Vec::new();
    let mut busy_elsewhere = Vec::new();
    let mut failed = Vec::new();
    let mut view = View::new(plan.cells.len(), args.jobs);
    loop {
        while running.len() < args.jobs {
            let Some(i) = queue.pop() else { break };
            let cell = &plan.cells[i];
            if CellLock::is_held(&exp.lock_path(&cell.id)) {
                busy_elsewhere.push(cell.id.clone());
                continue;
            }
            let mut command = Command::new(&bin);
            command
                .args(["experiment", "cell"])
                .arg(&plan.dir)
                .args(["--id", &cell.id])
                .stdin(Stdio::null())
                .stdout(Stdio::null())
                .stderr(Stdio::piped());
            die_with_parent(&mut command);
            let child = command
                .spawn()
                .with_context(|| format!("cannot start the cell process for {}", cell.id))?;
            running.push((i, child));
        }
        if running.is_empty() {
            break;
        }
        std::thread::sleep(Duration::from_millis(500));
        let mut k = 0;
        let mut changed = false;
        while k < running.len() {
            match running[k].1.try_wait() {
                Ok(Some(status)) => {
                    let (i, mut child) = running.swap_remove(k);
                    let id = &plan.cells[i].id;
                    let mut err = String::new();
                    if let Some(mut e) = child.stderr.take() {
                        use std::io::Read as _;
                        let _ = e.read_to_string(&mut err);
                    }
                    if status.success() {
                        view.println(&format!("cell {id}: done"));
                    } else {
                        let msg = err.trim().trim_start_matches("error: ").to_string();
                        view.println(&format!("cell {id}: FAILED: {msg}"));
                        failed.push((id.clone(), msg));
                    }
                    changed = true;
                }
                Ok(None) => k += 1,
                Err(e) => return Err(e).context("waiting for a cell process"),
            }
        }
        let mut snapshot = Snapshot::of(&plan);
        view.show(&mut snapshot, changed);
    }
    view.finish();
    let snapshot = Snapshot::of(&plan);
    eprintln!("{}", snapshot.summary());
    if !busy_elsewhere.is_empty() {
        eprintln!(
            "{} cell(s) were being run by another process and were left to it: {}",
            busy_elsewhere.len(),
            busy_elsewhere.join(", ")
        );
    }
    println!(
        "experiment {}: {} of {} cells done; report: traco-sumo experiment report {}",
        plan.name,
        snapshot.counts().0,
        plan.cells.len(),
        plan.dir.display()
    );
    if !failed.is_empty() {
        anyhow::bail!(
            "{} cell(s) failed (their logs are in {}/logs; rerun to retry them):\n{}",
            failed.len(),
            plan.dir.display(),
            failed
                .iter()
                .map(|(id, m)| format!("  {id}: {m}"))
                .collect::<Vec<_>>()
                .join("\n")
        );
    }
    Ok(())
}

fn cell(args: CellArgs) -> anyhow::Result<()> {
    let plan = Plan::load(&args.dir)?;
    let cell = match (&args.select.id, args.select.index) {
        (Some(id), _) => plan.cell(id)?,
        (None, Some(i)) => plan.cells.get(i).ok_or_else(|| {
            anyhow::anyhow!(
                "experiment {} has {} cells (indices 0-{}); there is no index {i}",
                args.dir.display(),
                plan.cells.len(),
                plan.cells.len().saturating_sub(1)
            )
        })?,
        (None, None) => unreachable!("clap requires --id or --index"),
    };
    let bin = this_binary()?;
    match CellRunner::run(&args.dir, cell, &bin)? {
        CellOutcome::AlreadyDone => println!("cell {}: already done", cell.id),
        CellOutcome::Finished => println!("cell {}: done", cell.id),
    }
    Ok(())
}

fn status(args: StatusArgs) -> anyhow::Result<()> {
    let plan = Plan::load(&args.dir)?;
    let snapshot = Snapshot::of(&plan);
    println!("experiment {} in {}", plan.name, plan.dir.display());
    println!("{}", snapshot.summary());
    for l in snapshot.running_lines() {
        println!("  running  {l}");
    }
    for (id, s) in &snapshot.cells {
        match s {
            CellStatus::Failed { error } => println!("  failed   {id}: {error}"),
            CellStatus::Interrupted { phase } => {
                println!("  stopped  {id} (during {phase}; the next run resumes it)")
            }
            _ => {}
        }
    }
    Ok(())
}

fn report(args: ReportArgs) -> anyhow::Result<()> {
    let plan = Plan::load(&args.dir)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| ExperimentDir::new(&args.dir).report_dir());
    let figures = match args.figures {
        FiguresFrom::Last => FigureCheckpoint::Last,
        FiguresFrom::Best => FigureCheckpoint::Best,
    };
    let path = report::write_report(&plan, &out, figures)?;
    println!("wrote {}", path.display());
    if let Some(into) = &args.into {
        let parent = into
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let prefix = format!("{}/", report::relative_path(&out, parent).display());
        let body = report::render(&plan, &out, figures, &prefix)?;
        // One level down: the report's headings under the file's own.
        let body = body
            .lines()
            .map(|l| {
                if l.starts_with('#') {
                    format!("#{l}")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
            + "\n";
        report::splice_into(into, &plan.name, &body)?;
        println!("wrote the report into {}", into.display());
    }
    Ok(())
}

fn submit(args: SubmitArgs) -> anyhow::Result<()> {
    let plan = plan_grid(&args.grid, args.out.as_deref())?;
    let snapshot = Snapshot::of(&plan);
    let indices: Vec<usize> = snapshot
        .cells
        .iter()
        .enumerate()
        .filter(|(_, (_, s))| !s.is_done() && !s.is_running())
        .map(|(i, _)| i)
        .collect();
    if indices.is_empty() {
        println!(
            "experiment {}: no cell left to submit ({})",
            plan.name,
            snapshot.summary()
        );
        return Ok(());
    }
    let bin = match &args.bin {
        Some(b) => b.clone(),
        None => this_binary()?,
    };
    let workdir = std::env::current_dir().context("cannot read the current folder")?;
    let options = SlurmOptions {
        partition: args.partition.clone(),
        time: args.time.clone(),
        cpus_per_task: args.cpus_per_task,
        mem: args.mem.clone(),
        account: args.account.clone(),
        qos: args.qos.clone(),
        max_parallel: args.max_parallel,
        extra: args.sbatch_args.clone(),
    };
    let text = slurm::script(&plan, &indices, &bin, &workdir, &options);
    let script = slurm::write_script(&plan, &text)?;
    println!("wrote {} ({} array tasks)", script.display(), indices.len());
    if args.dry_run {
        return Ok(());
    }
    let id = slurm::submit(&plan, &script)?;
    println!(
        "submitted job {id}: {} cells of experiment {}",
        indices.len(),
        plan.name
    );
    println!(
        "follow it: traco-sumo experiment status {0}   report: traco-sumo experiment report {0}",
        plan.dir.display()
    );
    Ok(())
}
