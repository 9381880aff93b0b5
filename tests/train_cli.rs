//! The `train`, `eval` and `bench train` commands end to end on the synthetic env: run
//! folder contents, resume, evaluation outputs and error messages.

use std::path::Path;
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_traco-sumo");

/// A tiny run: small nets and batches, a few hundred env steps.
const TINY: &str = r#"
[run]
steps = 200
checkpoint_every = 2
plot_every = 1

[env]
net = "synthetic"

[learn]
algorithm = "traco"
seed = 3

[learn.ppo]
train_batch = 128
minibatch = 64
epochs = 2

[learn.network]
hidden = [16, 16]
"#;

fn run(args: &[&str]) -> Output {
    Command::new(BIN).args(args).output().expect("binary runs")
}

fn ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn fails(args: &[&str]) -> String {
    let out = run(args);
    assert!(!out.status.success(), "{args:?} should fail");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn write_config(dir: &Path, text: &str) -> String {
    let p = dir.join("config.toml");
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn progress_rows(run: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(run.join("progress.csv")).unwrap();
    let mut lines = text.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("iteration,env_steps,agent_steps,episodes,"));
    lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn is_png(path: &Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.starts_with(b"\x89PNG"))
}

#[test]
fn train_writes_the_run_folder_and_resume_continues_it() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), TINY);
    let run_dir = tmp.path().join("run");
    let r = run_dir.to_str().unwrap();
    ok(&["train", "--config", &cfg, "--out", r, "--seed", "4"]);

    let saved = std::fs::read_to_string(run_dir.join("config.toml")).unwrap();
    assert!(
        saved.contains("seed = 4"),
        "flag overrides config:\n{saved}"
    );
    assert!(saved.contains("algorithm = \"traco\""));
    let rows = progress_rows(&run_dir);
    assert!(rows.len() >= 2, "{rows:?}");
    let last_steps: u64 = rows.last().unwrap()[1].parse().unwrap();
    assert!(last_steps >= 200);
    assert!(run_dir.join("checkpoints/last.ckpt").is_file());
    assert!(run_dir.join("checkpoints/iter-000002.ckpt").is_file());
    assert!(is_png(&run_dir.join("learning_curve.png")));
    // No temporary files are left behind by the atomic writes.
    for dir in [run_dir.clone(), run_dir.join("checkpoints")] {
        for e in std::fs::read_dir(dir).unwrap() {
            let name = e.unwrap().file_name().into_string().unwrap();
            assert!(!name.starts_with('.'), "left over {name}");
        }
    }

    // A second train into the same folder is refused and changes nothing.
    let before = std::fs::read(run_dir.join("progress.csv")).unwrap();
    let err = fails(&["train", "--config", &cfg, "--out", r]);
    assert!(
        err.contains("already holds a run") && err.contains("--resume"),
        "{err}"
    );
    assert_eq!(std::fs::read(run_dir.join("progress.csv")).unwrap(), before);

    ok(&["train", "--resume", r, "--steps", "400"]);
    let resumed = progress_rows(&run_dir);
    assert!(resumed.len() > rows.len());
    assert_eq!(
        &resumed[..rows.len()],
        &rows[..],
        "old rows are kept as they were"
    );
    for (i, row) in resumed.iter().enumerate() {
        assert_eq!(row[0], (i + 1).to_string(), "iterations continue");
    }
    let steps: Vec<u64> = resumed.iter().map(|r| r[1].parse().unwrap()).collect();
    assert!(
        steps.windows(2).all(|w| w[0] < w[1]),
        "env steps grow: {steps:?}"
    );
    assert!(*steps.last().unwrap() >= 400);
    let saved = std::fs::read_to_string(run_dir.join("config.toml")).unwrap();
    assert!(saved.contains("steps = 400"));
}

#[test]
fn several_envs_train_side_by_side() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), TINY);
    let r = tmp.path().join("run");
    ok(&[
        "train",
        "--config",
        &cfg,
        "--out",
        r.to_str().unwrap(),
        "--envs",
        "3",
    ]);
    assert!(std::fs::read_to_string(r.join("config.toml"))
        .unwrap()
        .contains("envs = 3"));
    assert!(progress_rows(&r).len() >= 2);
}

