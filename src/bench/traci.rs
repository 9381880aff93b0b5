//! `traco-sumo bench traci`: the TraCI client's steps/s on a fixed sub-lane workload, against
//! SUMO alone on the same net and routes.
//!
//! Workload: a 2 km, 4-lane road (netgenerate grid 2x1), 40 SL2015 vehicles inserted within
//! 4 s, step length 0.1 s. Every step, newly departed vehicles are subscribed to position,
//! speed, angle, lateral lane position and lane index and get speed mode 0 and lane change
//! mode 0; every vehicle gets setAcceleration(±0.5, 0.1) and changeSublane(±0.1). All of it
//! plus simulationStep is one message per step.
//!
//! Both measurements exclude loading the network: the client loop is timed after the
//! connection is up, and SUMO alone is timed as (run of N steps) − (run of 0 steps).

use crate::traci::constants::vehicle_var as vv;
use crate::traci::{simulation, vehicle, Batch, Domain, LaunchOptions, TraciClient, TraciError};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Benchmark settings.
#[derive(Debug, Clone)]
pub struct TraciBenchConfig {
    /// Simulation steps per measurement.
    pub steps: u32,
    /// The SUMO binary (default: `$SUMO_BINARY`, else `sumo`).
    pub sumo_binary: Option<PathBuf>,
    /// How many times each measurement is repeated; the best run is reported.
    pub repeats: u32,
}

impl Default for TraciBenchConfig {
    fn default() -> Self {
        TraciBenchConfig {
            steps: 2000,
            sumo_binary: None,
            repeats: 3,
        }
    }
}

/// What the benchmark measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TraciBenchResult {
    pub steps: u32,
    pub repeats: u32,
    /// Best steps/s of our client driving SUMO.
    pub client_steps_per_s: f64,
    /// Every client run, steps/s.
    pub client_runs: Vec<f64>,
    /// Best steps/s of our client with it and its SUMO pinned to one core (strict
    /// request/reply: only one side works at a time, and on an idle machine a wake-up on
    /// the other core costs more than sharing one).
    pub client_one_core_steps_per_s: f64,
    /// Every pinned client run, steps/s (empty where affinity could not be set).
    pub client_one_core_runs: Vec<f64>,
    /// Best steps/s of SUMO alone (no client).
    pub sumo_alone_steps_per_s: f64,
    /// Every SUMO-alone run, steps/s.
    pub sumo_alone_runs: Vec<f64>,
    /// client / SUMO alone.
    pub ratio: f64,
    /// Vehicle-steps controlled in the last client run (sanity: the workload really ran).
    pub controlled_vehicle_steps: u64,
    pub sumo_version: String,
}

/// Errors of the benchmark.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error(transparent)]
    Traci(#[from] TraciError),
    #[error("benchmark setup failed: {0}")]
    Setup(String),
}

/// The generated scenario files.
struct Workload {
    dir: tempfile::TempDir,
}

impl Workload {
    fn create() -> Result<Workload, BenchError> {
        let dir = tempfile::tempdir().map_err(|e| BenchError::Setup(format!("tempdir: {e}")))?;
        let out = Command::new("netgenerate")
            .args(["--grid", "--grid.x-number", "2", "--grid.y-number", "1"])
            .args([
                "--grid.length",
                "2000",
                "--default.lanenumber",
                "4",
                "--default.speed",
                "20",
            ])
            .arg("-o")
            .arg(dir.path().join("net.net.xml"))
            .output()
            .map_err(|e| {
                BenchError::Setup(format!(
                    "netgenerate: {e} (install SUMO with `bash tools/setup.sh`)"
                ))
            })?;
        if !out.status.success() {
            return Err(BenchError::Setup(format!(
                "netgenerate failed: {}",
                String::from_utf8_lossy(&out.stderr)
            )));
        }
        let routes = r#"<routes>
    <vType id="t" length="4.5" width="1.8" maxSpeed="20" accel="3" decel="5" lcModel="SL2015" latAlignment="arbitrary" maxSpeedLat="1.5"/>
    <route id="r" edges="A0B0"/>
    <flow id="f" type="t" route="r" begin="0" end="4" number="40" departLane="random" departPos="random_free" departSpeed="10"/>
</routes>
"#;
        std::fs::write(dir.path().join("routes.rou.xml"), routes)
            .map_err(|e| BenchError::Setup(format!("routes file: {e}")))?;
        Ok(Workload { dir })
    }

