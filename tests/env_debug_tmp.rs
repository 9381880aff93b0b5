use std::collections::BTreeMap;
use traco_sumo::env::api::ParallelEnv;
use traco_sumo::env::sumo::{SumoEnv, SumoEnvConfig};
#[test]
fn dbg() {
    let mut c = SumoEnvConfig::for_net("sumo_nets/tollgate.net.xml"); c.num_agents = Some(1); let mut env = SumoEnv::new(c).unwrap();
    let (obs, _) = env.reset(1).unwrap();
    let a: BTreeMap<_, _> = obs.keys().map(|id| (id.clone(), [0.5f32, 0.0])).collect();
    let r = env.step(&a).unwrap();
    let id = obs.keys().next().unwrap();
    eprintln!("{:?} {:?}", r.infos.get(id), r.rewards.get(id));
    eprintln!("{:?}", env.core().agent(id));
}
