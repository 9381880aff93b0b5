//! The `train`, `eval` and `bench train` commands end to end: run folder contents, resume,
//! evaluation outputs and error messages on the synthetic env, and every algorithm trained,
//! checkpointed, resumed and evaluated on each of the four SUMO scenarios.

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
batch_unit = "agent-steps"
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
    let rows = progress_rows(&r);
    assert!(rows.len() >= 2);
    // Three envs really ran: the checkpoint holds three counters, each env stepped, and
    // they add up to the last row's totals.
    let per_env = env_counters(&r);
    assert_eq!(per_env.len(), 3, "{per_env:?}");
    assert!(per_env.iter().all(|c| c.env_steps > 0 && c.agent_steps > 0));
    let last = rows.last().unwrap();
    let total: u64 = per_env.iter().map(|c| c.env_steps).sum();
    assert_eq!(total.to_string(), last[1], "{per_env:?}");
    let agents: u64 = per_env.iter().map(|c| c.agent_steps).sum();
    assert_eq!(agents.to_string(), last[2], "{per_env:?}");
}

/// The per-env counters of a run's last checkpoint.
fn env_counters(run: &Path) -> Vec<traco_sumo::learn::collector::CollectorCounters> {
    traco_sumo::learn::checkpoint::load(&run.join("checkpoints/last.ckpt"))
        .unwrap()
        .meta
        .per_env_counters()
}

/// An evaluation's JSON report.
fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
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
    let first = std::fs::read(run_dir.join("eval-last-s7.json")).unwrap();
    let json: serde_json::Value = serde_json::from_slice(&first).unwrap();
    let result = &json["results"][0];
    assert_eq!(result["episodes"], 2);
    assert_eq!(result["policy"], "deterministic");
    assert_eq!(result["algorithm"], "traco");
    // The success rate is the mean over the episodes of successes / spawned.
    let episodes = result["per_episode"].as_array().unwrap();
    assert_eq!(episodes.len(), 2);
    let rate =
        |e: &serde_json::Value| e["successes"].as_f64().unwrap() / e["spawned"].as_f64().unwrap();
    let mean = episodes.iter().map(rate).sum::<f64>() / 2.0;
    let reported = result["success_rate"]["mean"].as_f64().unwrap();
    assert!((reported - mean).abs() < 1e-12, "{reported} vs {mean}");
    assert!(result["crashes"].is_u64() && result["out_of_road"].is_u64());
    // The same evaluation again (same checkpoint, same seed): the same report, byte for byte.
    ok(&["eval", "--run", r, "--episodes", "2", "--seed", "7"]);
    let again = std::fs::read(run_dir.join("eval-last-s7.json")).unwrap();
    assert_eq!(
        String::from_utf8_lossy(&again),
        String::from_utf8_lossy(&first),
        "eval with the same seed twice"
    );
    // Acting as in training: its own file and policy name, reproducible from its seed, and
    // not the policy mean's episodes.
    let stochastic = [
        "eval",
        "--run",
        r,
        "--episodes",
        "2",
        "--seed",
        "7",
        "--stochastic",
    ];
    ok(&stochastic);
    let sampled = std::fs::read(run_dir.join("eval-last-stochastic-s7.json")).unwrap();
    let sampled_json: serde_json::Value = serde_json::from_slice(&sampled).unwrap();
    assert_eq!(sampled_json["results"][0]["policy"], "stochastic");
    assert_ne!(
        sampled_json["results"][0]["per_episode"], result["per_episode"],
        "sampled actions drive other episodes than the mean"
    );
    ok(&stochastic);
    let sampled_again = std::fs::read(run_dir.join("eval-last-stochastic-s7.json")).unwrap();
    assert_eq!(
        String::from_utf8_lossy(&sampled_again),
        String::from_utf8_lossy(&sampled),
        "a stochastic eval with the same seed twice"
    );
    assert_eq!(
        std::fs::read(run_dir.join("eval-last-s7.json")).unwrap(),
        first,
        "the deterministic report is left alone"
    );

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

    let out = ok(&[
        "eval",
        "--run",
        r,
        "--episodes",
        "2",
        "--baseline",
        "random",
    ]);
    assert!(out.contains("random"));
    let random = read_json(&run_dir.join("eval-random-s1000000.json"));
    assert_eq!(random["results"][0]["policy"], "random");
    // The trained policy and the random baseline, on the same episode seeds, play
    // differently.
    ok(&["eval", "--run", r, "--episodes", "2"]);
    let trained = read_json(&run_dir.join("eval-last-s1000000.json"));
    let episodes = |j: &serde_json::Value| j["results"][0]["per_episode"].clone();
    let seeds = |j: &serde_json::Value| -> Vec<u64> {
        let e = episodes(j);
        e.as_array()
            .unwrap()
            .iter()
            .map(|e| e["seed"].as_u64().unwrap())
            .collect()
    };
    assert_eq!(seeds(&trained), seeds(&random));
    assert_ne!(
        episodes(&trained),
        episodes(&random),
        "the trained policy played exactly like the random baseline"
    );
    // `--random` is the hidden alias of `--baseline random`: the same report.
    let out = ok(&["eval", "--run", r, "--episodes", "2", "--random"]);
    assert!(out.contains("random"), "{out}");
    assert_eq!(
        read_json(&run_dir.join("eval-random-s1000000.json")),
        random
    );
    let out = ok(&["eval", "--run", r, "--episodes", "1", "--baseline", "idle"]);
    assert!(out.contains("idle"), "{out}");
    let err = fails(&["eval", "--run", r, "--baseline", "cruise:x"]);
    assert!(
        err.contains("unknown baseline") && err.contains("cruise:V"),
        "{err}"
    );
    // The cruise baseline reads its speed from a SUMO observation.
    let err = fails(&["eval", "--run", r, "--baseline", "cruise:4"]);
    assert!(err.contains("speed"), "{err}");
}

