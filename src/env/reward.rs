//! The per-agent, per-step reward (the reference's, see SCENARIOS.md):
//!
//! - driving: `1.0 x progress (m along the route since the last step) + 0.1 x speed / 22.2`;
//! - a terminal outcome *replaces* it: success +10, crash -10, out of road -10 (a toll
//!   violation is out of road);
//! - tollgate: the speed term is 0, and inside the toll block above the toll speed limit the
//!   reward is `-0.5 x speed / max speed` instead of the driving term.
//!
//! Truncations (horizon, simulator lost) keep the driving reward: they are not terminal.
//!
//! Not the reference's, off by default: `junction_standstill_penalty` is subtracted from the
//! driving term for every step an agent stands (below `standstill_speed`) inside a junction
//! (on an internal lane). The reference's reward charges a car that blocks the junction for
//! good nothing but the progress it does not make, and trained policies of every learner
//! gridlock the intersection in some seeds (docs/results.md, "the gridlock is every learner's").

use serde::{Deserialize, Serialize};

use crate::env::api::Outcome;
use crate::env::error::EnvError;
use crate::scenario::ScenarioKind;

/// The tollgate's speed rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TollRewardConfig {
    /// Speed limit inside the toll block, m/s. MetaDrive's toll lanes use 3 m/s.
    pub speed_limit: f64,
    /// Speed that the penalty is scaled by, m/s (the vehicle's top speed).
    pub max_speed: f64,
    /// Penalty weight (0.5).
    pub overspeed_penalty: f64,
}

impl Default for TollRewardConfig {
    fn default() -> Self {
        TollRewardConfig {
            speed_limit: 3.0,
            max_speed: 22.2,
            overspeed_penalty: 0.5,
        }
    }
}

/// Weights and terminal values of the reward.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RewardConfig {
    /// Reward per metre of progress (1.0).
    pub driving_weight: f64,
    /// Weight of the speed term (0.1; 0 in the tollgate).
    pub speed_weight: f64,
    /// Speed that the speed term is scaled by, m/s (22.2).
    pub speed_scale: f64,
    /// Reward on success (+10).
    pub success_reward: f64,
    /// Penalty on a crash, subtracted (10).
    pub crash_penalty: f64,
    /// Penalty on leaving the road or violating the toll rule, subtracted (10).
    pub out_of_road_penalty: f64,
    /// The tollgate's speed rule, if any.
    pub toll: Option<TollRewardConfig>,
    /// Penalty per step for standing inside a junction, subtracted (0: the reference's).
    #[serde(default)]
    pub junction_standstill_penalty: f64,
    /// Below this speed, m/s, an agent stands (for the penalty above; 0.5).
    #[serde(default = "default_standstill_speed")]
    pub standstill_speed: f64,
}

fn default_standstill_speed() -> f64 {
    0.5
}

impl Default for RewardConfig {
    fn default() -> Self {
        RewardConfig {
            driving_weight: 1.0,
            speed_weight: 0.1,
            speed_scale: 22.2,
            success_reward: 10.0,
            crash_penalty: 10.0,
            out_of_road_penalty: 10.0,
            toll: None,
            junction_standstill_penalty: 0.0,
            standstill_speed: default_standstill_speed(),
        }
    }
}

impl RewardConfig {
    /// The reference reward of a scenario.
    pub fn for_scenario(kind: ScenarioKind) -> Self {
        match kind {
            ScenarioKind::Tollgate => RewardConfig {
                speed_weight: 0.0,
                toll: Some(TollRewardConfig::default()),
                ..RewardConfig::default()
            },
            _ => RewardConfig::default(),
        }
    }
}

/// Changes to a scenario's reward (`[env.reward]` in a run config): each key set replaces
/// that value of the scenario's [`RewardConfig`]; unset keys keep the reference's.
///
/// ```
/// let o: traco_sumo::env::reward::RewardOverrides = toml::from_str("crash_penalty = 30").unwrap();
/// let mut r = traco_sumo::env::reward::RewardConfig::default();
/// o.apply(&mut r).unwrap();
/// assert_eq!((r.crash_penalty, r.success_reward), (30.0, 10.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardOverrides {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub driving_weight: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub speed_weight: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub success_reward: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crash_penalty: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub out_of_road_penalty: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub junction_standstill_penalty: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub standstill_speed: Option<f64>,
}

