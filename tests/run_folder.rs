//! Run folders cannot get stuck: a run that stopped before its first checkpoint is started
//! over by `train --out` and by `train --resume`; a torn last row of progress.csv is dropped
//! like the other rows past the checkpoint; a lock keeps a second trainer out and names the
//! first one's pid.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_traco-sumo");

/// A tiny run on the synthetic env: a few iterations, a checkpoint after each.
const TINY: &str = r#"
[run]
steps = 200
checkpoint_every = 1
plot_every = 1

[env]
net = "synthetic"

[learn]
algorithm = "ippo"
seed = 3

[learn.ppo]
train_batch = 128
minibatch = 64
epochs = 1

[learn.network]
hidden = [8, 8]
"#;

fn run(args: &[&str], envs: &[(&str, &str)]) -> Output {
    Command::new(BIN)
        .args(args)
        .envs(envs.iter().copied())
        .output()
        .expect("binary runs")
}

fn ok(args: &[&str]) -> String {
    let out = run(args, &[]);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{args:?} failed:\n{stderr}");
    stderr
}

fn fails(args: &[&str], envs: &[(&str, &str)]) -> String {
    let out = run(args, envs);
    assert!(!out.status.success(), "{args:?} should fail");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn rows(run: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(run.join("progress.csv")).unwrap();
    text.lines().skip(1).map(str::to_string).collect()
}

/// A SUMO scenario whose SUMO "rejects the net" (`SUMO_BINARY=/bin/false`): the run stops
/// after writing config.toml and progress.csv, before any checkpoint, as in the issue.
fn stuck_sumo_run(tmp: &Path) -> (String, String) {
    let net = format!("{}/sumo_nets/tollgate.net.xml", env!("CARGO_MANIFEST_DIR"));
    let cfg = tmp.join("sumo.toml");
    std::fs::write(
        &cfg,
        format!(
            "[run]\nsteps = 16\ncheckpoint_every = 1\nplot_every = 100\n\n[env]\nnet = \"{net}\"\n\
             agents = 4\nhorizon = 30\nend_at_horizon = true\n\n[learn]\nalgorithm = \"ippo\"\nseed = 5\n\n[learn.ppo]\n\
             train_batch = 32\nminibatch = 16\nepochs = 1\n\n[learn.network]\nhidden = [8, 8]\n"
        ),
    )
    .unwrap();
    let run_dir = tmp.join("run");
    let r = run_dir.to_str().unwrap().to_string();
    let cfg = cfg.to_str().unwrap().to_string();
    let err = fails(
        &["train", "--config", &cfg, "--out", &r],
        &[("SUMO_BINARY", "/bin/false")],
    );
    assert!(err.contains("/bin/false"), "{err}");
    assert!(run_dir.join("config.toml").is_file());
    assert!(run_dir.join("progress.csv").is_file());
    assert!(!run_dir.join("checkpoints/last.ckpt").exists());
    (cfg, r)
}

#[test]
fn a_run_stopped_before_its_first_checkpoint_starts_over_with_out() {
    let tmp = tempfile::tempdir().unwrap();
    let (cfg, r) = stuck_sumo_run(tmp.path());
    let err = ok(&["train", "--config", &cfg, "--out", &r]);
    assert!(
        err.contains("stopped before its first checkpoint") && err.contains("starting it over"),
        "{err}"
    );
    assert!(Path::new(&r).join("checkpoints/last.ckpt").is_file());
    let rows = rows(Path::new(&r));
    assert!(rows[0].starts_with("1,"), "{rows:?}");
}

#[test]
fn a_run_stopped_before_its_first_checkpoint_starts_over_with_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let (_, r) = stuck_sumo_run(tmp.path());
    let err = ok(&["train", "--resume", &r]);
    assert!(err.contains("nothing to resume, starting it over"), "{err}");
    assert!(Path::new(&r).join("checkpoints/last.ckpt").is_file());
    let rows = rows(Path::new(&r));
    assert!(rows[0].starts_with("1,"), "{rows:?}");
    // And now it is a run with checkpoints: --out refuses it, --resume continues it.
    let err = fails(&["train", "--net", "synthetic", "--out", &r], &[]);
    assert!(err.contains("already holds a run"), "{err}");
}

#[test]
fn a_torn_last_row_past_the_checkpoint_is_dropped_on_resume() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    let run_dir = tmp.path().join("run");
    let r = run_dir.to_str().unwrap();
    ok(&["train", "--config", cfg.to_str().unwrap(), "--out", r]);
    let before = rows(&run_dir);
    // A trainer killed while appending the next row: half a line, no newline.
    let progress = run_dir.join("progress.csv");
    let mut text = std::fs::read_to_string(&progress).unwrap();
    let next = before.len() + 1;
    text.push_str(&format!("{next},{},0,0,0.1", 999_999));
    std::fs::write(&progress, text).unwrap();
    ok(&["train", "--resume", r, "--steps", "400"]);
    let after = rows(&run_dir);
    assert_eq!(&after[..before.len()], &before[..]);
    for (i, row) in after.iter().enumerate() {
        assert!(
            row.starts_with(&format!("{},", i + 1)),
            "row {i}: {row} (the torn row must be gone)"
        );
        assert!(!row.contains("999999"), "{row}");
    }

    // A bad row that is not the last one is damage, not a tear: a clear error.
    let mut lines: Vec<String> = std::fs::read_to_string(&progress)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    lines[2] = "2,garbage".to_string();
    std::fs::write(&progress, lines.join("\n") + "\n").unwrap();
    let err = fails(&["train", "--resume", r, "--steps", "600"], &[]);
    assert!(
        err.contains("progress.csv") && err.contains("line 3"),
        "{err}"
    );
}

#[test]
fn a_second_trainer_is_kept_out_and_told_the_first_ones_pid() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("long.toml");
    std::fs::write(&cfg, TINY.replace("steps = 200", "steps = 100000000")).unwrap();
    let run_dir = tmp.path().join("run");
    let r = run_dir.to_str().unwrap();
    let mut first = Command::new(BIN)
        .args(["train", "--config", cfg.to_str().unwrap(), "--out", r])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let pid = first.id().to_string();
    let lock = run_dir.join("train.lock");
    let deadline = Instant::now() + Duration::from_secs(60);
    while std::fs::read_to_string(&lock)
        .map(|t| t.trim().to_string())
        .ok()
        != Some(pid.clone())
    {
        assert!(
            Instant::now() < deadline,
            "the trainer never wrote its lock"
        );
        assert!(first.try_wait().unwrap().is_none(), "the trainer ended");
        std::thread::sleep(Duration::from_millis(20));
    }
    let held = |args: &[&str]| {
        let err = fails(args, &[]);
        assert!(
            err.contains("in use by another trainer") && err.contains(&format!("pid {pid}")),
            "{args:?}: {err}"
        );
    };
    held(&["train", "--resume", r]);
    // --out too, whether or not the first has checkpointed by now.
    let out = run(
        &["train", "--config", cfg.to_str().unwrap(), "--out", r],
        &[],
    );
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("pid {pid}")) || err.contains("already holds a run"),
        "{err}"
    );
    // kill -9 leaves no stale lock: the kernel drops it with the process.
    first.kill().unwrap();
    first.wait().unwrap();
    let out = run(&["train", "--resume", r, "--steps", "300"], &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(!err.contains("in use"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&lock).unwrap(),
        "",
        "released locks are empty"
    );
}