/// `eval --net NET --baseline cruise:V` needs no run folder: the cruise control holds its
/// speed and never leaves the road (it follows its lane; the U-turns are drivable).
#[test]
fn a_baseline_evaluates_on_a_net_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let json = tmp.path().join("cruise.json");
    let out = ok(&[
        "eval",
        "--net",
        "sumo_nets/intersection.net.xml",
        "--baseline",
        "cruise:4",
        "--episodes",
        "1",
        "--out",
        json.to_str().unwrap(),
    ]);
    assert!(out.contains("cruise:4"), "{out}");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let r = &v["results"][0];
    assert_eq!(r["policy"], "cruise:4");
    assert!(r["spawned"].as_u64().unwrap() >= 30, "{r}");
    assert!(r["successes"].as_u64().unwrap() > 0, "{r}");
    assert_eq!(r["out_of_road"], 0, "{r}");
    let err = fails(&["eval", "--net", "sumo_nets/intersection.net.xml"]);
    assert!(err.contains("--baseline"), "{err}");
}

/// `eval --run R --net N`: the run's policy on another net. An intersection run, evaluated
/// on the keyhole intersection kept in docs/results/nets/ (the same scenario: the run's spec
/// stays), on the parking lot (another scenario with the intersection's observation layout:
/// the run's spec is dropped for the parking lot's own) and on the tollgate (another layout:
/// a clear error). Each report names its net and has its own file; the run's own
/// evaluation is left as it was.
#[test]
fn a_run_evaluates_on_another_net() {
    let root = env!("CARGO_MANIFEST_DIR");
    let net = format!("{root}/sumo_nets/intersection.net.xml");
    let spec = format!("{root}/configs/scenarios/intersection.toml");
    let tmp = tempfile::tempdir().unwrap();
    // The spec relative to the working folder (the package root), as configs/ give it: the run
    // records it absolute, so its folder works from anywhere (the keyhole eval runs in tmp).
    let config = sumo_config(&net, "ippo", 6).replace(
        "[env]\n",
        "[env]\nscenario = \"configs/scenarios/intersection.toml\"\n",
    );
    let cfg = write_config(tmp.path(), &config);
    let run_dir = tmp.path().join("run");
    let r = run_dir.to_str().unwrap();
    ok(&["train", "--config", &cfg, "--out", r]);
    ok(&["eval", "--run", r, "--episodes", "1"]);
    let own_path = run_dir.join("eval-last-s1000000.json");
    let own = std::fs::read(&own_path).unwrap();
    assert_eq!(read_json(&own_path)["net"], net);

    let keyhole = format!("{root}/docs/results/nets/intersection-keyhole/intersection.net.xml");
    let recorded = std::fs::read_to_string(run_dir.join("config.toml")).unwrap();
    let absolute = std::fs::canonicalize(&spec).unwrap();
    assert!(
        recorded.contains(&format!("scenario = \"{}\"", absolute.display())),
        "{recorded}"
    );
    let out = Command::new(BIN)
        .args(["eval", "--run", r, "--net", &keyhole, "--episodes", "1"])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("on intersection with 6 agents"), "{stderr}");
    assert!(!stderr.contains("scenario spec"), "{stderr}");
    let on_keyhole = read_json(&run_dir.join("eval-last-on-intersection-s1000000.json"));
    assert_eq!(on_keyhole["net"], keyhole);
    assert_eq!(on_keyhole["results"][0]["algorithm"], "ippo");
    assert!(
        on_keyhole["results"][0]["spawned"].as_u64().unwrap() >= 6,
        "{on_keyhole}"
    );

    let (_, stderr) = ok_with_stderr(&["eval", "--run", r, "--net", "parking", "--episodes", "1"]);
    assert!(stderr.contains("on parking with 6 agents"), "{stderr}");
    assert!(
        stderr.contains("scenario spec")
            && stderr.contains(&absolute.display().to_string())
            && stderr.contains("the parking scenario's built-in one"),
        "the run's spec is said to be dropped:\n{stderr}"
    );
    let on_parking = read_json(&run_dir.join("eval-last-on-parking-s1000000.json"));
    assert_eq!(on_parking["net"], "parking");
    // The tollgate's observation is another layout (MetaDrive's MATollgate): the policy
    // cannot read it, said once, and no report is written.
    let err = fails(&["eval", "--run", r, "--net", "tollgate", "--episodes", "1"]);
    assert!(err.contains("observation size"), "{err}");
    assert!(!run_dir.join("eval-last-on-tollgate-s1000000.json").exists());
    assert_eq!(
        std::fs::read(&own_path).unwrap(),
        own,
        "the run's own report"
    );

    // The bundled intersection has the keyhole net's file name, so the same default report:
    // refused before it runs, the keyhole report kept.
    let keyhole_report = std::fs::read(run_dir.join("eval-last-on-intersection-s1000000.json"));
    let err = fails(&[
        "eval",
        "--run",
        r,
        "--net",
        "intersection",
        "--episodes",
        "1",
    ]);
    assert!(err.contains("--out") && err.contains(&keyhole), "{err}");
    assert!(
        !err.contains("evaluating"),
        "refused before it runs:\n{err}"
    );
    assert_eq!(
        std::fs::read(run_dir.join("eval-last-on-intersection-s1000000.json")).unwrap(),
        keyhole_report.unwrap()
    );

    let err = fails(&["eval", "--run", r, "--net", "/nonexistent/my.net.xml"]);
    assert!(err.contains("/nonexistent/my.net.xml"), "{err}");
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

    // A minibatch larger than an agent-step batch. (With the default env-step batches
    // 5000 is valid, and the run trained its default million steps: hours.) A short run,
    // so that a check that lets it through fails here at once.
    let bad = write_config(
        tmp.path(),
        "[run]\nsteps = 200\n\n[learn.ppo]\nbatch_unit = \"agent-steps\"\nminibatch = 5000\n",
    );
    let err = fails(&["train", "--config", &bad, "--net", "synthetic", "--out", o]);
    assert!(err.contains("learn.ppo.minibatch"), "{err}");
    assert!(!out.exists(), "a failed start leaves no run folder");

    let err = fails(&["eval", "--run", o]);
    assert!(err.contains("does not exist"), "{err}");
    // A baseline acts by its script: sampling its "policy" means nothing.
    let err = fails(&[
        "eval",
        "--net",
        "synthetic",
        "--baseline",
        "idle",
        "--stochastic",
    ]);
    assert!(
        err.contains("--stochastic") && err.contains("--baseline"),
        "{err}"
    );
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

