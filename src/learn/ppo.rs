//! The PPO core shared by every algorithm: clipped surrogate (eq. 1), the adaptive KL
//! penalty, value loss (optionally clipped), entropy bonus, advantage normalisation,
//! minibatch epochs and the KL / clip-fraction diagnostics.
//!
//! The algorithm is CleanRL's `ppo_continuous_action.py` with the parts of RLlib's PPO that
//! the reference numbers rest on (`../shared/reference/SCENARIOS.md`): the adaptive KL
//! penalty (`loss += kl_coeff x KL(old || new)`, the coefficient x1.5 after an update whose
//! KL exceeded 2 x target and x0.5 after one below target / 2), the "old" clipped value
//! loss, and no gradient clipping by default. Every choice is a config key
//! ([`PpoConfig`]); docs/learners.md lists where each default comes from.

use rand::Rng;
use tch::{nn, Kind, Tensor};

use super::config::PpoConfig;
use super::optim::Adam;
use super::policy::{gaussian_kl, GaussianPolicy};
use super::{LearnError, UpdateStats};

/// The adaptive KL penalty's coefficient, kept as a (non-trainable) variable of the model
/// so that checkpoints carry it and a resumed run goes on with the same value.
#[derive(Debug)]
pub struct KlPenalty {
    coeff: Tensor,
    target: f64,
}

impl KlPenalty {
    /// The coefficient `ppo.kl_coeff` under `p` (variable `p/kl_coeff`).
    pub fn new(p: &nn::Path, cfg: &PpoConfig) -> Self {
        let coeff = p.zeros_no_train("kl_coeff", &[1]);
        tch::no_grad(|| {
            let _ = coeff.shallow_clone().fill_(cfg.kl_coeff);
        });
        Self {
            coeff,
            target: cfg.kl_target,
        }
    }

    /// The current coefficient.
    pub fn coeff(&self) -> f64 {
        self.coeff.double_value(&[0])
    }

    /// RLlib's rule after an update whose mean KL was `kl`: x1.5 above 2 x target, x0.5
    /// below target / 2. A coefficient of 0 (penalty off) stays 0.
    pub fn adapt(&mut self, kl: f64) {
        let c = self.coeff();
        let next = if kl > 2.0 * self.target {
            c * 1.5
        } else if kl < 0.5 * self.target {
            c * 0.5
        } else {
            c
        };
        tch::no_grad(|| {
            let _ = self.coeff.fill_(next);
        });
    }
}

/// The behaviour policy of a minibatch: the actions taken, their log-probabilities and the
/// Gaussians they were drawn from (rows aligned).
#[derive(Debug)]
pub struct Behaviour {
    /// `[B, 2]` raw (unclipped) actions.
    pub actions: Tensor,
    /// `[B]` log pi_old(a).
    pub log_prob: Tensor,
    /// `[B, 2]` means and log standard deviations of pi_old.
    pub mean: Tensor,
    pub log_std: Tensor,
}

/// The clipped surrogate of eq. (1) and its diagnostics.
#[derive(Debug)]
pub struct Surrogate {
    /// -E[min(ratio A, clip(ratio, 1-eps, 1+eps) A)], to minimise.
    pub loss: Tensor,
    /// E[KL(pi_old || pi_new)] over the minibatch, differentiable (the penalty's term);
    /// a zero tensor when the caller has no behaviour distributions.
    pub kl: Tensor,
    /// E[(ratio - 1) - log ratio], a low-variance estimator of KL(old || new).
    pub approx_kl: f64,
    /// Share of samples with |ratio - 1| > eps.
    pub clip_fraction: f64,
}

/// Eq. (1): the clipped surrogate for `advantages` (already normalised if wanted), with no
/// KL term (see [`policy_terms`] for the one with it).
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
        kl: Tensor::zeros(&[], (Kind::Float, tch::Device::Cpu)),
        approx_kl,
        clip_fraction,
    }
}

