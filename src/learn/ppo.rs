//! The PPO core shared by every algorithm: clipped surrogate (eq. 1), value loss
//! (optionally clipped), entropy bonus, advantage normalisation, minibatch epochs and the
//! approx-KL / clip-fraction diagnostics (CleanRL's `ppo_continuous_action.py`).

use rand::Rng;
use tch::{Kind, Tensor};

use super::config::PpoConfig;
use super::optim::Adam;
use super::{LearnError, UpdateStats};

/// The clipped surrogate of eq. (1) and its diagnostics.
#[derive(Debug)]
pub struct Surrogate {
    /// -E[min(ratio A, clip(ratio, 1-eps, 1+eps) A)], to minimise.
    pub loss: Tensor,
    /// E[(ratio - 1) - log ratio], a low-variance estimator of KL(old || new).
    pub approx_kl: f64,
    /// Share of samples with |ratio - 1| > eps.
    pub clip_fraction: f64,
}

/// Eq. (1): the clipped surrogate for `advantages` (already normalised if wanted).
pub fn clipped_surrogate(
    new_log_prob: &Tensor,
    old_log_prob: &Tensor,
    advantages: &Tensor,
    clip: f64,
) -> Surrogate {
    let log_ratio = new_log_prob - old_log_prob;
    let ratio = log_ratio.exp();
    let unclipped = &ratio * advantages;
    let clipped = ratio.clamp(1.0 - clip, 1.0 + clip) * advantages;
    let loss = -unclipped.min_other(&clipped).mean(Kind::Float);
    let (approx_kl, clip_fraction) = tch::no_grad(|| {
        let kl = ((&ratio - 1.0) - &log_ratio)
            .mean(Kind::Float)
            .double_value(&[]);
        let cf = (&ratio - 1.0)
            .abs()
            .gt(clip)
            .to_kind(Kind::Float)
            .mean(Kind::Float)
            .double_value(&[]);
        (kl, cf)
    });
    Surrogate {
        loss,
        approx_kl,
        clip_fraction,
    }
}

/// 0.5 E[(V - R)^2]; with `clip` > 0, CleanRL's clipped form
/// 0.5 E[max((V - R)^2, (V_old + clip(V - V_old, -c, c) - R)^2)].
pub fn value_loss(new_value: &Tensor, old_value: &Tensor, returns: &Tensor, clip: f64) -> Tensor {
    let unclipped = (new_value - returns).square();
    if clip > 0.0 {
        let clipped_v = old_value + (new_value - old_value).clamp(-clip, clip);
        let clipped = (clipped_v - returns).square();
        unclipped.max_other(&clipped).mean(Kind::Float) * 0.5
    } else {
        unclipped.mean(Kind::Float) * 0.5
    }
}

/// Standardises advantages (zero mean, unit std); a batch of one is only centred.
pub fn normalise(advantages: &Tensor) -> Tensor {
    let centred = advantages - advantages.mean(Kind::Float);
    if advantages.numel() < 2 {
        return centred;
    }
    centred / (advantages.std(true) + 1e-8)
}

/// One minibatch's loss and what to log about it.
#[derive(Debug)]
pub struct MinibatchLoss {
    /// The total loss to minimise (surrogate + value_coef * critic losses - entropy bonus
    /// + the algorithm's extra terms).
    pub total: Tensor,
    pub policy: f64,
    pub value: f64,
    pub entropy: f64,
    pub aux: f64,
    pub approx_kl: f64,
    pub clip_fraction: f64,
}

impl MinibatchLoss {
    /// The standard PPO total from a surrogate, the summed critic losses, the mean entropy
    /// and an extra differentiable term (`aux`, added as is; pass a zero tensor for none).
    pub fn compose(
        cfg: &PpoConfig,
        surrogate: Surrogate,
        value: Tensor,
        entropy: Tensor,
        aux: Tensor,
        aux_log: f64,
    ) -> Self {
        let total = &surrogate.loss + &value * cfg.value_coef - &entropy * cfg.entropy_coef + &aux;
        Self {
            policy: surrogate.loss.double_value(&[]),
            value: value.double_value(&[]),
            entropy: entropy.double_value(&[]),
            aux: aux_log,
            approx_kl: surrogate.approx_kl,
            clip_fraction: surrogate.clip_fraction,
            total,
        }
    }
}