#[test]
fn eval_prints_the_table_writes_json_and_the_agent_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), TINY);
    let run_dir = tmp.path().join("run");
    let r = run_dir.to_str().unwrap();
    ok(&["train", "--config", &cfg, "--out", r]);

    let out = ok(&["eval", "--run", r, "--episodes", "2", "--seed", "7"]);
    assert!(out.contains("success") && out.contains("safety") && out.contains("efficiency"));
    assert!(out.contains("±"), "mean ± std:\n{out}");
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run_dir.join("eval-last-s7.json")).unwrap()).unwrap();
    let result = &json["results"][0];
    assert_eq!(result["episodes"], 2);
    assert_eq!(result["policy"], "deterministic");
    assert_eq!(result["algorithm"], "traco");
    assert!(result["success_rate"]["mean"].as_f64().unwrap() >= 0.0);
    assert!(result["crashes"].is_u64() && result["out_of_road"].is_u64());

    let out = ok(&["eval", "--run", r, "--episodes", "1", "--agents", "2,4,6"]);
    assert!(out.contains("generalization-last-s1000000.csv"), "{out}");
    let csv = std::fs::read_to_string(run_dir.join("generalization-last-s1000000.csv")).unwrap();
    let agents: Vec<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(agents, ["2", "4", "6"]);
    assert!(is_png(&run_dir.join("generalization-last-s1000000.png")));

    let ckpt = run_dir.join("checkpoints/iter-000002.ckpt");
    ok(&[
        "eval",
        "--run",
        r,
        "--episodes",
        "1",
        "--checkpoint",
        ckpt.to_str().unwrap(),
    ]);
    assert!(run_dir.join("eval-iter-000002-s1000000.json").is_file());

    let out = ok(&["eval", "--run", r, "--episodes", "2", "--random"]);
    assert!(out.contains("random"));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run_dir.join("eval-random-s1000000.json")).unwrap())
            .unwrap();
    assert_eq!(json["results"][0]["policy"], "random");
}

#[test]
fn errors_are_clear() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("x");
    let o = out.to_str().unwrap();

    let err = fails(&["train", "--net", "synthetic", "--algo", "dqn", "--out", o]);
    for name in ["ippo", "mfpo", "copo", "traco", "traco-nocaf"] {
        assert!(err.contains(name), "{err}");
    }
    assert!(err.contains("dqn"));

    let bad = write_config(tmp.path(), "[learn.ppo]\ntrain_batch = \"many\"\n");
    let err = fails(&["train", "--config", &bad, "--net", "synthetic", "--out", o]);
    assert!(
        err.contains(&bad) && err.contains("learn.ppo.train_batch"),
        "{err}"
    );

    let bad = write_config(tmp.path(), "[run]\nstesp = 3\n");
    let err = fails(&["train", "--config", &bad, "--net", "synthetic", "--out", o]);
    assert!(err.contains(&bad) && err.contains("run.stesp"), "{err}");

    let bad = write_config(tmp.path(), "[learn.ppo]\nminibatch = 5000\n");
    let err = fails(&["train", "--config", &bad, "--net", "synthetic", "--out", o]);
    assert!(err.contains("learn.ppo.minibatch"), "{err}");
    assert!(!out.exists(), "a failed start leaves no run folder");

    let err = fails(&["eval", "--run", o]);
    assert!(err.contains("does not exist"), "{err}");
    let err = fails(&["train", "--resume", o]);
    assert!(err.contains("does not exist"), "{err}");

    // A run folder without a checkpoint.
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("config.toml"), "[env]\nnet = \"synthetic\"\n").unwrap();
    let err = fails(&["eval", "--run", o]);
    assert!(err.contains("last.ckpt"), "{err}");
    let err = fails(&["eval", "--run", o, "--checkpoint", "/nonexistent.ckpt"]);
    assert!(err.contains("/nonexistent.ckpt"), "{err}");

    // An unwritable --out (a path under a regular file).
    let file = tmp.path().join("file");
    std::fs::write(&file, "x").unwrap();
    let under = file.join("run");
    let cfg = write_config(tmp.path(), TINY);
    let err = fails(&["train", "--config", &cfg, "--out", under.to_str().unwrap()]);
    assert!(err.contains("cannot write"), "{err}");
    assert_eq!(std::fs::read(&file).unwrap(), b"x");
}