/// E[(V - R)^2] (RLlib's squared error, no 1/2); with `clip` > 0 the "old" clipped form
/// E[max((V - R)^2, (V_old + clip(V - V_old, -c, c) - R)^2)] that CoPO's runs used
/// (`vf_clip_param` 100).
pub fn value_loss(new_value: &Tensor, old_value: &Tensor, returns: &Tensor, clip: f64) -> Tensor {
    let unclipped = (new_value - returns).square();
    if clip > 0.0 {
        let clipped_v = old_value + (new_value - old_value).clamp(-clip, clip);
        let clipped = (clipped_v - returns).square();
        unclipped.max_other(&clipped).mean(Kind::Float)
    } else {
        unclipped.mean(Kind::Float)
    }
}

/// Mean and (population) variance of `x`; (0, 0) for an empty slice.
fn mean_variance(x: impl ExactSizeIterator<Item = f64> + Clone) -> (f64, f64) {
    let n = x.len();
    if n == 0 {
        return (0.0, 0.0);
    }
    let m = x.clone().sum::<f64>() / n as f64;
    (m, x.map(|v| (v - m).powi(2)).sum::<f64>() / n as f64)
}

fn as_f64(x: &[f32]) -> impl ExactSizeIterator<Item = f64> + Clone + '_ {
    x.iter().map(|&v| v as f64)
}

/// Standard deviation of `x` (population), 0 for fewer than 2 values.
pub fn std_dev(x: &[f32]) -> f64 {
    if x.len() < 2 {
        return 0.0;
    }
    mean_variance(as_f64(x)).1.sqrt()
}

/// Pearson correlation of `a` and `b`; `None` when either is constant (or too short).
pub fn correlation(a: &[f32], b: &[f32]) -> Option<f64> {
    let n = a.len().min(b.len());
    let ((ma, va), (mb, vb)) = (
        mean_variance(as_f64(&a[..n])),
        mean_variance(as_f64(&b[..n])),
    );
    if n < 2 || va.sqrt() <= 1e-12 || vb.sqrt() <= 1e-12 {
        return None;
    }
    let cov = as_f64(&a[..n])
        .zip(as_f64(&b[..n]))
        .map(|(x, y)| (x - ma) * (y - mb))
        .sum::<f64>()
        / n as f64;
    Some(cov / (va * vb).sqrt())
}

