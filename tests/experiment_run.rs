//! `experiment run`, `status` and `report` end to end on real SUMO with tiny budgets: every
//! cell is an ordinary run folder made by the logged train and eval commands; a rerun
//! does nothing; a killed run resumes without losing or repeating an iteration; a cell
//! another process holds is left alone; a grid changed under started cells is refused;
//! the report is the same bytes twice.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant, SystemTime};

use traco_sumo::experiment::cell::CellLock;
use traco_sumo::experiment::grid::Grid;
use traco_sumo::experiment::plan::CellKind;

const BIN: &str = env!("CARGO_BIN_EXE_traco-sumo");

fn net() -> String {
    format!(
        "{}/sumo_nets/intersection.net.xml",
        env!("CARGO_MANIFEST_DIR")
    )
}

/// A grid of tiny cells on the intersection: 4 agents, 30-step episodes, 48 agent-step
/// batches, a checkpoint per iteration.
fn tiny_grid(name: &str, steps: u64, seeds: &str, algorithms: &str, extra: &str) -> String {
    format!(
        r#"
name = "{name}"
steps = {steps}
seeds = {seeds}
algorithms = {algorithms}
{extra}

[eval]
episodes = 1

[overrides.run]
checkpoint_every = 1
plot_every = 100

[overrides.env]
agents = 4
horizon = 30
end_at_horizon = true

[overrides.learn.ppo]
train_batch = 48
batch_unit = "agent-steps"
minibatch = 24
epochs = 1

[overrides.learn.network]
hidden = [8, 8]

[overrides.learn.traco]
order_dim = 4
heads = 2
attention_dim = 8

[[scenario]]
net = "{}"
"#,
        net()
    )
}

fn run(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("binary runs")
}

fn ok(args: &[&str]) -> (String, String) {
    let out = run(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{args:?} failed:\n{stderr}");
    (String::from_utf8_lossy(&out.stdout).into_owned(), stderr)
}

fn files_under(dir: &Path) -> BTreeMap<PathBuf, (Vec<u8>, SystemTime)> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let meta = std::fs::metadata(&p).unwrap();
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    (std::fs::read(&p).unwrap(), meta.modified().unwrap()),
                );
            }
        }
    }
    out
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap_or_else(|e| panic!("{path:?}: {e}")))
        .unwrap()
}

/// (iteration, whole line) of a progress.csv.
fn progress_lines(run: &Path) -> Vec<(u64, String)> {
    std::fs::read_to_string(run.join("progress.csv"))
        .unwrap_or_default()
        .lines()
        .skip(1)
        .filter_map(|l| Some((l.split(',').next()?.parse().ok()?, l.to_string())))
        .collect()
}

#[test]
fn a_grid_runs_its_cells_skips_them_when_done_and_reports_the_same_bytes_twice() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = tmp.path().join("grid.toml");
    let extra = r#"baselines = ["random", "cruise:4"]

