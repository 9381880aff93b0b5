//! Reset reuses the running SUMO (TraCI `load`) and falls back to a new SUMO process when
//! `load` fails, here because SUMO was killed between two episodes.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use traco_sumo::env::api::{Action, AgentId, ParallelEnv};
use traco_sumo::env::sumo::{SumoEnv, SumoEnvConfig};

fn straight(env: &SumoEnv) -> BTreeMap<AgentId, Action> {
    env.agents()
        .into_iter()
        .map(|id| (id, [0.3, 0.0]))
        .collect()
}

/// True once the process is gone or a zombie (it can no longer answer on its socket).
fn is_dead(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/status")) {
        Err(_) => true,
        Ok(s) => s
            .lines()
            .find(|l| l.starts_with("State:"))
            .is_some_and(|l| l.contains('Z') || l.contains('X')),
    }
}

fn config() -> SumoEnvConfig {
    let mut c = SumoEnvConfig::for_net("sumo_nets/bottleneck.net.xml");
    c.num_agents = Some(6);
    c.traci_timeout_s = 5.0;
    c
}

#[test]
fn reset_reuses_the_running_sumo() {
    let mut env = SumoEnv::new(config()).unwrap();
    env.reset(1).unwrap();
    let pid = env.sumo_pid().expect("SUMO runs");
    for _ in 0..10 {
        let a = straight(&env);
        env.step(&a).unwrap();
    }
    let (obs, _) = env.reset(2).unwrap();
    assert_eq!(obs.len(), 6);
    assert_eq!(
        env.sumo_pid(),
        Some(pid),
        "reset started a new SUMO instead of `load`"
    );
    // The reloaded simulation is a fresh one: the new agents step normally.
    let a = straight(&env);
    let r = env.step(&a).unwrap();
    assert_eq!(r.rewards.len(), 6);
}

#[test]
fn reset_relaunches_sumo_when_load_fails() {
    let mut env = SumoEnv::new(config()).unwrap();
    let (first, _) = env.reset(1).unwrap();
    for _ in 0..10 {
        let a = straight(&env);
        env.step(&a).unwrap();
    }
    let pid = env.sumo_pid().expect("SUMO runs");
    let killed = std::process::Command::new("kill")
        .args(["-9", &pid.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let t = Instant::now();
    while !is_dead(pid) {
        assert!(
            t.elapsed() < Duration::from_secs(5),
            "SUMO {pid} did not die"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // `load` on the dead connection fails; reset starts a new SUMO and the episode is the
    // same as on a fresh environment with the same seed.
    let (obs, _) = env.reset(1).unwrap();
    let new_pid = env.sumo_pid().expect("a new SUMO runs");
    assert_ne!(new_pid, pid);
    assert_eq!(
        obs, first,
        "the relaunched episode differs from the first with seed 1"
    );
    for _ in 0..10 {
        let a = straight(&env);
        let r = env.step(&a).unwrap();
        assert!(
            r.infos.values().all(|i| i.outcome.is_none()),
            "{:?}",
            r.infos
        );
    }
}
