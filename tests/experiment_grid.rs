//! Grid files and the best-checkpoint rule, without SUMO: the shipped grids plan to the
//! cells the paper asks for, and the rule picks, from the committed training logs of
//! docs/results.md, the checkpoints that page reports.

use std::path::Path;

use traco_sumo::experiment::grid::Grid;
use traco_sumo::experiment::plan::{predates_episode_end, why_changed, CellKind};
use traco_sumo::experiment::training_log::TrainingLog;
use traco_sumo::learn::run::RunConfig;

fn plan_of(file: &str) -> traco_sumo::experiment::plan::Plan {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let grid = Grid::from_file(&path).unwrap();
    grid.plan(file, Path::new("experiments/x")).unwrap()
}

#[test]
fn the_paper_grid_is_four_scenarios_by_five_algorithms_by_eight_seeds() {
    let plan = plan_of("configs/experiments/paper.toml");
    let trained: Vec<_> = plan.cells.iter().filter(|c| !c.is_baseline()).collect();
    assert_eq!(trained.len(), 4 * 5 * 8);
    let mut scenarios: Vec<&str> = trained.iter().map(|c| c.scenario.as_str()).collect();
    scenarios.sort();
    scenarios.dedup();
    assert_eq!(
        scenarios,
        ["bottleneck", "intersection", "parking", "tollgate"]
    );
    for algo in ["ippo", "mfpo", "copo", "traco", "traco-nocaf"] {
        assert_eq!(
            trained.iter().filter(|c| c.variant == algo).count(),
            4 * 8,
            "{algo}"
        );
    }
    assert!(trained.iter().all(|c| c.steps == 1_000_000));
    // The random baseline: one evaluation-only cell per scenario (it does not learn).
    assert_eq!(plan.cells.iter().filter(|c| c.is_baseline()).count(), 4);
    // Every cell's id is unique and names its run folder.
    let mut ids: Vec<&str> = plan.cells.iter().map(|c| c.id.as_str()).collect();
    ids.sort();
    ids.dedup();
    assert_eq!(ids.len(), plan.cells.len());
    let c = plan.cell("tollgate-copo-s3").unwrap();
    assert_eq!(
        c.train_command().unwrap().join(" "),
        "train --net sumo_nets/tollgate.net.xml --algo copo --steps 1000000 --seed 3 \
         --out experiments/x/runs/tollgate-copo-s3"
    );
    assert_eq!(
        c.generalisation.as_ref().unwrap().agents,
        [20, 25, 30, 35, 40]
    );
}

#[test]
fn the_interval_grid_varies_the_order_interval_through_cell_configs() {
    let plan = plan_of("configs/experiments/interval.toml");
    assert_eq!(plan.cells.len(), 4 * 5 * 8);
    assert_eq!(
        plan.configs.len(),
        4 * 4,
        "one config per scenario and k > 1"
    );
    for k in [2, 4, 6, 8] {
        let c = plan.cell(&format!("parking-traco-k{k}-s0")).unwrap();
        let CellKind::Train {
            algorithm,
            config: Some(cfg),
            ..
        } = &c.kind
        else {
            panic!("{c:?}")
        };
        assert_eq!(algorithm, "traco");
        let text = &plan.configs.iter().find(|(p, _)| p == cfg).unwrap().1;
        // The scenario's own config with the override merged in.
        assert!(text.contains(&format!("order_interval = {k}")), "{text}");
        assert!(
            text.contains("agents = 10"),
            "parking's built-in config: {text}"
        );
        assert_eq!(c.label, format!("TraCo/{k}"));
    }
    // k = 1 is plain TraCo on the built-in config.
    let c = plan.cell("parking-traco-s0").unwrap();
    assert!(!c.train_command().unwrap().contains(&"--config".to_string()));
}

#[test]
fn the_small_grid_is_small() {
    let plan = plan_of("configs/experiments/small.toml");
    let trained = plan.cells.iter().filter(|c| !c.is_baseline()).count();
    assert_eq!(trained, 3 * 2);
    assert_eq!(
        plan.cells.len() - trained,
        2,
        "random and cruise baselines, once"
    );
    let steps: u64 = plan
        .cells
        .iter()
        .filter(|c| !c.is_baseline())
        .map(|c| c.steps)
        .sum();
    assert!(steps <= 200_000, "{steps} env steps in all");
    // Generalisation only where asked.
    let gen: Vec<&str> = plan
        .cells
        .iter()
        .filter(|c| c.generalisation.is_some())
        .map(|c| c.id.as_str())
        .collect();
    assert_eq!(
        gen,
        [
            "intersection-ippo-s0",
            "intersection-traco-s0",
            "intersection-ippo-s1",
            "intersection-traco-s1"
        ]
    );
}