[generalisation]
agents = [2, 4]
episodes = 1
algorithms = ["ippo"]
"#;
    std::fs::write(
        &grid,
        tiny_grid("tiny", 40, "[0, 1]", r#"["ippo", "traco"]"#, extra),
    )
    .unwrap();
    let exp = tmp.path().join("exp");
    let (g, e) = (grid.to_str().unwrap(), exp.to_str().unwrap());

    let (stdout, stderr) = ok(&["experiment", "run", g, "--out", e, "--jobs", "2"]);
    assert!(stdout.contains("6 of 6 cells done"), "{stdout}\n{stderr}");
    assert!(
        stderr.contains("cells: 6 done, 0 running, 0 left"),
        "{stderr}"
    );

    let plan = Grid::from_file(&grid).unwrap().plan(g, &exp).unwrap();
    for cell in &plan.cells {
        let run = exp.join("runs").join(&cell.id);
        let log =
            std::fs::read_to_string(exp.join("logs").join(format!("{}.log", cell.id))).unwrap();
        if cell.is_baseline() {
            // A run folder holding only the config, evaluated with the baseline.
            assert!(run.join("config.toml").is_file());
            assert!(!run.join("progress.csv").exists());
            let name = if cell.variant == "random" {
                "random"
            } else {
                "cruise:4"
            };
            let j = json(&run.join(format!("eval-{}-s1000000.json", cell.variant)));
            assert_eq!(j["checkpoint"], serde_json::Value::Null);
            assert_eq!(j["episodes"], 1);
            let eval = format!(
                "$ traco-sumo eval --run {} --episodes 1 --seed 1000000 --baseline {name}",
                run.display()
            );
            assert!(log.contains(&eval), "no `{eval}` in\n{log}");
            continue;
        }
        // An ordinary run folder, made by the command the log shows.
        let train = format!("$ traco-sumo {}", cell.train_command().unwrap().join(" "));
        assert!(log.contains(&train), "{}: no `{train}` in\n{log}", cell.id);
        assert!(train.contains(" --config ") && train.contains(&format!("--seed {}", cell.seed)));
        for f in [
            "config.toml",
            "progress.csv",
            "learning_curve.png",
            "checkpoints/last.ckpt",
        ] {
            assert!(run.join(f).is_file(), "{}: {f}", cell.id);
        }
        let steps: u64 = progress_lines(&run)
            .last()
            .unwrap()
            .1
            .split(',')
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        assert!(steps >= 40, "{}: {steps} env steps", cell.id);
        let j = json(&run.join("eval-last-s1000000.json"));
        assert_eq!(j["episodes"], 1);
        assert_eq!(j["results"][0]["algorithm"], cell.variant.as_str());
        let gen = run.join("eval-last-s2000000.json");
        if cell.variant == "ippo" {
            let agents: Vec<u64> = json(&gen)["results"]
                .as_array()
                .unwrap()
                .iter()
                .map(|r| r["agents"].as_u64().unwrap())
                .collect();
            assert_eq!(agents, [2, 4]);
            assert!(log.contains("--agents 2,4"), "{log}");
        } else {
            assert!(!gen.exists());
        }
    }

    // A rerun finds every cell done: no command runs, no file changes.
    let before = files_under(&exp.join("runs"));
    let logs_before = files_under(&exp.join("logs"));
    let rerun_changes_nothing = |why: &str| {
        let (stdout, stderr) = ok(&["experiment", "run", g, "--out", e, "--jobs", "2"]);
        assert!(stderr.contains("6 already done"), "{why}: {stderr}");
        assert!(stdout.contains("6 of 6 cells done"), "{why}: {stdout}");
        assert_eq!(
            files_under(&exp.join("runs")),
            before,
            "{why}: a run folder changed"
        );
        assert_eq!(
            files_under(&exp.join("logs")),
            logs_before,
            "{why}: a command ran"
        );
    };
    rerun_changes_nothing("a rerun");

    // A folder started before cell configs named their algorithm: its state holds the
    // identity of then (the config text with the base's `algorithm = "traco"`, the cell's
    // `--algo ippo` deciding). The same training: still done, nothing runs again.
    let ippo = plan.cell("intersection-ippo-s1").unwrap();
    let mut then = ippo.clone();
    if let CellKind::Train {
        config_text: Some(text),
        config_hash_with_base_algorithm,
        ..
    } = &mut then.kind
    {
        assert!(text.contains("algorithm = \"ippo\""), "{text}");
        *text = text.replace("algorithm = \"ippo\"", "algorithm = \"traco\"");
        *config_hash_with_base_algorithm = None;
    } else {
        panic!("{:?}", ippo.kind);
    }
    let identity_then = then.train_identity();
    assert_ne!(identity_then, ippo.train_identity());
    let state_path = exp.join("state/intersection-ippo-s1.json");
    let mut state = json(&state_path);
    state["identity"] = serde_json::Value::String(identity_then.clone());
    std::fs::write(&state_path, state.to_string()).unwrap();
    rerun_changes_nothing("the identity of then");
    // ... and a genuinely different training under that name is still refused.
    state["identity"] = serde_json::Value::String(identity_then.replace("--seed 1", "--seed 7"));
    std::fs::write(&state_path, state.to_string()).unwrap();
    let out = run(&["experiment", "run", g, "--out", e]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("intersection-ippo-s1"),
        "{err}"
    );
    state["identity"] = serde_json::Value::String(ippo.train_identity());
    std::fs::write(&state_path, state.to_string()).unwrap();

    // Another spelling of the folder (or another working folder) finds the same cells.
    let other = format!("{e}/../exp");
    let (status, _) = ok(&["experiment", "status", &other]);
    assert!(
        status.contains("cells: 6 done, 0 running, 0 left of 6"),
        "{status}"
    );
    let (again, _) = ok(&["experiment", "cell", &other, "--id", "intersection-ippo-s1"]);
    assert!(again.contains("already done"), "{again}");
    let (status, _) = ok(&["experiment", "status", e]);
    assert!(
        status.contains("cells: 6 done, 0 running, 0 left of 6"),
        "{status}"
    );

    // The report, twice: the same bytes.
    let (r1, r2) = (tmp.path().join("r1"), tmp.path().join("r2"));
    ok(&["experiment", "report", e, "--out", r1.to_str().unwrap()]);
    ok(&["experiment", "report", e, "--out", r2.to_str().unwrap()]);
    let (f1, f2) = (files_under(&r1), files_under(&r2));
    let names: Vec<String> = f1.keys().map(|p| p.display().to_string()).collect();
    assert_eq!(
        names,
        [
            "generalisation-intersection.png",
            "learning-intersection.png",
            "radar.png",
            "report.md"
        ]
    );
    for (name, (bytes, _)) in &f1 {
        assert_eq!(&f2[name].0, bytes, "{name:?} differs between two reports");
    }
    let md = String::from_utf8(f1[Path::new("report.md")].0.clone()).unwrap();
    // IPPO's last-checkpoint success: the mean over the two seeds' eval files.
    let succ: Vec<f64> = [0, 1]
        .iter()
        .map(|s| {
            json(&exp.join(format!(
                "runs/intersection-ippo-s{s}/eval-last-s1000000.json"
            )))["results"][0]["success_rate"]["mean"]
                .as_f64()
                .unwrap()
        })
        .collect();
    let mean = (succ[0] + succ[1]) / 2.0;
    let std = ((succ[0] - mean).powi(2) + (succ[1] - mean).powi(2)).sqrt();
    let row = format!("| ippo | 2/2 | last | {mean:.3} ± {std:.3} |");
    assert!(md.contains(&row), "no `{row}` in\n{md}");
    assert!(md.contains("| random | 1/1 | - |"), "{md}");
    assert!(
        md.contains("| cruise:4 | 1/1 | - |") && md.contains("0.12-0.17 (cruise 3-8 m/s"),
        "{md}"
    );
    assert!(
        md.contains("0.719, MetaDrive training max [1]"),
        "IPPO's reference:\n{md}"
    );
    assert!(md.contains("0.73 ± 0.05"), "TraCo's reference:\n{md}");
    assert!(md.contains("best (s0: "), "{md}");
    assert!(md.contains("## Generalisation over agent counts"), "{md}");
    assert!(!md.contains("## Incomplete cells"), "{md}");

    // The report into a results file, between markers, with links that resolve from it.
    let results = tmp.path().join("docs/results.md");
    std::fs::create_dir_all(results.parent().unwrap()).unwrap();
    std::fs::write(&results, "# Results\n").unwrap();
    ok(&[
        "experiment",
        "report",
        e,
        "--into",
        results.to_str().unwrap(),
    ]);
    let text = std::fs::read_to_string(&results).unwrap();
    assert!(
        text.starts_with("# Results\n\n<!-- experiment tiny -->\n## Experiment `tiny`"),
        "{text}"
    );
    assert!(text.contains("](../exp/report/radar.png)"), "{text}");

    // The grid changed under its started cells: refused, nothing touched.
    let changed = std::fs::read_to_string(&grid)
        .unwrap()
        .replace("epochs = 1", "epochs = 2");
    std::fs::write(&grid, changed).unwrap();
    let out = run(&["experiment", "run", g, "--out", e]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("were started with another train command or config")
            && err.contains("intersection-ippo-s0"),
        "{err}"
    );
    assert_eq!(files_under(&exp.join("runs")), before);
}