/// The five learners the issue names; every one must run on every scenario.
const ALGORITHMS: [&str; 5] = ["ippo", "mfpo", "copo", "traco", "traco-nocaf"];

/// Env steps of the first `train` and the total after `train --resume`.
const FIRST_STEPS: u64 = 40;
const RESUMED_STEPS: u64 = 80;
/// Shorter than `FIRST_STEPS`, so SUMO finishes at least one episode in the first run.
const HORIZON: u64 = 30;

/// A few iterations on a real SUMO scenario: small batches, few agents, short episodes.
/// `train_batch` 48 agent-steps is about 8 env steps with 6 agents, so a 40-step run has
/// several iterations (rows), and `checkpoint_every = 1` numbers a checkpoint per iteration.
fn sumo_config(net: &str, algo: &str, agents: usize) -> String {
    format!(
        r#"
[run]
steps = {FIRST_STEPS}
checkpoint_every = 1
plot_every = 100

[env]
net = "{net}"
agents = {agents}
horizon = {HORIZON}
end_at_horizon = true

[learn]
algorithm = "{algo}"
seed = 5

[learn.ppo]
train_batch = 48
batch_unit = "agent-steps"
minibatch = 24
epochs = 1

[learn.network]
hidden = [8, 8]

[learn.copo]
meta_iterations = 1

[learn.traco]
order_dim = 4
heads = 2
attention_dim = 8
"#
    )
}

