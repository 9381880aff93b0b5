//! `traco-sumo fcd-summary`: per-vehicle statistics of an FCD trace as a table, CSV and
//! JSON, plus a trajectory picture and a time-space diagram of one road.
//!
//! A trace cut mid-file (SUMO killed, disk full) is summarised up to its last complete
//! timestep with a warning on stderr and in the JSON; `--strict` makes it an error. Any
//! other bad input (broken XML, a bad attribute, no timestep at all) is an error.

use std::fs::File;
use std::io::{BufReader, BufWriter, Write as _};
use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::Context;
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use traco_sumo::fcd::parse::maybe_gunzip;
use traco_sumo::fcd::plot::{TimeSpaceRecorder, TrailOptions, TrajectoryRecorder};
use traco_sumo::fcd::{FcdError, FcdReader, SummaryBuilder, SummaryOptions, Timestep};
use traco_sumo::scenario::bundled::BundledNet;
use traco_sumo::scenario::Network;

/// Summarise an FCD trace (`sumo --fcd-output`): travel times, distances, speeds, stops,
/// a trajectory picture and a time-space diagram.
#[derive(Debug, Args)]
pub struct FcdSummaryArgs {
    /// The trace (.xml or .xml.gz); `-` reads stdin.
    pub trace: PathBuf,
    /// The network, drawn under the trajectories (a bundled scenario's name or a .net.xml
    /// file); default: the trace header's net-file if it exists, else the bundled scenario
    /// of that name.
    #[arg(long)]
    pub net: Option<PathBuf>,
    /// Output folder for summary.csv, summary.json, trajectories.png, time_space.png;
    /// `-` writes the CSV to stdout and no pictures.
    #[arg(long, default_value = "fcd-summary")]
    pub out: PathBuf,
    /// The edge of the time-space diagram; default: the road with the most records.
    #[arg(long)]
    pub road: Option<String>,
    /// Seconds of each trajectory drawn behind its newest point.
    #[arg(long, default_value_t = 10.0)]
    pub tail: f64,
    /// Draw the trajectories ending at this time; default: each at its last position.
    #[arg(long)]
    pub at: Option<f64>,
    /// Vehicles listed in the printed table (0 = all; the CSV always has all).
    #[arg(long, default_value_t = 20)]
    pub rows: usize,
    /// Picture width in pixels.
    #[arg(long, default_value_t = 1400)]
    pub width: u32,
    /// Speed (m/s) below which a vehicle counts as stopped.
    #[arg(long, default_value_t = 0.1)]
    pub stop_speed: f64,
    /// How long (s) it must stay below `--stop-speed` to count as a stop.
    #[arg(long, default_value_t = 1.0)]
    pub stop_duration: f64,
    /// Points at most in the time-space diagram (more are thinned evenly).
    #[arg(long, default_value_t = 200_000)]
    pub max_points: usize,
    /// Fail on a trace cut short instead of summarising its complete timesteps.
    #[arg(long)]
    pub strict: bool,
}