impl RewardOverrides {
    /// No key set: the scenario's reward as it is.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }

    /// Replaces the values set here; every one must be a finite number >= 0 (penalties are
    /// subtracted, so a negative one would be a reward).
    pub fn apply(&self, reward: &mut RewardConfig) -> Result<(), EnvError> {
        let fields = [
            (
                "reward.driving_weight",
                self.driving_weight,
                &mut reward.driving_weight,
            ),
            (
                "reward.speed_weight",
                self.speed_weight,
                &mut reward.speed_weight,
            ),
            (
                "reward.success_reward",
                self.success_reward,
                &mut reward.success_reward,
            ),
            (
                "reward.crash_penalty",
                self.crash_penalty,
                &mut reward.crash_penalty,
            ),
            (
                "reward.out_of_road_penalty",
                self.out_of_road_penalty,
                &mut reward.out_of_road_penalty,
            ),
            (
                "reward.junction_standstill_penalty",
                self.junction_standstill_penalty,
                &mut reward.junction_standstill_penalty,
            ),
            (
                "reward.standstill_speed",
                self.standstill_speed,
                &mut reward.standstill_speed,
            ),
        ];
        for (field, value, target) in fields {
            if let Some(v) = value {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(EnvError::config(field, v, "must be a finite number >= 0"));
                }
                *target = v;
            }
        }
        Ok(())
    }
}

/// What the reward of one step is computed from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RewardInputs {
    /// Metres along the route since the last step (negative when going backwards).
    pub progress: f64,
    /// Speed now, m/s.
    pub speed: f64,
    /// The agent is inside the toll block.
    pub in_toll_block: bool,
    /// The agent is inside a junction (on one of its internal lanes).
    pub in_junction: bool,
}

/// Non-finite inputs (SUMO's INVALID, NaN) count as 0 so that the reward stays finite.
fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() && x.abs() < 1.0e9 {
        x
    } else {
        0.0
    }
}

