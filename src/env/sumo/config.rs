//! [`SumoEnvConfig`]: what a SUMO-backed environment runs (TOML-able, every field optional).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::env::neighbourhood::DEFAULT_NEIGHBOUR_RADIUS;
use crate::env::reward::RewardOverrides;

fn default_net() -> PathBuf {
    PathBuf::from("sumo_nets/tollgate.net.xml")
}
fn default_radius() -> f64 {
    DEFAULT_NEIGHBOUR_RADIUS
}
fn default_accel() -> f64 {
    2.6
}
fn default_decel() -> f64 {
    4.5
}
fn default_max_speed_lat() -> f64 {
    1.0
}
fn default_agent_steps() -> u64 {
    1000
}
fn default_delay_done() -> u32 {
    25
}
fn default_lidar_frames() -> usize {
    1
}
fn default_true() -> bool {
    true
}
fn default_timeout() -> f64 {
    10.0
}

/// Configuration of one [`SumoEnv`](super::SumoEnv).
///
/// ```
/// let c: traco_sumo::env::sumo::SumoEnvConfig =
///     toml::from_str("net = 'sumo_nets/intersection.net.xml'\nnum_agents = 4").unwrap();
/// assert_eq!(c.neighbour_radius, 40.0);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SumoEnvConfig {
    /// The SUMO network (`.net.xml`). One of the four generated scenarios gets its built-in
    /// scenario config, any other network a generic scenario (fringe spawns).
    #[serde(default = "default_net")]
    pub net: PathBuf,
    /// A scenario config (TOML `ScenarioSpec`) that replaces the built-in one.
    #[serde(default)]
    pub scenario_config: Option<PathBuf>,
    /// The additional file with the agents' vType; `None` = the net's sibling
    /// `<stem>.add.xml`, or, if there is none, one written from the scenario's vehicle type.
    #[serde(default)]
    pub additional: Option<PathBuf>,
    /// Overrides the scenario's agent count (20 bottleneck, 40 tollgate, 10 parking, 30
    /// intersection).
    #[serde(default)]
    pub num_agents: Option<usize>,
    /// Overrides the scenario's episode horizon in steps (1000 in the reference); respawns
    /// stop at the horizon.
    #[serde(default)]
    pub horizon: Option<u32>,
    /// Default seed of SUMO's own RNG (`--seed`); `reset(seed)` draws the spawns from `seed`.
    #[serde(default)]
    pub sumo_seed: u64,
    /// The SUMO binary; `None` = `$SUMO_BINARY`, else `sumo`.
    #[serde(default)]
    pub sumo_binary: Option<PathBuf>,
    /// Extra SUMO arguments appended to the fixed ones (e.g. `["--fcd-output", "f.xml"]`).
    /// They are the same for every episode: a reset that reuses the process (TraCI `load`)
    /// restarts an output file named here; see [`SumoCore::set_episode_args`](super::SumoCore::set_episode_args).
    #[serde(default)]
    pub extra_sumo_args: Vec<String>,
    /// Run `sumo-gui` instead of `sumo` (with `--start --quit-on-end`; the binary is
    /// `sumo_binary`, else `$SUMO_BINARY`, else `sumo-gui`). Needs an X display.
    #[serde(default)]
    pub gui: bool,
    /// Neighbourhood radius reported in the infos, metres.
    #[serde(default = "default_radius")]
    pub neighbour_radius: f64,
    /// Acceleration at longitudinal action +1, m/s² (SUMO's passenger default).
    #[serde(default = "default_accel")]
    pub max_acceleration: f64,
    /// Deceleration at longitudinal action -1, m/s² (SUMO's passenger default).
    #[serde(default = "default_decel")]
    pub max_deceleration: f64,
    /// Lateral speed at lateral action ±1, m/s (SUMO's default maxSpeedLat).
    #[serde(default = "default_max_speed_lat")]
    pub max_lateral_speed: f64,
    /// Per-agent step limit (a truncation).
    #[serde(default = "default_agent_steps")]
    pub max_agent_steps: u64,
    /// Truncate every agent still driving at the horizon (the rule before 2026-12-22). By
    /// default, as in the reference (MetaDrive's multi-agent envs), respawns stop at the
    /// horizon and the agents on the road drive on until they finish or reach
    /// `max_agent_steps` (the episode is cut at 5 horizons).
    #[serde(default)]
    pub end_at_horizon: bool,
    /// Steps a crashed / out-of-road agent stands still before it is removed.
    #[serde(default = "default_delay_done")]
    pub delay_done_steps: u32,
    /// New agents replace finished ones until the horizon.
    #[serde(default = "default_true")]
    pub respawn: bool,
    /// Bound on one TraCI round trip, seconds: a hung SUMO counts as lost after it.
    #[serde(default = "default_timeout")]
    pub traci_timeout_s: f64,
    /// Changes to the scenario's reward (none: the reference's).
    #[serde(default)]
    pub reward: RewardOverrides,
    /// Lidar scans per observation: 1 (the reference) or up to 8, the current scan plus the
    /// previous steps', appended at the end of the observation (a newborn's history repeats
    /// its first scan). Beyond the reference: one scan cannot tell a standing car from one
    /// coming at the ego.
    #[serde(default = "default_lidar_frames")]
    pub lidar_frames: usize,
}

impl Default for SumoEnvConfig {
    fn default() -> Self {
        toml::from_str("").expect("every field has a default")
    }
}

impl SumoEnvConfig {
    /// The default config for `net`.
    pub fn for_net(net: impl Into<PathBuf>) -> Self {
        SumoEnvConfig {
            net: net.into(),
            ..Self::default()
        }
    }
}
