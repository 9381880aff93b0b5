//! The report's numbers and sections from run folders whose files are written here with
//! known values (the file formats `train` and `eval` write), so every figure in report.md
//! can be checked against a hand computation. (`experiment_run` reports real runs.)

use std::path::Path;

use traco_sumo::experiment::grid::Grid;
use traco_sumo::experiment::report::{write_report, FigureCheckpoint};
use traco_sumo::learn::run::RunConfig;

const GRID: &str = r#"
name = "fixture"
steps = 60
seeds = [0, 1]
algorithms = ["traco", "traco-nocaf", "traco-k2"]

[eval]
episodes = 2

[[scenario]]
net = "sumo_nets/intersection.net.xml"

[[variant]]
name = "traco-k2"
algorithm = "traco"
label = "TraCo/2"
overrides = { learn = { traco = { order_interval = 2 } } }
"#;

/// Six iterations of 10 env steps, one episode ending in each, with these successes; a
/// `kl_coef` column the report does not know sits among the known ones.
fn progress(successes: [f64; 6]) -> String {
    let mut s = String::from(
        "iteration,env_steps,kl_coef,episodes,success_rate,safety,efficiency,steps_per_second\n",
    );
    for (i, v) in successes.iter().enumerate() {
        s.push_str(&format!(
            "{},{},0.2,{},{v},0.5,0.0,100\n",
            i + 1,
            10 * (i + 1),
            i + 1
        ));
    }
    s
}

fn eval_json(checkpoint: &str, success: f64, safety: f64, efficiency: f64) -> String {
    serde_json::json!({
        "run": "r", "checkpoint": checkpoint, "seed": 1000000, "episodes": 2,
        "results": [{
            "policy": "deterministic", "algorithm": "traco", "agents": 30, "episodes": 2,
            "seed": 1000000,
            "success_rate": {"mean": success, "std": 0.0},
            "safety": {"mean": safety, "std": 0.0},
            "efficiency": {"mean": efficiency, "std": 0.0},
        }]
    })
    .to_string()
}

