//! Diagnostic: the deterministic policy's mean actions (before the clip to [-1, 1]) over one
//! evaluation episode, split by where the agent is (approach lane, junction, exit):
//! `cargo run --release --example action_means -- RUN [SEED]`.
use std::collections::BTreeMap;
use std::path::Path;

use traco_sumo::env::api::AgentId;
use traco_sumo::env::sumo::SumoEnv;
use traco_sumo::learn::collector::EpisodeObserver;
use traco_sumo::learn::eval::evaluate_checkpoint;
use traco_sumo::learn::run::RunConfig;
use traco_sumo::learn::ActMode;
use traco_sumo::learn::Decision;

#[derive(Default)]
struct Means {
    by_place: BTreeMap<&'static str, Vec<[f32; 2]>>,
    log_std: [f32; 2],
}

impl EpisodeObserver<SumoEnv> for Means {
    fn before_step(
        &mut self,
        env: &mut SumoEnv,
        acting: &[AgentId],
        decisions: &[Decision],
    ) -> traco_sumo::learn::collector::ObserverResult {
        for (id, d) in acting.iter().zip(decisions) {
            let Some(a) = env.core().agent(id) else {
                continue;
            };
            let place = if a.on_internal {
                "junction"
            } else if a.road_id.ends_with("_in") {
                "approach"
            } else {
                "exit"
            };
            self.by_place.entry(place).or_default().push(d.dist.mean);
            self.log_std = d.dist.log_std;
        }
        Ok(())
    }
}

fn q(v: &mut [f32], p: f64) -> f32 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[((v.len() - 1) as f64 * p) as usize]
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let run = Path::new(&args[1]);
    let seed: u64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(1_000_000);
    let config = RunConfig::from_file(&run.join("config.toml")).unwrap();
    let spec = config.env_spec();
    let env_config = traco_sumo::env::factory::sumo_config(&spec).unwrap();
    let mut env = SumoEnv::new(env_config).unwrap();
    let mut m = Means::default();
    let ckpt = run.join("checkpoints/last.ckpt");
    evaluate_checkpoint(
        &mut env,
        &ckpt,
        None,
        1,
        seed,
        ActMode::Deterministic,
        &mut m,
    )
    .unwrap();
    println!(
        "log_std {:?} (std {:.3}, {:.3})",
        m.log_std,
        m.log_std[0].exp(),
        m.log_std[1].exp()
    );
    for (place, v) in &m.by_place {
        for dim in 0..2 {
            let mut x: Vec<f32> = v.iter().map(|a| a[dim]).collect();
            let n = x.len() as f32;
            let above = x.iter().filter(|&&a| a > 1.0).count() as f32 / n;
            let below = x.iter().filter(|&&a| a < 0.0).count() as f32 / n;
            println!(
                "{place:9} dim {dim}: n {} p10 {:.2} p50 {:.2} p90 {:.2} | share > 1: {above:.2}, < 0: {below:.2}",
                x.len(), q(&mut x, 0.1), q(&mut x, 0.5), q(&mut x, 0.9)
            );
        }
    }
}
