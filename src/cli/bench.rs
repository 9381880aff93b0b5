//! `traco-sumo bench`: performance measurements against a baseline measured in the same run.

use super::{bench_train, net_arg};
use clap::{Args, Subcommand};
use std::path::PathBuf;
use traco_sumo::bench::env::{self, BenchPolicy, BenchSchedule, EnvBenchConfig};
use traco_sumo::bench::traci::{self, TraciBenchConfig};

/// Run a benchmark.
#[derive(Debug, Args)]
pub struct Bench {
    #[command(subcommand)]
    pub which: Which,
}

#[derive(Debug, Subcommand)]
pub enum Which {
    /// Environment steps/s on K SUMO instances, and where the time goes (per instance).
    Env {
        /// The network: a bundled scenario's name or any .net.xml file.
        #[arg(long, default_value = "tollgate")]
        net: PathBuf,
        /// SUMO instances stepped concurrently.
        #[arg(long, default_value_t = 1)]
        envs: usize,
        /// Steps per instance.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Agents per instance (default: the scenario's).
        #[arg(long)]
        num_agents: Option<usize>,
        /// SUMO binary (default: $SUMO_BINARY, else `sumo`).
        #[arg(long)]
        sumo_binary: Option<PathBuf>,
        /// Actions: `random` (many agents leave the road) or `straight` (gentle
        /// acceleration to 3 m/s, no lateral motion: more agents stay alive).
        #[arg(long, default_value_t = BenchPolicy::Random)]
        policy: BenchPolicy,
        /// `lockstep` (`VecEnv::step`: all instances step together, for batched inference) or
        /// `pipelined` (each instance's next step goes out as soon as its reply is processed).
        #[arg(long, default_value_t = BenchSchedule::Lockstep)]
        schedule: BenchSchedule,
    },
    /// TraCI client steps/s on a 40-vehicle sub-lane workload vs SUMO alone.
    Traci {
        /// Simulation steps per measurement.
        #[arg(long, default_value_t = 2000)]
        steps: u32,
        /// SUMO binary (default: $SUMO_BINARY, else `sumo`).
        #[arg(long)]
        sumo_binary: Option<PathBuf>,
        /// Repetitions of each measurement; the best is reported.
        #[arg(long, default_value_t = 3)]
        repeats: u32,
    },
    /// Agent steps/s of training with learning included, sampling vs update time, and the
    /// projected time for 1 M environment steps.
    Train(bench_train::BenchTrainArgs),
}

pub fn run(bench: Bench) -> anyhow::Result<()> {
    match bench.which {
        Which::Train(args) => bench_train::run_bench_train(args),
        Which::Env {
            net,
            envs,
            steps,
            num_agents,
            sumo_binary,
            policy,
            schedule,
        } => {
            let net = net_arg::net_file(&net)?;
            eprintln!(
                "bench env: {} x {envs} instance(s) x {steps} steps, {policy} actions, {schedule}",
                net.display()
            );
            let r = env::run(&EnvBenchConfig {
                net,
                envs,
                steps,
                num_agents,
                sumo_binary,
                policy,
                schedule,
            })?;
            println!(
                "env: {:.0} env steps/s, {:.0} agent steps/s ({} instance(s), {policy} actions, {:.1} of {} agents alive on average, {} steps each); time: SUMO+TraCI {:.0}%, observations {:.0}%, rest {:.0}%",
                r.env_steps_per_s,
                r.agent_steps_per_s,
                r.envs,
                r.mean_agents,
                r.num_agents,
                r.steps,
                100.0 * r.sumo_share,
                100.0 * r.observation_share,
                100.0 * r.rest_share
            );
            let opt = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.0}"));
            println!(
                "  {schedule}, per vector step: wall {:.0} us, concurrency {:.2}; env thread CPU {} us, waiting for a CPU {} us",
                r.wall_us_per_vec_step,
                r.concurrency,
                opt(r.env_thread_cpu_us),
                opt(r.env_thread_runqueue_us)
            );
            for (k, s) in r.per_instance.iter().enumerate() {
                println!(
                    "  instance {k} per step: round trip {:.0} us (SUMO CPU {} us, SUMO waiting for a CPU {} us), observations {:.0} us, rest {:.0} us",
                    s.sumo_round_trip_us,
                    opt(s.sumo_cpu_us),
                    opt(s.sumo_runqueue_us),
                    s.observation_us,
                    s.rest_us
                );
            }
            println!(
                "{}",
                serde_json::to_string(&serde_json::json!({ "bench": "env", "result": r }))?
            );
            Ok(())
        }
        Which::Traci {
            steps,
            sumo_binary,
            repeats,
        } => {
            let config = TraciBenchConfig {
                steps,
                sumo_binary,
                repeats,
            };
            eprintln!(
                "bench traci: {steps} steps x {repeats} runs of our client, then of SUMO alone (same net and routes, loading excluded)"
            );
            let r = traci::run(&config)?;
            println!(
                "traci client: {:.0} steps/s ({:.0} with client and SUMO on one core), SUMO alone: {:.0} steps/s, ratio {:.2} ({}, {} steps, best of {}, {} vehicle-steps controlled)",
                r.client_steps_per_s,
                r.client_one_core_steps_per_s,
                r.sumo_alone_steps_per_s,
                r.ratio,
                r.sumo_version,
                r.steps,
                r.repeats,
                r.controlled_vehicle_steps
            );
            println!(
                "{}",
                serde_json::to_string(&serde_json::json!({ "bench": "traci", "result": r }))?
            );
            Ok(())
        }
    }
}