#[test]
fn the_report_aggregates_seeds_picks_best_checkpoints_and_renders_the_paper_tables() {
    let tmp = tempfile::tempdir().unwrap();
    let exp = tmp.path().join("exp");
    let plan = Grid::from_toml_str(GRID, "fixture.toml")
        .unwrap()
        .plan("fixture.toml", &exp)
        .unwrap();
    plan.write(GRID).unwrap();

    // Successes 0.1 0.2 0.3 0.9 0.1 0.0: the best 5-episode window is episodes 1-5 (mean
    // 0.32), ending at iteration 5; checkpoints every 2 iterations -> iter-000006.
    let log = progress([0.1, 0.2, 0.3, 0.9, 0.1, 0.0]);
    // (variant, seed) -> last success, best success
    let values = [
        ("traco", 0, 0.2, 0.5),
        ("traco", 1, 0.4, 0.7),
        ("traco-nocaf", 0, 0.1, 0.3),
        ("traco-nocaf", 1, 0.3, 0.3),
        ("traco-k2", 0, 0.6, 0.6),
        ("traco-k2", 1, 0.6, 0.8),
    ];
    for (variant, seed, last, best) in values {
        let run = exp.join(format!("runs/intersection-{variant}-s{seed}"));
        std::fs::create_dir_all(run.join("checkpoints")).unwrap();
        let mut config = RunConfig::default();
        config.run.checkpoint_every = 2;
        config.env.net = Some("sumo_nets/intersection.net.xml".into());
        config.env.agents = Some(30);
        config.learn.traco.order_interval = if variant == "traco-k2" { 2 } else { 1 };
        std::fs::write(run.join("config.toml"), config.to_toml_string()).unwrap();
        std::fs::write(run.join("progress.csv"), &log).unwrap();
        for c in [
            "last.ckpt",
            "iter-000002.ckpt",
            "iter-000004.ckpt",
            "iter-000006.ckpt",
        ] {
            std::fs::write(run.join("checkpoints").join(c), b"").unwrap();
        }
        // One cell lacks its last evaluation.
        if !(variant == "traco-nocaf" && seed == 1) {
            std::fs::write(
                run.join("eval-last-s1000000.json"),
                eval_json("last.ckpt", last, 0.9, -0.01),
            )
            .unwrap();
        }
        std::fs::write(
            run.join("eval-iter-000006-s1000000.json"),
            eval_json("iter-000006.ckpt", best, 0.8, 0.02),
        )
        .unwrap();
    }

    let (r1, r2) = (tmp.path().join("r1"), tmp.path().join("r2"));
    let md_path = write_report(&plan, &r1, FigureCheckpoint::Last).unwrap();
    write_report(&plan, &r2, FigureCheckpoint::Last).unwrap();
    for f in [
        "report.md",
        "learning-intersection.png",
        "radar.png",
        "ablation.png",
    ] {
        let a = std::fs::read(r1.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(a, std::fs::read(r2.join(f)).unwrap(), "{f} differs");
        if f.ends_with(".png") {
            assert!(a.starts_with(b"\x89PNG"), "{f}");
        }
    }
    let md = std::fs::read_to_string(&md_path).unwrap();
    let has = |s: &str| assert!(md.contains(s), "no `{s}` in\n{md}");

    // Mean and sample std over the seeds: [0.2, 0.4] -> 0.300 ± 0.141.
    has("| traco | 2/2 | last | 0.300 ± 0.141 | 0.900 ± 0.000 | -0.0100 ± 0.0000 | 0.320 ± 0.000 | 0.73 ± 0.05 (safety 0.73, efficiency 0.51), paper Table 1 [2] |");
    // The rule's checkpoint for both seeds, and its evaluations [0.5, 0.7].
    has("| traco | 2/2 | best (s0: 6, s1: 6) | 0.600 ± 0.141 | 0.800 ± 0.000 | 0.0200 ± 0.0000 |");
    // A missing evaluation: one seed counted, and the cell listed.
    has("| traco-nocaf | 1/2 | last | 0.100 | 0.900 | -0.0100 |");
    has("- `intersection-traco-nocaf-s1`: no eval-last-s1000000.json");
    // Ablation (Fig. 7) and the interval table (Table 1) with the paper's rows beside.
    has("## Ablation: the counterfactual advantage (paper Fig. 7)");
    has("| intersection | traco | 2 | 0.300 ± 0.141 |");
    has("| intersection | traco-nocaf | 1 | 0.100 | 0.900 | -0.0100 |");
    has("| TraCo/1 | intersection | 2 | 0.300 ± 0.141 | -0.0100 ± 0.0000 | 0.900 ± 0.000 | 0.73 ± 0.05, 0.51, 0.73 |");
    has("| TraCo/2 | intersection | 2 | 0.600 ± 0.000 | -0.0100 ± 0.0000 | 0.900 ± 0.000 | 0.72 ± 0.01, 0.51, 0.72 |");
    assert!(!md.contains("## Generalisation"), "no generalisation cells");

    // The figures can show the best checkpoints instead.
    let r3 = tmp.path().join("r3");
    let md =
        std::fs::read_to_string(write_report(&plan, &r3, FigureCheckpoint::Best).unwrap()).unwrap();
    assert!(
        md.contains("| TraCo/2 | intersection | 2 | 0.700 ± 0.141 |"),
        "{md}"
    );
    assert!(Path::new(&r3.join("radar.png")).is_file());

    // Kept without their checkpoints (as in docs/results/), the run folders give the same
    // report: the rule's iteration is found through its evaluation file.
    for (variant, seed, _, _) in values {
        let run = exp.join(format!("runs/intersection-{variant}-s{seed}"));
        std::fs::remove_dir_all(run.join("checkpoints")).unwrap();
    }
    let r4 = tmp.path().join("r4");
    write_report(&plan, &r4, FigureCheckpoint::Last).unwrap();
    assert_eq!(
        std::fs::read_to_string(r4.join("report.md")).unwrap(),
        std::fs::read_to_string(r1.join("report.md")).unwrap(),
        "report without checkpoints"
    );

    // Finished runs (60 of 60 env steps) shorter than their first episode, as `train` logs
    // them (empty episode means): no curve, and the report says why.
    let idle = "iteration,env_steps,episodes,success_rate,safety,efficiency,steps_per_second\n\
                1,30,0,,,,100\n2,60,0,,,,100\n";
    for (variant, seed, _, _) in values {
        let run = exp.join(format!("runs/intersection-{variant}-s{seed}"));
        std::fs::write(run.join("progress.csv"), idle).unwrap();
    }
    let r5 = tmp.path().join("r5");
    let md =
        std::fs::read_to_string(write_report(&plan, &r5, FigureCheckpoint::Last).unwrap()).unwrap();
    assert!(
        md.contains("No learning curve on intersection: no training episode ended"),
        "{md}"
    );
    assert!(!r5.join("learning-intersection.png").exists());
    assert!(
        !md.contains("env steps)"),
        "the runs count as finished:\n{md}"
    );
}