#[test]
fn nets_by_name_and_by_path_pass_through_unchanged() {
    let text = r#"
name = "names"
steps = 10
seeds = [0]
algorithms = ["ippo"]
[[scenario]]
net = "tollgate"
[[scenario]]
name = "mine"
net = "/data/nets/city.net.xml"
agents = 12
"#;
    let plan = Grid::from_toml_str(text, "g.toml")
        .unwrap()
        .plan("g.toml", Path::new("e"))
        .unwrap();
    let cmds: Vec<String> = plan
        .cells
        .iter()
        .map(|c| c.train_command().unwrap().join(" "))
        .collect();
    assert_eq!(
        cmds,
        [
            "train --net tollgate --algo ippo --steps 10 --seed 0 --out e/runs/tollgate-ippo-s0",
            "train --net /data/nets/city.net.xml --algo ippo --steps 10 --seed 0 --agents 12 \
             --out e/runs/mine-ippo-s0"
        ]
    );
}

/// The rule of docs/results.md, applied to the training logs committed with it, picks the
/// checkpoints that page reports: IPPO iter-001900, TraCo iter-001250, TraCo-nocaf
/// iter-001200 (checkpoints every 50 iterations).
#[test]
fn the_best_checkpoint_rule_reproduces_docs_results() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/results/fc438ce");
    for (run, iteration) in [
        ("intersection-ippo-s0", 1900),
        ("intersection-traco-s0", 1250),
        ("intersection-traco-nocaf-s0", 1200),
    ] {
        let log = TrainingLog::read(&root.join(run).join("progress.csv")).unwrap();
        assert_eq!(
            log.best_checkpoint_iteration(50),
            Some(iteration),
            "{run}: window {:?}",
            log.best_window()
        );
    }
}

#[test]
fn cell_configs_name_their_algorithm_and_the_folders_made_before_still_match() {
    let plan = plan_of("configs/experiments/traco-vs-ippo-tollgate.toml");
    // Each cell config trains its cell's algorithm on its own, without the cell's `--algo`
    // (the base config, the tollgate's built-in one, names traco).
    assert_eq!(plan.configs.len(), 3, "{:?}", plan.configs);
    for (path, text) in &plan.configs {
        let stem = path.file_stem().unwrap().to_str().unwrap();
        let algorithm = stem.strip_prefix("tollgate-").unwrap();
        let config = RunConfig::from_toml_str(text, stem).unwrap();
        assert_eq!(config.learn.algorithm.as_str(), algorithm, "{text}");
    }
    // The committed folder of commit fa742c7 was made when the cell configs kept the base's
    // `algorithm = "traco"`: its cells are the same trainings and still resume.
    let identity_of = |cell: &str| -> String {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("docs/results/fa742c7/traco-vs-ippo-tollgate/state")
            .join(format!("{cell}.json"));
        let state: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        state["identity"].as_str().unwrap().to_string()
    };
    // The baselines match too: their run folders' config names the old end now, which
    // `eval` ignores (it scores under the reference's end), so their identity leaves it out.
    assert_eq!(plan.cells.iter().filter(|c| c.is_baseline()).count(), 4);
    for c in &plan.cells {
        let was = identity_of(&c.id);
        assert!(
            c.is_same_training(&was),
            "{}: was {was}, now {}",
            c.id,
            c.train_identity()
        );
        if c.is_baseline() {
            continue;
        }
        // TraCo's cell config is the text of then (the base names traco); the others are not.
        assert_eq!(
            was == c.train_identity(),
            c.variant == "traco",
            "{}: was {was}, now {}",
            c.id,
            c.train_identity()
        );
    }
    // Those folders were trained under the old episode end (before commit 7b83058), which
    // the tollgate's built-in config names since its episode end was decided: their state
    // files carry `[end horizon]` (tools/identity_end.py), and so does each cell now. The
    // identity as written then, without the end, matches no cell of now: it cannot tell
    // which end its run trained with.
    for c in plan.cells.iter().filter(|c| !c.is_baseline()) {
        assert!(
            c.train_identity().ends_with(" [end horizon]"),
            "{}",
            c.train_identity()
        );
        let then = identity_of(&c.id).replace(" [end horizon]", "");
        assert!(predates_episode_end(&then), "{then}");
        assert!(!c.is_same_training(&then), "{then}");
        assert!(why_changed(&then).contains("7b83058"));
    }
    // Another seed's training is not this one.
    let ippo_s0 = plan.cell("tollgate-ippo-s0").unwrap();
    assert!(!ippo_s0.is_same_training(&identity_of("tollgate-ippo-s1")));
    assert!(!ippo_s0.is_same_training(&identity_of("tollgate-traco-nocaf-s0")));
}

#[test]
fn every_shipped_grid_plans() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/experiments");
    let mut grids: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    grids.sort();
    assert!(grids.len() >= 7, "{grids:?}");
    for path in grids {
        let file = format!(
            "configs/experiments/{}",
            path.file_name().unwrap().to_str().unwrap()
        );
        let plan = plan_of(&file);
        assert!(
            plan.cells.iter().any(|c| !c.is_baseline()),
            "{file}: no training cell"
        );
        // Every written cell config is a run config this binary accepts.
        for (config, text) in &plan.configs {
            RunConfig::from_toml_str(text, &config.display().to_string())
                .unwrap_or_else(|e| panic!("{file}: {}: {e}", config.display()));
        }
    }
}
