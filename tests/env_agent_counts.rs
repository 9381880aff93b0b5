//! Agent counts above and below the scenario's default (generalisation sweeps,
//! `eval --agents 10,20,30,40`), and a clear error above the number of spawn slots.

use std::collections::BTreeMap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use traco_sumo::env::api::{Action, AgentId, ParallelEnv};
use traco_sumo::env::factory::{build_envs, EnvSource, EnvSpec};
use traco_sumo::env::sumo::{SumoEnv, SumoEnvConfig};
use traco_sumo::env::EnvError;
use traco_sumo::scenario::Scenario;

const TOLLGATE: &str = "sumo_nets/tollgate.net.xml";

/// Resets with `n` agents and steps; the population never exceeds `n`, and the reset
/// spawns exactly `n` (the tollgate has no parking constraint).
fn run_with(n: usize, steps: usize) {
    let mut c = SumoEnvConfig::for_net(TOLLGATE);
    c.num_agents = Some(n);
    let mut env = SumoEnv::new(c).unwrap();
    let (obs, _) = env.reset(3).unwrap();
    assert_eq!(obs.len(), n, "reset with num_agents = {n}");
    let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
    let mut spawned = n;
    for _ in 0..steps {
        let before: Vec<AgentId> = env.agents();
        let actions: BTreeMap<AgentId, Action> = before
            .iter()
            .map(|id| {
                (
                    id.clone(),
                    [rng.gen_range(-0.2..=1.0), rng.gen_range(-0.3..=0.3)],
                )
            })
            .collect();
        let r = env.step(&actions).unwrap();
        spawned += r
            .observations
            .keys()
            .filter(|id| !actions.contains_key(*id))
            .count();
        let present = env.agents().len() + env.core().num_lingering();
        assert!(
            present <= n,
            "{present} agents in the scene with num_agents = {n}"
        );
    }
    assert!(spawned > n, "no respawn happened with num_agents = {n}");
}

#[test]
fn counts_below_and_above_the_scenario_default_run() {
    let scenario = Scenario::load(TOLLGATE.as_ref(), None).unwrap();
    assert_eq!(scenario.agents, 40);
    // 42 slots: above the default up to every slot filled.
    assert!(
        scenario.slot_count() > 40,
        "{} slots",
        scenario.slot_count()
    );
    run_with(10, 120);
    run_with(scenario.slot_count(), 120);
}

#[test]
fn more_agents_than_slots_is_a_clear_error() {
    let slots = Scenario::load(TOLLGATE.as_ref(), None)
        .unwrap()
        .slot_count();
    let mut c = SumoEnvConfig::for_net(TOLLGATE);
    c.num_agents = Some(slots + 1);
    let err = SumoEnv::new(c).unwrap_err();
    assert!(
        matches!(err, EnvError::NotEnoughSpawnSlots { requested, available }
            if requested == slots + 1 && available == slots),
        "{err:?}"
    );
    let msg = err.to_string();
    assert!(
        msg.contains(&format!("{} agents requested", slots + 1)),
        "{msg}"
    );
    assert!(msg.contains(&format!("{slots} slots")), "{msg}");

    // The path `eval --agents N` takes: the factory reports it before any SUMO starts.
    let spec = EnvSpec {
        source: EnvSource::Sumo {
            net: TOLLGATE.into(),
            scenario: None,
        },
        agents: Some(slots + 1),
        horizon: None,
        reward: Default::default(),
        lidar_frames: None,
        end_at_horizon: false,
        seed: 0,
    };
    let err = build_envs(&spec, 1).unwrap_err().to_string();
    assert!(err.contains("agents requested"), "{err}");

    let mut c = SumoEnvConfig::for_net(TOLLGATE);
    c.num_agents = Some(0);
    let err = SumoEnv::new(c).unwrap_err().to_string();
    assert!(
        err.contains("num_agents") && err.contains("at least 1"),
        "{err}"
    );
}