/// 1 - Var(returns - values) / Var(returns): 1 for a perfect critic, 0 for one that predicts
/// the mean, negative for worse. 0 when the returns do not vary.
pub fn explained_variance(values: &[f32], returns: &[f32]) -> f64 {
    let n = values.len().min(returns.len());
    if n < 2 {
        return 0.0;
    }
    let var_ret = mean_variance(as_f64(&returns[..n])).1;
    if var_ret <= 1e-12 {
        return 0.0;
    }
    let errors = returns[..n]
        .iter()
        .zip(&values[..n])
        .map(|(&r, &v)| (r - v) as f64);
    let var_err = mean_variance(errors).1;
    1.0 - var_err / var_ret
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
    /// The loss to minimise before the KL penalty: surrogate + value_coef x critic losses
    /// minus the entropy bonus, plus the algorithm's extra terms. [`run_epochs`] adds
    /// `kl_coeff * kl`.
    pub total: Tensor,
    /// E[KL(pi_old || pi_new)], differentiable.
    pub kl: Tensor,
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
            kl: surrogate.kl,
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

/// The minibatches of one epoch over `order`: `max(1, round(n / size))` slices of equal
/// size (they differ by at most one sample), so no minibatch is a small leftover that
/// would get its own advantage standardisation and a full Adam step.
pub fn minibatches(order: &[i64], size: usize) -> Vec<&[i64]> {
    let n = order.len();
    if n == 0 {
        return Vec::new();
    }
    let k = ((n as f64 / size.max(1) as f64).round() as usize).max(1);
    (0..k).map(|i| &order[i * n / k..(i + 1) * n / k]).collect()
}

/// Runs `cfg.epochs` passes of shuffled minibatches over `n` samples. `loss_of` builds
/// the loss of the minibatch whose sample indices it gets (an Int64 tensor); the
/// optimiser steps on it plus `kl_coeff * KL` after each backward pass. Stops early when
/// the epoch's mean approx-KL exceeds `cfg.target_kl` (if set). Afterwards the KL
/// coefficient adapts to the last epoch's mean KL (RLlib's rule).
pub fn run_epochs(
    cfg: &PpoConfig,
    n: usize,
    rng: &mut impl Rng,
    (optimiser, penalty): (&mut Adam, &mut KlPenalty),
    mut loss_of: impl FnMut(&Tensor) -> Result<MinibatchLoss, LearnError>,
) -> Result<UpdateStats, LearnError> {
    let kl_coeff = penalty.coeff();
    let mut stats = UpdateStats {
        samples: n,
        kl_coeff,
        ..Default::default()
    };
    if n == 0 {
        return Ok(stats);
    }
    for _epoch in 0..cfg.epochs {
        let order = permutation(n, rng);
        let (mut count, mut akl, mut kl, mut cf) = (0.0, 0.0, 0.0, 0.0);
        let (mut pl, mut vl, mut en, mut aux) = (0.0, 0.0, 0.0, 0.0);
        for chunk in minibatches(&order, cfg.minibatch) {
            let idx = Tensor::of_slice(chunk);
            let mb = loss_of(&idx)?;
            let loss = &mb.total + &mb.kl * kl_coeff;
            let total = loss.double_value(&[]);
            if !total.is_finite() {
                return Err(LearnError::NonFinite(format!(
                    "PPO loss is {total} (policy {}, value {})",
                    mb.policy, mb.value
                )));
            }
            optimiser.zero_grad();
            loss.backward();
            optimiser.step()?;
            count += 1.0;
            akl += mb.approx_kl;
            kl += mb.kl.double_value(&[]);
            cf += mb.clip_fraction;
            pl += mb.policy;
            vl += mb.value;
            en += mb.entropy;
            aux += mb.aux;
        }
        stats.approx_kl = akl / count;
        stats.kl = kl / count;
        stats.clip_fraction = cf / count;
        stats.policy_loss = pl / count;
        stats.value_loss = vl / count;
        stats.entropy = en / count;
        stats.aux_loss = aux / count;
        if cfg.target_kl > 0.0 && stats.approx_kl > cfg.target_kl {
            break;
        }
    }
    penalty.adapt(stats.kl);
    Ok(stats)
}

/// The actor's part of a minibatch loss: eq. (1) on (optionally normalised) advantages,
/// the KL to the behaviour policy, and the mean entropy.
pub fn actor_terms(
    cfg: &PpoConfig,
    actor: &GaussianPolicy,
    actor_input: &Tensor,
    behaviour: &Behaviour,
    advantages: &Tensor,
) -> (Surrogate, Tensor) {
    let mean = actor.mean(actor_input);
    policy_terms(cfg, actor, &mean, behaviour, advantages)
}

/// [`actor_terms`] from the policy mean already computed (TraCo reuses it for eq. 12).
pub fn policy_terms(
    cfg: &PpoConfig,
    actor: &GaussianPolicy,
    mean: &Tensor,
    behaviour: &Behaviour,
    advantages: &Tensor,
) -> (Surrogate, Tensor) {
    let adv = if cfg.normalise_advantages {
        normalise(advantages)
    } else {
        advantages.shallow_clone()
    };
    let new_lp = actor.log_prob(mean, &behaviour.actions);
    let mut s = clipped_surrogate(&new_lp, &behaviour.log_prob, &adv, cfg.clip);
    s.kl =
        gaussian_kl(&behaviour.mean, &behaviour.log_std, mean, actor.log_std()).mean(Kind::Float);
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
        // ((1.5 - 1) - ln 1.5 + (0.9 - 1) - ln 0.9) / 2
        let expect = ((0.5 - 1.5f64.ln()) + (-0.1 - 0.9f64.ln())) / 2.0;
        assert!(
            (s.approx_kl - expect).abs() < 1e-6,
            "{} vs {expect}",
            s.approx_kl
        );
    }

    #[test]
    fn value_clip_takes_the_pessimistic_branch() {
        let v = Tensor::of_slice(&[2.0f32]);
        let old = Tensor::of_slice(&[0.0f32]);
        let r = Tensor::of_slice(&[2.0f32]);
        assert!(value_loss(&v, &old, &r, 0.0).double_value(&[]).abs() < 1e-9);
        // clipped prediction 0.5 -> 1.5^2
        assert!((value_loss(&v, &old, &r, 0.5).double_value(&[]) - 2.25).abs() < 1e-6);
        // unclipped: the plain squared error
        let far = Tensor::of_slice(&[5.0f32]);
        assert!((value_loss(&far, &old, &r, 0.0).double_value(&[]) - 9.0).abs() < 1e-6);
    }

    #[test]
    fn minibatches_are_equal_sized_and_cover_the_batch() {
        let order: Vec<i64> = (0..1030).collect();
        let mbs = minibatches(&order, 512);
        assert_eq!(
            mbs.iter().map(|m| m.len()).collect::<Vec<_>>(),
            vec![515, 515]
        );
        let order: Vec<i64> = (0..1300).collect();
        let sizes: Vec<usize> = minibatches(&order, 512).iter().map(|m| m.len()).collect();
        assert_eq!(sizes, vec![433, 433, 434]);
        let order: Vec<i64> = (0..100).collect();
        assert_eq!(minibatches(&order, 512).len(), 1);
        assert!(minibatches(&[], 512).is_empty());
        let all: Vec<i64> = minibatches(&order, 7).concat();
        assert_eq!(all, order);
    }

    #[test]
    fn kl_coefficient_follows_rllib_rule() {
        let vs = nn::VarStore::new(Device::Cpu);
        let cfg = PpoConfig {
            kl_coeff: 0.2,
            kl_target: 0.01,
            ..Default::default()
        };
        let mut k = KlPenalty::new(&(vs.root() / "ppo"), &cfg);
        assert!((k.coeff() - 0.2).abs() < 1e-7);
        k.adapt(0.03); // > 2 x target
        assert!((k.coeff() - 0.3).abs() < 1e-6);
        k.adapt(0.01); // inside the band
        assert!((k.coeff() - 0.3).abs() < 1e-6);
        k.adapt(0.004); // < target / 2
        assert!((k.coeff() - 0.15).abs() < 1e-6);
        // The coefficient is a variable of the store (checkpoints carry it).
        assert!(vs.variables().contains_key("ppo.kl_coeff"));
    }

    #[test]
    fn correlation_and_spread() {
        let a = [1.0f32, 2.0, 3.0, 4.0];
        assert!((correlation(&a, &[2.0, 4.0, 6.0, 8.0]).unwrap() - 1.0).abs() < 1e-9);
        assert!((correlation(&a, &[4.0, 3.0, 2.0, 1.0]).unwrap() + 1.0).abs() < 1e-9);
        assert!(correlation(&a, &[1.0, -1.0, -1.0, 1.0]).unwrap().abs() < 1e-9);
        assert_eq!(correlation(&a, &[3.0; 4]), None);
        assert!((std_dev(&a) - 1.25f64.sqrt()).abs() < 1e-9);
        assert_eq!(std_dev(&[5.0]), 0.0);
    }

    #[test]
    fn explained_variance_of_perfect_mean_and_bad_critics() {
        let ret = [1.0f32, 2.0, 3.0, 4.0];
        assert!((explained_variance(&ret, &ret) - 1.0).abs() < 1e-9);
        assert!(explained_variance(&[2.5; 4], &ret).abs() < 1e-9);
        assert!(explained_variance(&[4.0, 3.0, 2.0, 1.0], &ret) < 0.0);
        assert_eq!(explained_variance(&[1.0; 3], &[2.0; 3]), 0.0);
    }

    /// On a fixed batch with positive advantages for some actions, PPO epochs lower the loss
    /// and raise the log-prob of the advantaged actions (and lower the others'); the KL
    /// penalty reports the distance moved and grows when it is too large.
    #[test]
    fn ppo_raises_the_log_prob_of_advantaged_actions() {
        tch::manual_seed(3);
        let vs = nn::VarStore::new(Device::Cpu);
        let pi = GaussianPolicy::new(&(vs.root() / "actor"), 4, &[16], -0.5);
        let params: Vec<(String, Tensor)> = vs.variables().into_iter().collect();
        let mut opt = Adam::new(params, 3e-3, 1e-5, 0.0);
        let cfg = PpoConfig {
            minibatch: 32,
            epochs: 1,
            clip: 0.2,
            kl_coeff: 0.2,
            kl_target: 0.001,
            ..Default::default()
        };
        let mut kl = KlPenalty::new(&(vs.root() / "ppo"), &cfg);
        let obs = Tensor::randn(&[64, 4], (Kind::Float, Device::Cpu));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        let decisions =
            crate::learn::policy::decide(&pi, &obs, crate::learn::ActMode::Sample, &mut rng);
        let behaviour = Behaviour {
            actions: crate::learn::buffer::action_matrix(decisions.iter().map(|d| &d.raw_action)),
            log_prob: Tensor::of_slice(&decisions.iter().map(|d| d.log_prob).collect::<Vec<_>>()),
            mean: crate::learn::buffer::action_matrix(decisions.iter().map(|d| &d.dist.mean)),
            log_std: crate::learn::buffer::action_matrix(decisions.iter().map(|d| &d.dist.log_std)),
        };
        // Advantage: good when the first action component is high.
        let adv = normalise(&behaviour.actions.select(1, 0));
        let good = adv.gt(0.0);
        let log_prob =
            |pi: &GaussianPolicy| tch::no_grad(|| pi.log_prob(&pi.mean(&obs), &behaviour.actions));
        let loss_at = |pi: &GaussianPolicy| {
            tch::no_grad(|| {
                clipped_surrogate(&log_prob(pi), &behaviour.log_prob, &adv, 10.0)
                    .loss
                    .double_value(&[])
            })
        };
        let before = loss_at(&pi);
        let lp_before = log_prob(&pi);
        let mut last = UpdateStats::default();
        for it in 0..10 {
            last = run_epochs(&cfg, 64, &mut rng, (&mut opt, &mut kl), |idx| {
                let b = Behaviour {
                    actions: rows(&behaviour.actions, idx),
                    log_prob: rows(&behaviour.log_prob, idx),
                    mean: rows(&behaviour.mean, idx),
                    log_std: rows(&behaviour.log_std, idx),
                };
                let (s, entropy) = actor_terms(&cfg, &pi, &rows(&obs, idx), &b, &rows(&adv, idx));
                let zero = Tensor::zeros(&[], (Kind::Float, Device::Cpu));
                Ok(MinibatchLoss::compose(
                    &cfg,
                    s,
                    zero.shallow_clone(),
                    entropy,
                    zero,
                    0.0,
                ))
            })
            .unwrap();
            if it == 0 {
                // The first update ran with the configured coefficient (it adapts after).
                assert!((last.kl_coeff - 0.2).abs() < 1e-7, "{last:?}");
            }
        }
        let after = loss_at(&pi);
        assert!(
            after < before - 0.05,
            "loss did not fall: {before} -> {after}"
        );
        let gain = log_prob(&pi) - lp_before;
        let gain_good = gain
            .masked_select(&good)
            .mean(Kind::Float)
            .double_value(&[]);
        let gain_bad = gain
            .masked_select(&good.logical_not())
            .mean(Kind::Float)
            .double_value(&[]);
        assert!(
            gain_good > 0.0 && gain_bad < 0.0,
            "good {gain_good}, bad {gain_bad}"
        );
        // The policy moved: KL to the behaviour policy well above a tight target, so the
        // coefficient grew from 0.2.
        assert!(last.kl > 2.0 * cfg.kl_target, "kl {}", last.kl);
        assert!(kl.coeff() > 0.2 * 1.4, "coefficient {}", kl.coeff());
    }

    /// The PPO ratio is exactly 1 on the first minibatch of an update: acting and updating
    /// see the same inputs (the collector's log-probs are those of the current weights).
    #[test]
    fn first_minibatch_ratio_is_one() {
        tch::manual_seed(5);
        let vs = nn::VarStore::new(Device::Cpu);
        let pi = GaussianPolicy::new(&(vs.root() / "actor"), 3, &[8], -0.5);
        let obs = Tensor::randn(&[16, 3], (Kind::Float, Device::Cpu));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let d = crate::learn::policy::decide(&pi, &obs, crate::learn::ActMode::Sample, &mut rng);
        let actions = crate::learn::buffer::action_matrix(d.iter().map(|d| &d.raw_action));
        let old = Tensor::of_slice(&d.iter().map(|d| d.log_prob).collect::<Vec<_>>());
        let new = tch::no_grad(|| pi.log_prob(&pi.mean(&obs), &actions));
        let max_dev = (new - old).abs().max().double_value(&[]);
        assert!(max_dev < 1e-5, "log-ratio up to {max_dev}");
    }

    fn rows(t: &Tensor, idx: &Tensor) -> Tensor {
        t.index_select(0, idx)
    }
}