pub fn run(args: FcdSummaryArgs) -> anyhow::Result<()> {
    let from_stdin = args.trace.as_os_str() == "-";
    let to_stdout = args.out.as_os_str() == "-";
    let options = SummaryOptions {
        stop_speed: args.stop_speed,
        stop_duration: args.stop_duration,
    };
    let mut summary = SummaryBuilder::new(options);
    let mut trails = TrajectoryRecorder::new(TrailOptions {
        tail: args.tail,
        at: args.at,
        ..TrailOptions::default()
    });
    let mut road = args
        .road
        .as_ref()
        .map(|r| TimeSpaceRecorder::new(r.clone(), args.max_points));

    let mut reader = open(&args.trace, from_stdin)?;
    let outcome = stream(&mut reader, "reading", |step| {
        summary.observe(step);
        if !to_stdout {
            trails.observe(step);
            if let Some(r) = road.as_mut() {
                r.observe(step);
            }
        }
    });
    if let Err(err) = outcome {
        if err.is_truncated() && !args.strict && reader.complete_timesteps() > 0 {
            eprintln!("warning: {err}; the summary covers the complete timesteps only");
            summary.set_warning(err.to_string());
        } else {
            return Err(err).context("reading the FCD trace");
        }
    }
    let header = reader.header().clone();
    let summary = summary.finish();

    if to_stdout {
        let stdout = std::io::stdout();
        let mut out = stdout.lock();
        return match summary.write_csv(&mut out).and_then(|_| out.flush()) {
            // `fcd-summary ... --out - | head` is fine.
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
            other => other.context("writing the CSV to stdout"),
        };
    }

    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating the output folder {}", args.out.display()))?;
    print!("{}", summary.table(args.rows));
    let csv = args.out.join("summary.csv");
    write_file(&csv, |w| summary.write_csv(w))?;
    let json = args.out.join("summary.json");
    write_file(&json, |w| summary.write_json(w))?;
    println!("\nwrote {}", csv.display());
    println!("wrote {}", json.display());

    let net = find_net(args.net.as_deref(), header.net_file.as_deref(), &args.trace)?;
    let trajectories = args.out.join("trajectories.png");
    match trails.render_png(net.as_ref(), &trajectories, args.width) {
        Ok(()) => println!(
            "wrote {} ({} vehicles{})",
            trajectories.display(),
            trails.vehicles(),
            if net.is_some() { ", over the net" } else { "" }
        ),
        Err(e) => eprintln!("warning: no trajectory picture: {e}"),
    }

    // Without --road the busiest road is known only after a pass; read the file again
    // (stdin cannot be re-read).
    if road.is_none() {
        match summary.busiest_edge() {
            Some(edge) if !from_stdin => {
                let mut r = TimeSpaceRecorder::new(edge, args.max_points);
                let mut again = open(&args.trace, false)?;
                // A truncation was reported in the first pass already.
                if let Err(e) = stream(&mut again, "time-space pass", |s| r.observe(s)) {
                    if !e.is_truncated() {
                        return Err(e).context("re-reading the FCD trace");
                    }
                }
                road = Some(r);
            }
            Some(_) => eprintln!("note: reading stdin: pass --road EDGE for a time-space diagram"),
            None => eprintln!("note: no vehicle has a lane or edge: no time-space diagram"),
        }
    }
    if let Some(r) = road {
        let png = args.out.join("time_space.png");
        let height = (args.width * 9 / 16).max(300);
        match r.render_png(&png, (args.width, height)) {
            Ok(()) => println!(
                "wrote {} (edge '{}', {} of {} records)",
                png.display(),
                r.edge(),
                r.points(),
                r.observations()
            ),
            Err(e) => eprintln!("warning: no time-space diagram: {e}"),
        }
    }
    Ok(())
}

type Reader = FcdReader<Box<dyn std::io::BufRead>>;

fn open(trace: &Path, from_stdin: bool) -> anyhow::Result<Reader> {
    if from_stdin {
        let input = maybe_gunzip(BufReader::with_capacity(1 << 16, std::io::stdin()))
            .context("reading stdin")?;
        return Ok(FcdReader::from_reader(input, "<stdin>"));
    }
    FcdReader::open(trace).map_err(anyhow::Error::from)
}

/// Reads every timestep into `each`, showing progress on a terminal.
fn stream(
    reader: &mut Reader,
    what: &str,
    mut each: impl FnMut(&Timestep),
) -> Result<(), FcdError> {
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg}: {pos} timesteps ({per_sec}, {elapsed})")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.set_message(what.to_owned());
    bar.enable_steady_tick(Duration::from_millis(200));
    let result = loop {
        match reader.next_timestep() {
            Ok(Some(step)) => {
                each(&step);
                bar.inc(1);
            }
            Ok(None) => break Ok(()),
            Err(e) => break Err(e),
        }
    };
    bar.finish_and_clear();
    result
}

fn write_file(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> anyhow::Result<()> {
    let file = File::create(path).with_context(|| format!("creating {}", path.display()))?;
    let mut w = BufWriter::new(file);
    write(&mut w)
        .and_then(|_| w.flush())
        .with_context(|| format!("writing {}", path.display()))
}

/// `--net` when given (must load), else the header's net-file if it can be found as
/// written or next to the trace (a failure there is only a note).
fn find_net(
    given: Option<&Path>,
    from_header: Option<&str>,
    trace: &Path,
) -> anyhow::Result<Option<Network>> {
    if let Some(given) = given {
        let path = &super::net_arg::net_file(given)?;
        // The error names the network already.
        return Ok(Some(Network::read(path)?));
    }
    let Some(name) = from_header else {
        return Ok(None);
    };
    let written = PathBuf::from(name);
    let dir = trace.parent().unwrap_or(Path::new("."));
    let mut candidates = vec![written.clone(), dir.join(&written)];
    if let Some(file) = written.file_name() {
        candidates.push(dir.join(file));
    }
    for c in candidates {
        if c.is_file() {
            match Network::read(&c) {
                Ok(net) => return Ok(Some(net)),
                Err(e) => {
                    eprintln!(
                        "note: the trace's net-file {} does not load: {e}",
                        c.display()
                    );
                    return Ok(None);
                }
            }
        }
    }
    if let Some(bundled) = BundledNet::named(name) {
        let path = bundled.materialise()?;
        eprintln!(
            "note: the trace's net-file '{name}' was not found; drawing the bundled {}",
            bundled.kind.name()
        );
        // The error names the file.
        return Ok(Some(Network::read(&path)?));
    }
    eprintln!("note: the trace's net-file '{name}' was not found; pass --net to draw lanes");
    Ok(None)
}