    fn path(&self, name: &str) -> String {
        self.dir.path().join(name).display().to_string()
    }

    fn sumo_args(&self) -> Vec<String> {
        [
            "-n",
            &self.path("net.net.xml"),
            "-r",
            &self.path("routes.rou.xml"),
            "--step-length",
            "0.1",
            "--lateral-resolution",
            "0.8",
            "--time-to-teleport",
            "-1",
            "--collision.action",
            "warn",
            "--no-step-log",
            "--no-warnings",
            "--seed",
            "42",
            "-X",
            "never",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect()
    }
}

/// Runs the whole benchmark (client runs, then SUMO-alone runs).
pub fn run(config: &TraciBenchConfig) -> Result<TraciBenchResult, BenchError> {
    let workload = Workload::create()?;
    // A current-thread runtime: no thread hops between the socket and the step loop.
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .map_err(|e| BenchError::Setup(format!("tokio runtime: {e}")))?;
    let repeats = config.repeats.max(1);
    let mut client_runs = Vec::new();
    let mut controlled = 0;
    let mut sumo_version = String::new();
    for _ in 0..repeats {
        let (elapsed, vehicle_steps, version) = runtime.block_on(client_run(&workload, config))?;
        client_runs.push(config.steps as f64 / elapsed.as_secs_f64());
        controlled = vehicle_steps;
        sumo_version = version;
    }
    // The same client runs with this thread (and so the SUMO it starts) on CPU 0.
    let mut client_one_core_runs = Vec::new();
    if let Some(previous) = pin_to_cpu0() {
        for _ in 0..repeats {
            let run = runtime.block_on(client_run(&workload, config));
            match run {
                Ok((elapsed, _, _)) => {
                    client_one_core_runs.push(config.steps as f64 / elapsed.as_secs_f64())
                }
                Err(e) => {
                    restore_affinity(&previous);
                    return Err(e);
                }
            }
        }
        restore_affinity(&previous);
    }
    let mut sumo_alone_runs = Vec::new();
    for _ in 0..repeats {
        let elapsed = sumo_alone_run(&workload, config)?;
        sumo_alone_runs.push(config.steps as f64 / elapsed.as_secs_f64());
    }
    let best = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
    let client = best(&client_runs);
    let alone = best(&sumo_alone_runs);
    Ok(TraciBenchResult {
        steps: config.steps,
        repeats,
        client_steps_per_s: client,
        client_runs,
        client_one_core_steps_per_s: best(&client_one_core_runs),
        client_one_core_runs,
        sumo_alone_steps_per_s: alone,
        sumo_alone_runs,
        ratio: if alone > 0.0 { client / alone } else { 0.0 },
        controlled_vehicle_steps: controlled,
        sumo_version,
    })
}

/// One client run: returns the step loop's duration, the vehicle-steps controlled and SUMO's
/// version string.
async fn client_run(
    workload: &Workload,
    config: &TraciBenchConfig,
) -> Result<(Duration, u64, String), BenchError> {
    let options = LaunchOptions {
        binary: config.sumo_binary.clone(),
        ..LaunchOptions::new(workload.sumo_args())
    };
    let mut client = TraciClient::launch(&options).await?;
    let version = client.version().server.clone();
    let mut batch = Batch::new();
    batch.simulation_subscribe(&[simulation::DEPARTED_IDS.id, simulation::ARRIVED_IDS.id]);
    client.execute(&mut batch).await?.check()?;

    const VEHICLE_VARS: [u8; 5] = [
        vv::POSITION,
        vv::SPEED,
        vv::ANGLE,
        vv::LATERAL_LANE_POSITION,
        vv::LANE_INDEX,
    ];
    let mut active: Vec<String> = Vec::new();
    let mut departed: Vec<String> = Vec::new();
    let mut arrived: Vec<String> = Vec::new();
    let mut vehicle_steps = 0u64;
    let start = Instant::now();
    for step in 0..config.steps {
        batch.clear();
        let store = client.subscriptions();
        departed.clear();
        arrived.clear();
        if let Some(ids) = store.get(simulation::DEPARTED_IDS, "")? {
            departed = ids;
        }
        if let Some(ids) = store.get(simulation::ARRIVED_IDS, "")? {
            arrived = ids;
        }
        if !arrived.is_empty() {
            active.retain(|id| !arrived.contains(id));
        }
        for id in &departed {
            batch.subscribe(Domain::Vehicle, id, &VEHICLE_VARS);
            batch.vehicle_set_speed_mode(id, 0);
            batch.vehicle_set_lane_change_mode(id, 0);
        }
        active.append(&mut departed);
        let lateral = if (step / 50) % 2 == 0 { 0.1 } else { -0.1 };
        for id in &active {
            // A vehicle subscribed in this very batch has no speed yet: it departed at 10 m/s.
            let speed = store.get(vehicle::SPEED, id)?.unwrap_or(10.0);
            let accel = if speed < 15.0 { 0.5 } else { -0.5 };
            batch.vehicle_set_acceleration(id, accel, 0.1);
            batch.vehicle_change_sublane(id, lateral);
        }
        vehicle_steps += active.len() as u64;
        batch.simulation_step();
        client.execute(&mut batch).await?.check()?;
    }
    let elapsed = start.elapsed();
    client.close().await?;
    Ok((elapsed, vehicle_steps, version))
}

/// SUMO alone: wall time of `steps` steps minus wall time of 0 steps (loading), best of both.
fn sumo_alone_run(workload: &Workload, config: &TraciBenchConfig) -> Result<Duration, BenchError> {
    let binary = LaunchOptions {
        binary: config.sumo_binary.clone(),
        ..LaunchOptions::default()
    }
    .resolved_binary();
    let binary = crate::traci::launch::find_binary(&binary)?;
    let end = config.steps as f64 * 0.1;
    let full = time_sumo(&binary, workload, end)?;
    let load = time_sumo(&binary, workload, 0.0)?;
    Ok(full.saturating_sub(load))
}

fn time_sumo(binary: &Path, workload: &Workload, end: f64) -> Result<Duration, BenchError> {
    let start = Instant::now();
    let status = Command::new(binary)
        .args(workload.sumo_args())
        .args(["--end", &format!("{end:.1}")])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .map_err(|e| BenchError::Setup(format!("running {}: {e}", binary.display())))?;
    if !status.success() {
        return Err(BenchError::Setup(format!(
            "{} exited with {status}",
            binary.display()
        )));
    }
    Ok(start.elapsed())
}

/// Pins the calling thread to CPU 0 and returns its previous CPU set (None if the kernel
/// refused). Children started from this thread inherit the pin.
fn pin_to_cpu0() -> Option<libc::cpu_set_t> {
    // SAFETY: cpu_set_t is plain data; sched_{get,set}affinity(0, ..) act on this thread
    // with a correctly sized set.
    unsafe {
        let mut previous: libc::cpu_set_t = std::mem::zeroed();
        let size = std::mem::size_of::<libc::cpu_set_t>();
        if libc::sched_getaffinity(0, size, &mut previous) != 0 {
            return None;
        }
        let mut one: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(0, &mut one);
        if libc::sched_setaffinity(0, size, &one) != 0 {
            return None;
        }
        Some(previous)
    }
}

fn restore_affinity(previous: &libc::cpu_set_t) {
    // SAFETY: as in pin_to_cpu0; `previous` came from sched_getaffinity.
    unsafe {
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), previous);
    }
}