/// The reward of one agent for one step, given the outcome decided in that step (if any).
pub fn step_reward(config: &RewardConfig, inputs: &RewardInputs, outcome: Option<Outcome>) -> f32 {
    match outcome {
        Some(Outcome::Success) => return config.success_reward as f32,
        Some(Outcome::Crash) => return -config.crash_penalty as f32,
        Some(Outcome::OutOfRoad | Outcome::TollViolation) => {
            return -config.out_of_road_penalty as f32
        }
        Some(Outcome::Horizon | Outcome::SimulatorLost) | None => {}
    }
    let progress = finite_or_zero(inputs.progress);
    let speed = finite_or_zero(inputs.speed);
    let driving = config.driving_weight * progress;
    let r = match config.toll {
        Some(toll) if inputs.in_toll_block => {
            if speed > toll.speed_limit {
                -toll.overspeed_penalty * speed / toll.max_speed
            } else {
                driving
            }
        }
        _ => driving + config.speed_weight * speed / config.speed_scale,
    };
    let standing_in_junction = inputs.in_junction && speed < config.standstill_speed;
    let r = if standing_in_junction {
        r - config.junction_standstill_penalty
    } else {
        r
    };
    r as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs(progress: f64, speed: f64, in_toll_block: bool) -> RewardInputs {
        RewardInputs {
            progress,
            speed,
            in_toll_block,
            in_junction: false,
        }
    }

    fn close(a: f32, b: f64) -> bool {
        (a as f64 - b).abs() < 1e-6
    }

    #[test]
    fn driving_reward_is_progress_plus_speed_term() {
        let c = RewardConfig::default();
        // 1.11 m in 0.1 s at 11.1 m/s: 1.11 + 0.1 x 0.5.
        assert!(close(
            step_reward(&c, &inputs(1.11, 11.1, false), None),
            1.16
        ));
        assert!(close(step_reward(&c, &inputs(0.0, 0.0, false), None), 0.0));
        assert!(close(
            step_reward(&c, &inputs(-0.5, 0.0, false), None),
            -0.5
        ));
        // Truncation keeps the driving reward.
        assert!(close(
            step_reward(&c, &inputs(1.11, 11.1, false), Some(Outcome::Horizon)),
            1.16
        ));
    }

    #[test]
    fn terminal_outcomes_replace_the_step_reward() {
        let c = RewardConfig::default();
        let i = inputs(2.0, 22.2, false);
        assert_eq!(step_reward(&c, &i, Some(Outcome::Success)), 10.0);
        assert_eq!(step_reward(&c, &i, Some(Outcome::Crash)), -10.0);
        assert_eq!(step_reward(&c, &i, Some(Outcome::OutOfRoad)), -10.0);
        assert_eq!(step_reward(&c, &i, Some(Outcome::TollViolation)), -10.0);
    }

    #[test]
    fn tollgate_speed_rule() {
        let c = RewardConfig::for_scenario(ScenarioKind::Tollgate);
        // Outside the block: progress only, no speed term.
        assert!(close(step_reward(&c, &inputs(1.0, 10.0, false), None), 1.0));
        // Inside and too fast: -0.5 x 11.1 / 22.2 replaces the progress.
        assert!(close(
            step_reward(&c, &inputs(1.11, 11.1, true), None),
            -0.25
        ));
        // Inside at or below the limit: progress only.
        assert!(close(step_reward(&c, &inputs(0.3, 3.0, true), None), 0.3));
        // Other scenarios ignore the toll flag.
        let d = RewardConfig::default();
        assert!(close(
            step_reward(&d, &inputs(1.11, 11.1, true), None),
            1.16
        ));
    }

    #[test]
    fn standing_in_a_junction_costs_only_when_asked() {
        let in_junction = |progress, speed| RewardInputs {
            in_junction: true,
            ..inputs(progress, speed, false)
        };
        // The reference's reward: standing in a junction earns 0, like anywhere else.
        let c = RewardConfig::default();
        assert!(close(step_reward(&c, &in_junction(0.0, 0.0), None), 0.0));
        let o: RewardOverrides = toml::from_str("junction_standstill_penalty = 0.01").unwrap();
        let mut c = RewardConfig::default();
        o.apply(&mut c).unwrap();
        // Standing (below 0.5 m/s) inside: the penalty is subtracted from the driving term.
        assert!(close(step_reward(&c, &in_junction(0.0, 0.0), None), -0.01));
        assert!(close(
            step_reward(&c, &in_junction(0.04, 0.4), None),
            0.04 + 0.1 * 0.4 / 22.2 - 0.01
        ));
        // Moving inside, or standing outside a junction: no penalty.
        assert!(close(
            step_reward(&c, &in_junction(0.05, 0.5), None),
            0.05 + 0.1 * 0.5 / 22.2
        ));
        assert!(close(step_reward(&c, &inputs(0.0, 0.0, false), None), 0.0));
        // A truncation keeps it (not terminal); a terminal outcome replaces it.
        assert!(close(
            step_reward(&c, &in_junction(0.0, 0.0), Some(Outcome::Horizon)),
            -0.01
        ));
        assert_eq!(
            step_reward(&c, &in_junction(0.0, 0.0), Some(Outcome::Crash)),
            -10.0
        );
        // The speed that counts as standing is a key too.
        let o: RewardOverrides =
            toml::from_str("junction_standstill_penalty = 0.01\nstandstill_speed = 1.0").unwrap();
        o.apply(&mut c).unwrap();
        assert!(close(
            step_reward(&c, &in_junction(0.07, 0.7), None),
            0.07 + 0.1 * 0.7 / 22.2 - 0.01
        ));
        // Negative values are refused, by name.
        let o: RewardOverrides = toml::from_str("junction_standstill_penalty = -1").unwrap();
        let err = o.apply(&mut c).unwrap_err().to_string();
        assert!(err.contains("reward.junction_standstill_penalty"), "{err}");
    }

    #[test]
    fn invalid_inputs_give_a_finite_reward() {
        let c = RewardConfig::default();
        for bad in [f64::NAN, f64::INFINITY, -1073741824.0] {
            let r = step_reward(&c, &inputs(bad, bad, false), None);
            assert!(r.is_finite() && r == 0.0);
        }
    }
}
