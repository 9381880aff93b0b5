//! `export-fcd` and `replay` on a freshly trained tiny run (real SUMO, real sumo-gui under
//! a private Xvfb): the trace is read alike by SUMO's `sumolib` and our reader, every
//! vehicle in it has an outcome row, `traceExporter.py` and `fcd-summary` take it, `--out -`
//! streams the same trace; the replay records non-blank screenshots with the cars in their
//! colours.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use traco_sumo::gui::{VirtualDisplay, XvfbOptions};

use traco_sumo::fcd::FcdReader;

const BIN: &str = env!("CARGO_BIN_EXE_traco-sumo");
const TOOLS: &str = "/usr/share/sumo/tools";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("binary runs")
}

fn ok(args: &[&str]) -> Output {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// One tiny TraCo run on the intersection (6 agents, 40-step episodes), trained once
/// for all tests of this file.
fn trained_run() -> &'static Path {
    static RUN: OnceLock<tempfile::TempDir> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let net = root().join("sumo_nets/intersection.net.xml");
        let cfg = dir.path().join("config.toml");
        std::fs::write(
            &cfg,
            format!(
                r#"
[run]
steps = 60
checkpoint_every = 1
plot_every = 1

[env]
net = "{}"
agents = 6
horizon = 40
end_at_horizon = true

[learn]
algorithm = "traco"
seed = 5

[learn.ppo]
train_batch = 96
batch_unit = "agent-steps"
minibatch = 48
epochs = 2

[learn.network]
hidden = [16, 16]
"#,
                net.display()
            ),
        )
        .unwrap();
        let out = dir.path().join("run");
        ok(&[
            "train",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        dir
    })
    .path()
    .join("run")
    .leak()
}

/// (timesteps, vehicle ids, records) with our reader.
fn our_counts(trace: &Path) -> (u64, BTreeSet<String>, u64) {
    let mut reader = FcdReader::open(trace).unwrap();
    let (mut steps, mut records, mut ids) = (0, 0, BTreeSet::new());
    let mut last = f64::NEG_INFINITY;
    while let Some(ts) = reader.next_timestep().unwrap() {
        assert!(
            ts.time > last,
            "times must increase: {} after {last}",
            ts.time
        );
        last = ts.time;
        steps += 1;
        for v in ts.vehicles() {
            records += 1;
            ids.insert(v.id.clone());
        }
    }
    (steps, ids, records)
}

fn python(script: &str, args: &[&str]) -> String {
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .args(args)
        .env("PYTHONPATH", TOOLS)
        .env("SUMO_HOME", "/usr/share/sumo")
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "python failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Outcome CSV rows keyed by vehicle id.
fn outcome_rows(path: &Path) -> BTreeMap<String, BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
        [
            "vehicle_id",
            "agent_id",
            "episode",
            "seed",
            "outcome",
            "spawn_step",
            "end_step",
            "first_time",
            "last_time"
        ]
    );
    lines
        .map(|l| {
            let row: BTreeMap<String, String> = header
                .iter()
                .map(|h| h.to_string())
                .zip(l.split(',').map(str::to_string))
                .collect();
            (row["vehicle_id"].clone(), row)
        })
        .collect()
}