/// Runs the binary and returns (stdout, stderr), failing with its stderr if it fails.
fn ok_with_stderr(args: &[&str]) -> (String, String) {
    let out = run(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{args:?} failed:\n{stderr}");
    (String::from_utf8_lossy(&out.stdout).into_owned(), stderr)
}

fn column(rows: &[Vec<String>], k: usize) -> Vec<u64> {
    rows.iter().map(|r| r[k].parse().unwrap()).collect()
}

/// For each of the five algorithms on `scenario`: train, check the run folder, resume,
/// evaluate. One call per scenario, so the four scenarios run as parallel tests.
fn five_algorithms_train_resume_and_evaluate_on(scenario: &str, agents: usize) {
    let net = format!(
        "{}/sumo_nets/{scenario}.net.xml",
        env!("CARGO_MANIFEST_DIR")
    );
    let tmp = tempfile::tempdir().unwrap();
    for algo in ALGORITHMS {
        let what = format!("{algo} on {scenario}");
        let dir = tmp.path().join(algo);
        std::fs::create_dir_all(&dir).unwrap();
        let cfg = write_config(&dir, &sumo_config(&net, algo, agents));
        let run_dir = dir.join("run");
        let r = run_dir.to_str().unwrap();

        let (_, stderr) = ok_with_stderr(&["train", "--config", &cfg, "--out", r]);
        // The trainer names the env it built: the scenario's SUMO net, not the synthetic track.
        assert!(
            stderr.contains(&format!("training {algo} on {scenario}")),
            "{what}:\n{stderr}"
        );
        let rows = progress_rows(&run_dir);
        assert!(rows.len() >= 2, "{what}: {} progress rows", rows.len());
        let env_steps = column(&rows, 1);
        assert!(
            env_steps.windows(2).all(|w| w[0] < w[1]),
            "{what}: env steps {env_steps:?}"
        );
        assert!(
            *env_steps.last().unwrap() >= FIRST_STEPS,
            "{what}: {env_steps:?}"
        );
        // SUMO stepped several agents per env step, and ended an episode at the horizon.
        let agent_steps = *column(&rows, 2).last().unwrap();
        assert!(
            agent_steps > *env_steps.last().unwrap(),
            "{what}: {agent_steps} agent steps in {env_steps:?} env steps"
        );
        let episodes = *column(&rows, 3).last().unwrap();
        assert!(
            episodes >= 1,
            "{what}: no episode ended in {env_steps:?} steps"
        );
        assert!(run_dir.join("checkpoints/last.ckpt").is_file(), "{what}");
        assert!(
            run_dir.join("checkpoints/iter-000001.ckpt").is_file(),
            "{what}"
        );

        let steps = RESUMED_STEPS.to_string();
        let (_, stderr) = ok_with_stderr(&["train", "--resume", r, "--steps", &steps]);
        assert!(
            stderr.contains(&format!(
                "({} of {RESUMED_STEPS} env steps done)",
                env_steps.last().unwrap()
            )),
            "{what}: resume starts where the run stopped:\n{stderr}"
        );
        let resumed = progress_rows(&run_dir);
        assert!(resumed.len() > rows.len(), "{what}: no new rows");
        assert_eq!(&resumed[..rows.len()], &rows[..], "{what}: old rows kept");
        for (i, row) in resumed.iter().enumerate() {
            assert_eq!(row[0], (i + 1).to_string(), "{what}: iterations continue");
        }
        let resumed_steps = column(&resumed, 1);
        assert!(
            resumed_steps.windows(2).all(|w| w[0] < w[1]),
            "{what}: {resumed_steps:?}"
        );
        assert!(
            *resumed_steps.last().unwrap() >= RESUMED_STEPS,
            "{what}: {resumed_steps:?}"
        );
        // Checkpoint numbering continues with the iterations.
        let last_numbered = format!("checkpoints/iter-{:06}.ckpt", resumed.len());
        assert!(
            run_dir.join(&last_numbered).is_file(),
            "{what}: {last_numbered}"
        );

        let (table, stderr) = ok_with_stderr(&["eval", "--run", r, "--episodes", "1"]);
        assert!(
            stderr.contains(&format!("on {scenario} with {agents} agents")),
            "{what}:\n{stderr}"
        );
        // The table's row for this policy: name, agents, episodes, ...
        let row: Vec<&str> = table
            .lines()
            .find(|l| l.starts_with(&format!("{algo} ")))
            .unwrap_or_else(|| panic!("{what}: no {algo} row in\n{table}"))
            .split_whitespace()
            .collect();
        assert_eq!(
            row[1..3],
            [agents.to_string(), "1".to_string()],
            "{what}: {table}"
        );
        let json: serde_json::Value = serde_json::from_slice(
            &std::fs::read(run_dir.join("eval-last-s1000000.json")).unwrap(),
        )
        .unwrap();
        let result = &json["results"][0];
        assert_eq!(result["algorithm"], algo, "{what}");
        assert_eq!(result["policy"], "deterministic", "{what}");
        assert_eq!(result["episodes"], 1, "{what}");
        assert_eq!(result["agents"], agents, "{what}");
        // The reset put every agent into SUMO (the parking lot has a space for each of 6).
        assert!(
            result["spawned"].as_u64().unwrap() >= agents as u64,
            "{what}: {result}"
        );
        let success = result["success_rate"]["mean"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&success), "{what}: {result}");
    }
}