/// A few iterations on a real SUMO scenario: small batches, few agents, short episodes.
fn sumo_config(net: &str, algo: &str) -> String {
    format!(
        r#"
[run]
steps = 60
checkpoint_every = 1
plot_every = 1

[env]
net = "{net}"
agents = 6
horizon = 40

[learn]
algorithm = "{algo}"
seed = 5

[learn.ppo]
train_batch = 96
minibatch = 48
epochs = 2

[learn.network]
hidden = [16, 16]
"#
    )
}

#[test]
fn every_algorithm_trains_on_a_real_sumo_scenario_and_evaluates() {
    let net = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/sumo_nets/intersection.net.xml"
    );
    let tmp = tempfile::tempdir().unwrap();
    for algo in ["ippo", "mfpo", "copo", "traco", "traco-nocaf"] {
        let dir = tmp.path().join(algo);
        std::fs::create_dir_all(&dir).unwrap();
        let cfg = write_config(&dir, &sumo_config(net, algo));
        let out = dir.join("run");
        ok(&["train", "--config", &cfg, "--out", out.to_str().unwrap()]);
        let rows = progress_rows(&out);
        assert!(rows.len() >= 2, "{algo}: {} progress rows", rows.len());
        // env steps grow row by row and reach the requested 60 (SUMO really stepped).
        let env_steps: Vec<u64> = rows.iter().map(|r| r[1].parse().unwrap()).collect();
        assert!(
            env_steps.windows(2).all(|w| w[0] < w[1]),
            "{algo}: {env_steps:?}"
        );
        assert!(*env_steps.last().unwrap() >= 60, "{algo}: {env_steps:?}");
        assert!(out.join("checkpoints/last.ckpt").is_file(), "{algo}");
    }
    // The last run evaluates with the deterministic policy on SUMO, and resumes.
    let run = tmp.path().join("traco-nocaf/run");
    let table = ok(&["eval", "--run", run.to_str().unwrap(), "--episodes", "1"]);
    assert!(table.contains("success"), "{table}");
    let before = progress_rows(&run).len();
    ok(&["train", "--resume", run.to_str().unwrap(), "--steps", "120"]);
    assert!(progress_rows(&run).len() > before);
}

#[test]
fn shipped_configs_parse_with_copo_agent_counts() {
    use traco_sumo::learn::run::RunConfig;
    for (name, agents) in [
        ("bottleneck", 20),
        ("tollgate", 40),
        ("parking", 10),
        ("intersection", 30),
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("configs/{name}.toml"));
        let c = RunConfig::from_file(&path).unwrap().resolve(name).unwrap();
        assert_eq!(c.env.agents, Some(agents), "{name}");
        assert_eq!(c.learn.ppo.train_batch, 1024);
        assert!(c.env.net.unwrap().ends_with(&format!("{name}.net.xml")));
    }
}

#[test]
fn bench_train_prints_a_human_line_and_a_json_line() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), TINY);
    let out = ok(&[
        "bench", "train", "--config", &cfg, "--algo", "ippo", "--steps", "100",
    ]);
    let mut lines = out.lines();
    let human = lines.next().unwrap();
    assert!(
        human.contains("agent steps/s") && human.contains("sampling"),
        "{human}"
    );
    let json: serde_json::Value = serde_json::from_str(lines.next().unwrap()).unwrap();
    assert_eq!(json["algorithm"], "ippo");
    assert!(json["env_steps"].as_u64().unwrap() >= 100);
    let share = json["sampling_share"].as_f64().unwrap();
    assert!(share > 0.0 && share < 1.0);
    assert!(json["projected_seconds_1m_env_steps"].as_f64().unwrap() > 0.0);
}
