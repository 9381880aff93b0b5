//! Generalised advantage estimation, GAE(lambda), over per-agent trajectories.
//!
//! A trajectory is a run of consecutive steps of one agent, so there are no done flags
//! inside it; only its end matters (`next_value` = V(bootstrap state), or 0 if terminated).
//! This is eq. (2)/(7) of the paper, A = r + gamma V(s') - V(s), accumulated with lambda.

/// Advantages and lambda-returns of one trajectory.
///
/// `values[t]` = V(s_t); `next_value` = V(s_T) after the last step (0 for a terminal end).
/// Returns `(advantages, returns)` with `returns = advantages + values`.
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    next_value: f32,
    gamma: f32,
    lambda: f32,
) -> (Vec<f32>, Vec<f32>) {
    assert_eq!(rewards.len(), values.len(), "one value per reward");
    let n = rewards.len();
    let mut adv = vec![0.0f32; n];
    let mut running = 0.0f32;
    let mut next_v = next_value;
    for t in (0..n).rev() {
        let delta = rewards[t] + gamma * next_v - values[t];
        running = delta + gamma * lambda * running;
        adv[t] = running;
        next_v = values[t];
    }
    let ret = adv.iter().zip(values).map(|(a, v)| a + v).collect();
    (adv, ret)
}

/// GAE over every trajectory of a flat batch: `spans[k]` indexes trajectory k's steps in
/// `rewards` / `values`, `next_values[k]` its bootstrap value (0 when terminated).
pub fn gae_batch(
    spans: &[std::ops::Range<usize>],
    rewards: &[f32],
    values: &[f32],
    next_values: &[f32],
    gamma: f32,
    lambda: f32,
) -> (Vec<f32>, Vec<f32>) {
    let mut adv = vec![0.0; rewards.len()];
    let mut ret = vec![0.0; rewards.len()];
    for (span, &nv) in spans.iter().zip(next_values) {
        let (a, r) = gae(
            &rewards[span.clone()],
            &values[span.clone()],
            nv,
            gamma,
            lambda,
        );
        adv[span.clone()].copy_from_slice(&a);
        ret[span.clone()].copy_from_slice(&r);
    }
    (adv, ret)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f32], b: &[f32]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-5)
    }

    /// Three agents in one rollout of 3 steps, gamma 0.9, lambda 0.5:
    /// - A acts twice and terminates (next value 0),
    /// - B acts twice and is truncated, its final observation valued 4,
    /// - C spawned at step 1, acts twice and is still alive, current value 5.
    ///
    /// Hand computation (delta_t = r_t + g V_{t+1} - V_t, A_t = delta_t + g l A_{t+1}):
    /// A: r = [1, 2], V = [0.5, 1]:  d1 = 2 + 0 - 1 = 1;  d0 = 1 + 0.9 - 0.5 = 1.4;
    ///    A1 = 1, A0 = 1.4 + 0.45 * 1 = 1.85
    /// B: r = [0, 1], V = [2, 3], next 4: d1 = 1 + 3.6 - 3 = 1.6; d0 = 0 + 2.7 - 2 = 0.7;
    ///    A1 = 1.6, A0 = 0.7 + 0.45 * 1.6 = 1.42
    /// C: r = [-1, 0], V = [1, 1], next 5: d1 = 0 + 4.5 - 1 = 3.5; d0 = -1 + 0.9 - 1 = -1.1;
    ///    A1 = 3.5, A0 = -1.1 + 0.45 * 3.5 = 0.475
    #[test]
    fn gae_hand_computed_with_agents_ending_mid_rollout() {
        let spans = vec![0..2, 2..4, 4..6];
        let rewards = [1.0, 2.0, 0.0, 1.0, -1.0, 0.0];
        let values = [0.5, 1.0, 2.0, 3.0, 1.0, 1.0];
        let next = [0.0, 4.0, 5.0];
        let (adv, ret) = gae_batch(&spans, &rewards, &values, &next, 0.9, 0.5);
        assert!(
            close(&adv, &[1.85, 1.0, 1.42, 1.6, 0.475, 3.5]),
            "advantages {adv:?}"
        );
        assert!(
            close(&ret, &[2.35, 2.0, 3.42, 4.6, 1.475, 4.5]),
            "returns {ret:?}"
        );
    }

    #[test]
    fn lambda_one_gives_discounted_return_minus_value() {
        let (adv, ret) = gae(&[1.0, 1.0, 1.0], &[0.0, 0.0, 0.0], 10.0, 0.5, 1.0);
        // returns: 1 + .5 + .25 + .125*10 = 3.0; 1 + .5 + .25*10 = 4.0; 1 + .5*10 = 6.0
        assert!(close(&ret, &[3.0, 4.0, 6.0]), "{ret:?}");
        assert!(close(&adv, &ret));
    }
}