/// A random permutation of 0..n (Fisher-Yates with the trainer's RNG, so shuffling is
/// seeded and resumable).
pub fn permutation(n: usize, rng: &mut impl Rng) -> Vec<i64> {
    let mut idx: Vec<i64> = (0..n as i64).collect();
    for i in (1..n).rev() {
        let j = rng.gen_range(0..=i);
        idx.swap(i, j);
    }
    idx
}

/// Runs `cfg.epochs` passes of shuffled minibatches over `n` samples. `loss_of` builds
/// the loss of the minibatch whose sample indices it gets (an Int64 tensor); every
/// optimiser in `optimisers` steps after each backward pass. Stops early when the epoch's
/// mean approx-KL exceeds `cfg.target_kl` (if set).
pub fn run_epochs(
    cfg: &PpoConfig,
    n: usize,
    rng: &mut impl Rng,
    optimisers: &mut [&mut Adam],
    mut loss_of: impl FnMut(&Tensor) -> Result<MinibatchLoss, LearnError>,
) -> Result<UpdateStats, LearnError> {
    let mut stats = UpdateStats {
        samples: n,
        ..Default::default()
    };
    if n == 0 {
        return Ok(stats);
    }
    for _epoch in 0..cfg.epochs {
        let order = permutation(n, rng);
        let (mut count, mut kl, mut cf) = (0.0, 0.0, 0.0);
        let (mut pl, mut vl, mut en, mut aux) = (0.0, 0.0, 0.0, 0.0);
        for chunk in order.chunks(cfg.minibatch) {
            let idx = Tensor::of_slice(chunk);
            let mb = loss_of(&idx)?;
            let total = mb.total.double_value(&[]);
            if !total.is_finite() {
                return Err(LearnError::NonFinite(format!(
                    "PPO loss is {total} (policy {}, value {})",
                    mb.policy, mb.value
                )));
            }
            for opt in optimisers.iter_mut() {
                opt.zero_grad();
            }
            mb.total.backward();
            for opt in optimisers.iter_mut() {
                opt.step()?;
            }
            count += 1.0;
            kl += mb.approx_kl;
            cf += mb.clip_fraction;
            pl += mb.policy;
            vl += mb.value;
            en += mb.entropy;
            aux += mb.aux;
        }
        stats.approx_kl = kl / count;
        stats.clip_fraction = cf / count;
        stats.policy_loss = pl / count;
        stats.value_loss = vl / count;
        stats.entropy = en / count;
        stats.aux_loss = aux / count;
        if cfg.target_kl > 0.0 && stats.approx_kl > cfg.target_kl {
            break;
        }
    }
    Ok(stats)
}

/// The actor's part of a minibatch loss: eq. (1) on (optionally normalised) advantages,
/// and the mean entropy.
pub fn actor_terms(
    cfg: &PpoConfig,
    actor: &super::policy::GaussianPolicy,
    actor_input: &Tensor,
    actions: &Tensor,
    old_log_prob: &Tensor,
    advantages: &Tensor,
) -> (Surrogate, Tensor) {
    let mean = actor.mean(actor_input);
    policy_terms(cfg, actor, &mean, actions, old_log_prob, advantages)
}