#[test]
fn a_killed_run_resumes_without_losing_or_repeating_an_iteration() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = tmp.path().join("grid.toml");
    std::fs::write(&grid, tiny_grid("kill", 300, "[0]", r#"["ippo"]"#, "")).unwrap();
    let exp = tmp.path().join("exp");
    let (g, e) = (grid.to_str().unwrap(), exp.to_str().unwrap());
    let run_dir = exp.join("runs/intersection-ippo-s0");
    let lock = exp.join("state/intersection-ippo-s0.lock");

    let mut runner = Command::new(BIN)
        .args(["experiment", "run", g, "--out", e])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while progress_lines(&run_dir).len() < 3 {
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "training never started"
        );
        assert!(
            runner.try_wait().unwrap().is_none(),
            "the run ended before the kill"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    runner.kill().unwrap(); // SIGKILL: no clean-up of its own
    runner.wait().unwrap();

    // The cell process and its train die with the runner: the lock is free, training stops.
    let start = Instant::now();
    while CellLock::is_held(&lock) {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "the cell outlived its runner"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    std::thread::sleep(Duration::from_millis(500));
    let killed = progress_lines(&run_dir);
    std::thread::sleep(Duration::from_secs(1));
    assert_eq!(
        progress_lines(&run_dir),
        killed,
        "training went on after the kill"
    );
    assert!(killed.len() >= 3);

    let (stdout, _) = ok(&["experiment", "run", g, "--out", e]);
    assert!(stdout.contains("1 of 1 cells done"), "{stdout}");
    let log = std::fs::read_to_string(exp.join("logs/intersection-ippo-s0.log")).unwrap();
    assert!(
        log.contains(&format!(
            "$ traco-sumo train --resume {} --steps 300",
            run_dir.display()
        )),
        "{log}"
    );
    let done = progress_lines(&run_dir);
    // Every iteration exactly once, in order; the rows before the kill kept as they were
    // (all but possibly the last, written after the last checkpoint and trained again).
    let its: Vec<u64> = done.iter().map(|r| r.0).collect();
    assert_eq!(its, (1..=done.len() as u64).collect::<Vec<_>>(), "{its:?}");
    assert!(done.len() > killed.len());
    let kept = killed.len() - 1;
    assert_eq!(
        &done[..kept],
        &killed[..kept],
        "rows trained before the kill were lost"
    );
    let steps: u64 = done
        .last()
        .unwrap()
        .1
        .split(',')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    assert!(steps >= 300);
    assert!(run_dir.join("eval-last-s1000000.json").is_file());
}

#[test]
fn cells_held_by_another_process_are_left_alone_and_untrained_folders_start_afresh() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = tmp.path().join("grid.toml");
    std::fs::write(&grid, tiny_grid("lock", 40, "[0]", r#"["ippo"]"#, "")).unwrap();
    let exp = tmp.path().join("exp");
    let (g, e) = (grid.to_str().unwrap(), exp.to_str().unwrap());
    let id = "intersection-ippo-s0";

    // Plan the experiment without running anything: a status call after a run that finds
    // the one cell locked.
    let text = std::fs::read_to_string(&grid).unwrap();
    let plan = Grid::from_toml_str(&text, g)
        .unwrap()
        .plan(g, &exp)
        .unwrap();
    plan.write(&text).unwrap();
    let lock = CellLock::try_acquire(&exp.join(format!("state/{id}.lock")))
        .unwrap()
        .expect("free");
    let out = run(&["experiment", "cell", e, "--id", id]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("being run by another process"),
        "{err}"
    );
    let (_, stderr) = ok(&["experiment", "run", g, "--out", e]);
    assert!(
        stderr.contains("were being run by another process and were left to it"),
        "{stderr}"
    );
    assert!(
        !exp.join("runs").join(id).exists(),
        "a held cell was touched"
    );
    let (status, _) = ok(&["experiment", "status", e]);
    assert!(status.contains("1 running"), "{status}");
    drop(lock);

    // A train killed before its first checkpoint leaves config.toml and a progress header
    // and nothing trained: the cell starts that folder afresh.
    let cell = plan.cell(id).unwrap();
    let state = serde_json::json!({
        "identity": cell.train_identity(),
        "trained_steps": null, "evals": {}, "eval_files": {}, "phase": "train",
        "done": false, "error": null, "pid": null, "since": null, "host": null,
    });
    std::fs::write(exp.join(format!("state/{id}.json")), state.to_string()).unwrap();
    let run_dir = exp.join("runs").join(id);
    std::fs::create_dir_all(run_dir.join("checkpoints")).unwrap();
    std::fs::write(run_dir.join("config.toml"), "[env]\nnet = \"synthetic\"\n").unwrap();
    std::fs::write(
        run_dir.join("progress.csv"),
        "iteration,env_steps,episodes,success_rate\n",
    )
    .unwrap();
    let (stdout, _) = ok(&["experiment", "cell", e, "--id", id]);
    assert!(stdout.contains("done"), "{stdout}");
    let log = std::fs::read_to_string(exp.join(format!("logs/{id}.log"))).unwrap();
    assert!(log.contains("nothing trained); starting afresh"), "{log}");
    assert!(progress_lines(&run_dir).len() >= 2);
    assert!(std::fs::read_to_string(run_dir.join("config.toml"))
        .unwrap()
        .contains("intersection"));
    let (stdout, _) = ok(&["experiment", "cell", e, "--index", "0"]);
    assert!(stdout.contains("already done"), "{stdout}");
}

#[test]
fn a_failing_cell_is_reported_with_its_log_and_the_others_still_run() {
    let tmp = tempfile::tempdir().unwrap();
    let grid = tmp.path().join("grid.toml");
    // Two scenarios: a net that does not exist, and the real intersection.
    let text = tiny_grid("fails", 40, "[0]", r#"["ippo"]"#, "").replace(
        "[[scenario]]",
        "[[scenario]]\nname = \"missing\"\nnet = \"/nonexistent/missing.net.xml\"\n\n[[scenario]]",
    );
    std::fs::write(&grid, text).unwrap();
    let exp = tmp.path().join("exp");
    let (g, e) = (grid.to_str().unwrap(), exp.to_str().unwrap());
    let out = run(&["experiment", "run", g, "--out", e]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("cell missing-ippo-s0: FAILED"), "{stderr}");
    assert!(
        stderr.contains("1 cell(s) failed") && stderr.contains("logs"),
        "{stderr}"
    );
    assert!(
        stderr.contains("cell intersection-ippo-s0: done"),
        "{stderr}"
    );
    let log = std::fs::read_to_string(exp.join("logs/missing-ippo-s0.log")).unwrap();
    assert!(log.contains("/nonexistent/missing.net.xml"), "{log}");
    let (status, _) = ok(&["experiment", "status", e]);
    assert!(
        status.contains("1 done, 0 running, 0 left of 2 (1 failed)"),
        "{status}"
    );
    assert!(status.contains("failed   missing-ippo-s0"), "{status}");
    // The report says what is missing instead of inventing it.
    ok(&["experiment", "report", e]);
    let md = std::fs::read_to_string(exp.join("report/report.md")).unwrap();
    assert!(md.contains("- `missing-ippo-s0`: no config.toml"), "{md}");
    assert!(md.contains("| ippo | 0/1 | last | n/a |"), "{md}");
}