/// `train --envs 2` on a real SUMO scenario, then `train --resume`: both SUMO envs step
/// (the checkpoint holds each env's counters, adding up to the progress rows), and the
/// resumed run gives each env its counters back and goes on from them, in new episodes.
#[test]
fn a_two_env_sumo_run_resumes_through_the_cli() {
    let net = format!(
        "{}/sumo_nets/bottleneck.net.xml",
        env!("CARGO_MANIFEST_DIR")
    );
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), &sumo_config(&net, "traco", 4));
    let run_dir = tmp.path().join("run");
    let r = run_dir.to_str().unwrap();
    ok(&["train", "--config", &cfg, "--out", r, "--envs", "2"]);
    let rows = progress_rows(&run_dir);
    assert!(rows.len() >= 2, "{rows:?}");
    let check = |rows: &[Vec<String>]| {
        let per_env = env_counters(&run_dir);
        assert_eq!(per_env.len(), 2, "{per_env:?}");
        for c in &per_env {
            // Several SUMO agents per env step.
            assert!(
                c.env_steps > 0 && c.agent_steps > c.env_steps,
                "{per_env:?}"
            );
        }
        let last = rows.last().unwrap();
        let total: u64 = per_env.iter().map(|c| c.env_steps).sum();
        assert_eq!(total.to_string(), last[1], "{per_env:?}");
        let agents: u64 = per_env.iter().map(|c| c.agent_steps).sum();
        assert_eq!(agents.to_string(), last[2], "{per_env:?}");
        per_env
    };
    let before = check(&rows);
    assert!(column(&rows, 1).last().unwrap() >= &FIRST_STEPS);

    let steps = RESUMED_STEPS.to_string();
    let (_, stderr) = ok_with_stderr(&["train", "--resume", r, "--steps", &steps]);
    assert!(
        stderr.contains(&format!(
            "({} of {RESUMED_STEPS} env steps done)",
            rows.last().unwrap()[1]
        )),
        "{stderr}"
    );
    let resumed = progress_rows(&run_dir);
    assert!(resumed.len() > rows.len());
    assert_eq!(&resumed[..rows.len()], &rows[..], "old rows kept");
    for (i, row) in resumed.iter().enumerate() {
        assert_eq!(row[0], (i + 1).to_string(), "iterations continue");
    }
    assert!(column(&resumed, 1).last().unwrap() >= &RESUMED_STEPS);
    let after = check(&resumed);
    for (k, (a, b)) in after.iter().zip(&before).enumerate() {
        assert!(a.env_steps > b.env_steps, "env {k}: {b:?} -> {a:?}");
        // The resume abandoned the episodes in progress: each env started a new one.
        assert!(
            a.episodes_started > b.episodes_started,
            "env {k}: {b:?} -> {a:?}"
        );
    }
    assert!(std::fs::read_to_string(run_dir.join("config.toml"))
        .unwrap()
        .contains("envs = 2"));
}