/// [`actor_terms`] from the policy mean already computed (TraCo reuses it for eq. 12).
pub fn policy_terms(
    cfg: &PpoConfig,
    actor: &super::policy::GaussianPolicy,
    mean: &Tensor,
    actions: &Tensor,
    old_log_prob: &Tensor,
    advantages: &Tensor,
) -> (Surrogate, Tensor) {
    let adv = if cfg.normalise_advantages {
        normalise(advantages)
    } else {
        advantages.shallow_clone()
    };
    let new_lp = actor.log_prob(mean, actions);
    let s = clipped_surrogate(&new_lp, old_log_prob, &adv, cfg.clip);
    (s, actor.entropy(1).mean(Kind::Float))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learn::policy::GaussianPolicy;
    use rand::SeedableRng;
    use tch::{nn, Device};

    #[test]
    fn surrogate_clips_and_reports() {
        let old = Tensor::of_slice(&[0.0f32, 0.0]);
        let new = Tensor::of_slice(&[(1.5f32).ln(), (0.9f32).ln()]);
        let adv = Tensor::of_slice(&[1.0f32, 1.0]);
        let s = clipped_surrogate(&new, &old, &adv, 0.2);
        // min(1.5, 1.2) = 1.2 and min(0.9, 0.9) = 0.9: loss = -(1.2 + 0.9) / 2
        assert!((s.loss.double_value(&[]) + 1.05).abs() < 1e-5);
        assert!((s.clip_fraction - 0.5).abs() < 1e-9);
        assert!(s.approx_kl > 0.0);
    }

    #[test]
    fn value_clip_takes_the_pessimistic_branch() {
        let v = Tensor::of_slice(&[2.0f32]);
        let old = Tensor::of_slice(&[0.0f32]);
        let r = Tensor::of_slice(&[2.0f32]);
        assert!(value_loss(&v, &old, &r, 0.0).double_value(&[]).abs() < 1e-9);
        // clipped prediction 0.5 -> 0.5 * 1.5^2
        assert!((value_loss(&v, &old, &r, 0.5).double_value(&[]) - 1.125).abs() < 1e-6);
    }

    /// On a fixed batch with positive advantages for some actions, PPO epochs lower the loss
    /// and raise the log-prob of the advantaged actions.
    #[test]
    fn ppo_loss_falls_on_a_fixed_batch() {
        tch::manual_seed(3);
        let vs = nn::VarStore::new(Device::Cpu);
        let pi = GaussianPolicy::new(&(vs.root() / "actor"), 4, &[16], -0.5);
        let params: Vec<(String, Tensor)> = vs.variables().into_iter().collect();
        let mut opt = Adam::new(params, 3e-3, 1e-5, 0.5);
        let obs = Tensor::randn(&[64, 4], (Kind::Float, Device::Cpu));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let (actions, old_lp) = pi.sample(&tch::no_grad(|| pi.mean(&obs)), &mut rng);
        let actions = crate::learn::buffer::action_matrix(&actions);
        let old_lp = Tensor::of_slice(&old_lp);
        // Advantage: good when the first action component is high.
        let adv = normalise(&actions.select(1, 0));
        let cfg = PpoConfig {
            minibatch: 32,
            epochs: 1,
            clip: 0.2,
            ..Default::default()
        };
        let loss_at = |pi: &GaussianPolicy| {
            tch::no_grad(|| {
                let lp = pi.log_prob(&pi.mean(&obs), &actions);
                clipped_surrogate(&lp, &old_lp, &adv, 10.0)
                    .loss
                    .double_value(&[])
            })
        };
        let before = loss_at(&pi);
        for _ in 0..10 {
            run_epochs(&cfg, 64, &mut rng, &mut [&mut opt], |idx| {
                let lp = pi.log_prob(&pi.mean(&rows(&obs, idx)), &rows(&actions, idx));
                let s = clipped_surrogate(&lp, &rows(&old_lp, idx), &rows(&adv, idx), cfg.clip);
                let zero = Tensor::zeros(&[], (Kind::Float, Device::Cpu));
                Ok(MinibatchLoss::compose(
                    &cfg,
                    s,
                    zero.shallow_clone(),
                    pi.entropy(1).mean(Kind::Float),
                    zero,
                    0.0,
                ))
            })
            .unwrap();
        }
        let after = loss_at(&pi);
        assert!(
            after < before - 0.05,
            "loss did not fall: {before} -> {after}"
        );
    }

    fn rows(t: &Tensor, idx: &Tensor) -> Tensor {
        t.index_select(0, idx)
    }
}