#[test]
fn export_fcd_is_read_by_sumolib_converted_by_trace_exporter_and_summarised() {
    let run_dir = trained_run();
    let tmp = tempfile::tempdir().unwrap();
    let trace = tmp.path().join("trace.fcd.xml");
    let out = ok(&[
        "export-fcd",
        "--run",
        run_dir.to_str().unwrap(),
        "--out",
        trace.to_str().unwrap(),
        "--episodes",
        "2",
        "--seed",
        "11",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("steps/s"), "{stderr}");
    let (steps, ids, records) = our_counts(&trace);
    assert!(
        steps >= 2 && records > 0,
        "{steps} steps, {records} records"
    );
    // Both episodes are in the one trace, with ids made unique per episode.
    assert!(ids.iter().any(|i| i.starts_with("e0_")), "{ids:?}");
    assert!(ids.iter().any(|i| i.starts_with("e1_")), "{ids:?}");

    // SUMO's own reader sees the same timesteps, vehicles and records.
    let sumolib = python(
        "import sys, sumolib\n\
         steps = 0; ids = set(); recs = 0\n\
         for ts in sumolib.xml.parse(sys.argv[1], 'timestep'):\n\
         \x20   steps += 1\n\
         \x20   for v in (ts.vehicle or []):\n\
         \x20       ids.add(v.id); recs += 1\n\
         print(steps, len(ids), recs)\n",
        &[trace.to_str().unwrap()],
    );
    assert_eq!(
        sumolib.trim(),
        format!("{steps} {} {records}", ids.len()),
        "sumolib vs ours"
    );

    // Every vehicle of the trace has an outcome row with a real outcome and its times.
    let rows = outcome_rows(&tmp.path().join("trace.outcomes.csv"));
    let outcomes = [
        "success",
        "crash",
        "out_of_road",
        "toll_violation",
        "horizon",
        "simulator_lost",
    ];
    for id in &ids {
        let row = rows
            .get(id)
            .unwrap_or_else(|| panic!("no outcome row for {id}"));
        assert!(outcomes.contains(&row["outcome"].as_str()), "{row:?}");
        assert!(!row["first_time"].is_empty(), "{row:?}");
        let spawn: u64 = row["spawn_step"].parse().unwrap();
        let end: u64 = row["end_step"].parse().unwrap();
        assert!(end > spawn || (end == spawn && spawn == 0), "{row:?}");
        assert_eq!(row["episode"], &id[1..2], "{row:?}");
    }
    // ... and the episodes' seeds are the export's: 11 and 12.
    let seeds: BTreeSet<&str> = rows.values().map(|r| r["seed"].as_str()).collect();
    assert_eq!(seeds, BTreeSet::from(["11", "12"]));

    // traceExporter.py converts it.
    let gpsdat = tmp.path().join("t.gpsdat");
    let kml = tmp.path().join("t.kml");
    let conv = Command::new("python3")
        .arg(Path::new(TOOLS).join("traceExporter.py"))
        .arg("--fcd-input")
        .arg(&trace)
        .arg("--net-input")
        .arg(root().join("sumo_nets/intersection.net.xml"))
        .arg("--gpsdat-output")
        .arg(&gpsdat)
        .arg("--kml-output")
        .arg(&kml)
        .env("PYTHONPATH", TOOLS)
        .env("SUMO_HOME", "/usr/share/sumo")
        .output()
        .unwrap();
    assert!(
        conv.status.success(),
        "traceExporter failed:\n{}",
        String::from_utf8_lossy(&conv.stderr)
    );
    let gps = std::fs::read_to_string(&gpsdat).unwrap();
    assert_eq!(
        gps.lines().count() as u64,
        records,
        "one gpsdat line per record"
    );
    assert!(std::fs::read_to_string(&kml).unwrap().contains("<kml"));

    // fcd-summary takes it: one CSV row per vehicle.
    let sum_dir = tmp.path().join("summary");
    ok(&[
        "fcd-summary",
        trace.to_str().unwrap(),
        "--out",
        sum_dir.to_str().unwrap(),
    ]);
    let csv = std::fs::read_to_string(sum_dir.join("summary.csv")).unwrap();
    assert_eq!(csv.lines().count() - 1, ids.len(), "{csv}");
    assert!(sum_dir.join("trajectories.png").is_file());
}

#[test]
fn export_fcd_to_stdout_streams_the_same_trace() {
    let run_dir = trained_run();
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("a.fcd.xml");
    ok(&[
        "export-fcd",
        "--run",
        run_dir.to_str().unwrap(),
        "--out",
        file.to_str().unwrap(),
        "--seed",
        "21",
    ]);
    let outcomes = tmp.path().join("b.json");
    let out = ok(&[
        "export-fcd",
        "--run",
        run_dir.to_str().unwrap(),
        "--out",
        "-",
        "--seed",
        "21",
        "--outcomes",
        outcomes.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(
        stdout.starts_with("<?xml"),
        "{}",
        &stdout[..stdout.len().min(200)]
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("<?xml"));
    // Same policy, same seed: the same trace (SUMO's header comment names other files).
    let body = |t: &str| t[t.find("<fcd-export").unwrap()..].to_string();
    let from_file = std::fs::read_to_string(&file).unwrap();
    assert_eq!(body(&stdout), body(&from_file));
    assert!(from_file.contains("<vehicle id=\"e0_"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&outcomes).unwrap()).unwrap();
    assert!(!json.as_array().unwrap().is_empty());
    assert_eq!(json[0]["episode"], 0);
}

#[test]
fn export_fcd_errors_are_clear() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run(&[
        "export-fcd",
        "--run",
        tmp.path().join("nope").to_str().unwrap(),
        "--out",
        "x.xml",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("nope"), "{err}");
    let out = run(&[
        "export-fcd",
        "--run",
        trained_run().to_str().unwrap(),
        "--out",
        tmp.path().join("t.xml").to_str().unwrap(),
        "--episodes",
        "0",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--episodes"));
}

/// Pixels of `png` within 30 per channel of `rgb`.
fn pixels_near(img: &image::RgbaImage, rgb: [u8; 3]) -> usize {
    img.pixels()
        .filter(|p| (0..3).all(|c| (p[c] as i32 - rgb[c] as i32).abs() <= 30))
        .count()
}

#[test]
fn replay_in_sumo_gui_records_coloured_screenshots() {
    let run_dir = trained_run();
    let display = VirtualDisplay::start_with(&XvfbOptions {
        screen: "1280x1024x24".into(),
        ..XvfbOptions::default()
    })
    .expect("Xvfb starts");
    let tmp = tempfile::tempdir().unwrap();
    let frames = tmp.path().join("frames");
    let out = Command::new(BIN)
        .args(["replay", "--run", run_dir.to_str().unwrap()])
        .args([
            "--delay",
            "0",
            "--window-size",
            "900x700",
            "--track",
            "agent0",
        ])
        .arg("--record")
        .arg(&frames)
        .env("DISPLAY", display.name())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "replay failed:\n{stderr}");
    assert!(stderr.contains("steps/s"), "{stderr}");
    assert!(stderr.contains("ffmpeg"), "{stderr}");
    let mut pngs: Vec<PathBuf> = std::fs::read_dir(&frames)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    pngs.sort();
    assert!(pngs.len() >= 5, "{} screenshots", pngs.len());
    assert!(frames.join("frame-000000.png").is_file());
    let mut blue = 0;
    let mut poor = Vec::new();
    for p in &pngs {
        let img = image::open(p).unwrap().to_rgba8();
        // Every frame has the window's size, the first included (it was 1x1 in about one
        // run in ten while the screenshots took the view's size before sumo-gui's first
        // layout).
        assert_eq!(
            (img.width(), img.height()),
            (900, 700),
            "{} of {} frames",
            p.display(),
            pngs.len()
        );
        let colours: BTreeSet<[u8; 3]> = img.pixels().map(|p| [p[0], p[1], p[2]]).collect();
        // sumo-gui draws flat colours (no anti-aliasing under Xvfb): background, road and
        // markings, car bodies, windows, lights (4 to 7 here); a blank frame has 1, the
        // net without cars 2.
        if colours.len() < 4 {
            poor.push((p.file_name().unwrap().to_owned(), colours));
        }
        blue += pixels_near(&img, [40, 90, 230]);
    }
    assert!(poor.is_empty(), "frames with few colours: {poor:?}");
    // The cars move: the scene changes between the second and the last frame.
    let second = image::open(&pngs[1]).unwrap().to_rgba8();
    let last = image::open(pngs.last().unwrap()).unwrap().to_rgba8();
    assert_ne!(second.as_raw(), last.as_raw(), "the frames do not change");
    // The live cars are drawn in the replay's blue (set in the step's own message).
    assert!(blue > 0, "no live-blue pixels in {} frames", pngs.len());
}

#[test]
fn replay_coloured_by_traco_orders_draws_no_outcome_blue() {
    let run_dir = trained_run();
    let display = VirtualDisplay::start_with(&XvfbOptions {
        screen: "1280x1024x24".into(),
        ..XvfbOptions::default()
    })
    .expect("Xvfb starts");
    let tmp = tempfile::tempdir().unwrap();
    let frames = tmp.path().join("frames");
    let out = Command::new(BIN)
        .args(["replay", "--run", run_dir.to_str().unwrap()])
        .args(["--delay", "0", "--window-size", "900x700"])
        .args(["--color-by", "order", "--seed", "7"])
        .arg("--record")
        .arg(&frames)
        .env("DISPLAY", display.name())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "replay failed:\n{stderr}");
    // A TraCo run has orders: no fallback note.
    assert!(!stderr.contains("colouring by outcome instead"), "{stderr}");
    let mut blue = 0;
    let mut frames_seen = 0;
    // What an outcome-coloured replay draws (background, road, markings, scale, lights,
    // blue bodies with their lighter windows): the order colours must add others.
    let palette: BTreeSet<[u8; 3]> = [
        [0, 0, 0],
        [255, 255, 255],
        [51, 51, 51],
        [255, 51, 0],
        [255, 204, 0],
        [40, 90, 230],
        [104, 154, 255],
    ]
    .into();
    let mut others = BTreeSet::new();
    for e in std::fs::read_dir(&frames).unwrap() {
        let img = image::open(e.unwrap().path()).unwrap().to_rgba8();
        blue += pixels_near(&img, [40, 90, 230]);
        others.extend(
            img.pixels()
                .map(|p| [p[0], p[1], p[2]])
                .filter(|c| !palette.contains(c)),
        );
        frames_seen += 1;
    }
    assert!(frames_seen >= 5);
    // SUMO's default yellow would mean the colours never arrived.
    assert!(!others.contains(&[255, 255, 0]), "default-yellow cars");
    assert!(!others.is_empty(), "no order colours drawn");
    // Live cars carry their order's colour, not the live blue of outcome colouring.
    assert_eq!(blue, 0, "outcome-blue pixels with --color-by order");
}

#[test]
fn replay_without_a_display_says_what_to_do() {
    let out = Command::new(BIN)
        .args(["replay", "--run", trained_run().to_str().unwrap()])
        .env_remove("DISPLAY")
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("xvfb-run"));
}

/// `replay` and `export-fcd` roll out the episodes `eval` measures by default: the
/// reference's end, though the run trained with `end_at_horizon = true`.
#[test]
fn rollouts_use_the_reference_end_whatever_the_run_trained_with() {
    let run = trained_run();
    let config = std::fs::read_to_string(run.join("config.toml")).unwrap();
    assert!(config.contains("end_at_horizon = true"), "{config}");
    let spec = traco_sumo::replay::RolloutSpec {
        run: run.to_path_buf(),
        checkpoint: None,
        seed: 11,
        agents: None,
        episodes: 1,
    };
    let (_, _, _, env_config) = spec.resolve().unwrap();
    assert!(!env_config.end_at_horizon);
    assert_eq!(env_config.horizon, Some(40));
}