#[test]
fn every_algorithm_trains_resumes_and_evaluates_on_the_bottleneck() {
    five_algorithms_train_resume_and_evaluate_on("bottleneck", 6);
}

#[test]
fn every_algorithm_trains_resumes_and_evaluates_on_the_tollgate() {
    five_algorithms_train_resume_and_evaluate_on("tollgate", 6);
}

/// 6 agents: the lot has 8 spaces, and every car from outside needs a free one.
#[test]
fn every_algorithm_trains_resumes_and_evaluates_on_the_parking_lot() {
    five_algorithms_train_resume_and_evaluate_on("parking", 6);
}

#[test]
fn every_algorithm_trains_resumes_and_evaluates_on_the_intersection() {
    five_algorithms_train_resume_and_evaluate_on("intersection", 6);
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
        // Batches count environment steps, as CoPO's runs did.
        assert_eq!(
            c.learn.ppo.batch_unit,
            traco_sumo::learn::config::BatchUnit::EnvSteps,
            "{name}"
        );
        assert!(c.learn.ppo.train_batch >= 500, "{name}");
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

/// `eval` uses the reference's episode end whatever the run's `[env] end_at_horizon`, `--end`
/// chooses another, and the report says which: under `horizon` the idle agents are cut at
/// the horizon, under `reference` respawns stop there and the agents on the road drive on to
/// their own step limit (a SUMO net: the synthetic track has no episode-end rule).
#[test]
fn eval_defaults_to_the_reference_end_and_end_overrides_it() {
    let tmp = tempfile::tempdir().unwrap();
    let run_dir = tmp.path().join("idle");
    std::fs::create_dir(&run_dir).unwrap();
    std::fs::write(
        run_dir.join("config.toml"),
        "[env]\nnet = \"intersection\"\nagents = 2\nhorizon = 30\nend_at_horizon = true\n",
    )
    .unwrap();
    let r = run_dir.to_str().unwrap();
    let length = |end: Option<&str>| {
        let out = tmp
            .path()
            .join(format!("{}.json", end.unwrap_or("default")));
        let mut args = vec!["eval", "--run", r, "--baseline", "idle", "--episodes", "1"];
        args.extend(["--out", out.to_str().unwrap()]);
        if let Some(e) = end {
            args.extend(["--end", e]);
        }
        ok(&args);
        let json = read_json(&out);
        let length = json["results"][0]["per_episode"][0]["length"]
            .as_u64()
            .unwrap();
        (json["episode_end"].as_str().unwrap().to_string(), length)
    };
    // The run trained under the horizon end; its evaluation still defaults to the
    // reference's, under which the idle agents drive on past the horizon.
    let (default_end, driven_on) = length(None);
    assert_eq!(default_end, "reference");
    assert!(
        driven_on > 30,
        "the default end cut the idle agents at {driven_on}"
    );
    assert_eq!(length(Some("reference")), (default_end, driven_on));
    assert_eq!(length(Some("horizon")), ("horizon".to_string(), 30));
    assert!(
        !run(&["eval", "--run", r, "--baseline", "idle", "--end", "later"])
            .status
            .success()
    );
}
