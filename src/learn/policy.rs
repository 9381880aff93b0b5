//! The shared Gaussian policy over the 2-D action.
//!
//! - Mean: an MLP of the actor's input (observation, plus CoPO's phi or TraCo's order z).
//! - Standard deviation: **state-independent**, one learned log-std per action dimension
//!   (CleanRL's `ppo_continuous_action.py`); simple and stable for a policy shared by many
//!   agents.
//! - Bounds: the policy samples an *unbounded* Gaussian a ~ N(mu, sigma); the collector
//!   clips a to [-1, 1] only when sending it to the environment, and log-probabilities are
//!   those of the unclipped sample (as CleanRL does with its `ClipAction` wrapper). The
//!   ratio pi_new / pi_old is thus exact for the sample drawn; the clip is part of the
//!   environment. Deterministic evaluation sends clip(mu).

use rand::Rng;
use tch::nn::{self, Module};
use tch::{Kind, Tensor};

use super::nets::Mlp;

const LOG_SQRT_2PI: f64 = 0.918_938_533_204_672_7;

/// The actor: pi(a | x) = N(mu(x), diag(exp(log_std))^2).
#[derive(Debug)]
pub struct GaussianPolicy {
    mean: Mlp,
    log_std: Tensor,
}

impl GaussianPolicy {
    /// Builds the actor under `p` (variables `p/mean/...` and `p/log_std`).
    pub fn new(p: &nn::Path, input: i64, hidden: &[i64], init_log_std: f64) -> Self {
        Self {
            mean: Mlp::new(&(p / "mean"), input, hidden, 2, 0.01),
            log_std: p.var("log_std", &[2], nn::Init::Const(init_log_std)),
        }
    }

    /// mu(x), `[N, 2]`.
    pub fn mean(&self, x: &Tensor) -> Tensor {
        self.mean.forward(x)
    }

    /// The log standard deviation, `[2]`.
    pub fn log_std(&self) -> &Tensor {
        &self.log_std
    }

    /// log pi(actions | mean), summed over the two dimensions, `[N]`.
    pub fn log_prob(&self, mean: &Tensor, actions: &Tensor) -> Tensor {
        gaussian_log_prob(mean, &self.log_std, actions)
    }

    /// Entropy per sample, `[N]` (state-independent, so equal for all rows).
    pub fn entropy(&self, n: i64) -> Tensor {
        (&self.log_std + 0.5 + LOG_SQRT_2PI)
            .sum(Kind::Float)
            .expand(&[n], false)
    }

    /// Samples raw (unclipped) actions and their log-probs from the means `[N, 2]`, with
    /// the caller's RNG (so sampling is reproducible and resumable).
    pub fn sample(&self, mean: &Tensor, rng: &mut impl Rng) -> (Vec<[f32; 2]>, Vec<f32>) {
        let mu = super::buffer::to_vec(mean);
        let std: Vec<f32> = super::buffer::to_vec(&self.log_std.exp());
        let actions: Vec<[f32; 2]> = mu
            .chunks(2)
            .map(|m| {
                [
                    m[0] + std[0] * standard_normal(rng),
                    m[1] + std[1] * standard_normal(rng),
                ]
            })
            .collect();
        let logp = tch::no_grad(|| self.log_prob(mean, &super::buffer::action_matrix(&actions)));
        (actions, super::buffer::to_vec(&logp))
    }
}

/// log N(actions; mean, exp(log_std)^2), summed over the last dimension.
pub fn gaussian_log_prob(mean: &Tensor, log_std: &Tensor, actions: &Tensor) -> Tensor {
    let z = (actions - mean) / log_std.exp();
    (z.square() * -0.5 - log_std - LOG_SQRT_2PI).sum_dim_intlist(
        Some([-1i64].as_slice()),
        false,
        Kind::Float,
    )
}

/// A standard normal sample (Box-Muller).
pub fn standard_normal(rng: &mut impl Rng) -> f32 {
    let u1: f64 = 1.0 - rng.gen::<f64>(); // (0, 1]
    let u2: f64 = rng.gen();
    ((-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()) as f32
}

/// Clips a raw action into the environment's [-1, 1] box.
pub fn clip_action(a: [f32; 2]) -> [f32; 2] {
    [a[0].clamp(-1.0, 1.0), a[1].clamp(-1.0, 1.0)]
}

/// The Gaussian an action was drawn from: what the KL penalty compares the updated policy
/// with (recorded at acting time, so it is the behaviour policy's even when the weights
/// moved since).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ActionDist {
    pub mean: [f32; 2],
    pub log_std: [f32; 2],
}

/// Decisions for a batch of actor inputs `[N, D]`: samples (with log-probs) in
/// [`ActMode::Sample`](super::ActMode::Sample), the mean (with its log-prob) in
/// [`ActMode::Deterministic`](super::ActMode::Deterministic); the context is left empty for
/// the algorithm to fill.
pub fn decide(
    actor: &GaussianPolicy,
    inputs: &Tensor,
    mode: super::ActMode,
    rng: &mut impl Rng,
) -> Vec<super::Decision> {
    let mean = tch::no_grad(|| actor.mean(inputs));
    let (actions, logp) = match mode {
        super::ActMode::Sample => actor.sample(&mean, rng),
        super::ActMode::Deterministic => {
            let mu = super::buffer::to_vec(&mean);
            let actions: Vec<[f32; 2]> = mu.chunks(2).map(|m| [m[0], m[1]]).collect();
            let logp = tch::no_grad(|| actor.log_prob(&mean, &mean));
            (actions, super::buffer::to_vec(&logp))
        }
    };
    let mu = super::buffer::to_vec(&mean);
    let ls = super::buffer::to_vec(actor.log_std());
    actions
        .into_iter()
        .zip(logp)
        .zip(mu.chunks(2))
        .map(|((raw_action, log_prob), m)| super::Decision {
            raw_action,
            log_prob,
            dist: ActionDist {
                mean: [m[0], m[1]],
                log_std: [ls[0], ls[1]],
            },
            context: super::ActorContext::default(),
        })
        .collect()
}

/// KL(old || new) per row between diagonal Gaussians, summed over the action dimensions:
/// `old_mean`, `old_log_std` `[N, 2]`, `new_mean` `[N, 2]`, `new_log_std` `[2]` (or `[N, 2]`).
pub fn gaussian_kl(
    old_mean: &Tensor,
    old_log_std: &Tensor,
    new_mean: &Tensor,
    new_log_std: &Tensor,
) -> Tensor {
    let var_ratio = (old_log_std * 2.0).exp() / (new_log_std * 2.0).exp();
    let mean_term = (old_mean - new_mean).square() / ((new_log_std * 2.0).exp() * 2.0);
    (new_log_std - old_log_std + var_ratio * 0.5 + mean_term - 0.5).sum_dim_intlist(
        Some([-1i64].as_slice()),
        false,
        Kind::Float,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use tch::Device;

    #[test]
    fn log_prob_matches_the_closed_form() {
        let mean = Tensor::of_slice(&[0.0f32, 1.0]).reshape(&[1, 2]);
        let log_std = Tensor::of_slice(&[0.0f32, (2.0f32).ln()]);
        let a = Tensor::of_slice(&[1.0f32, 1.0]).reshape(&[1, 2]);
        let lp = gaussian_log_prob(&mean, &log_std, &a).double_value(&[0]);
        // N(1; 0, 1) and N(1; 1, 2^2)
        let expect = (-0.5 - LOG_SQRT_2PI) + (-(2.0f64).ln() - LOG_SQRT_2PI);
        assert!((lp - expect).abs() < 1e-5, "{lp} vs {expect}");
    }

    #[test]
    fn gaussian_kl_matches_the_closed_form() {
        let old_mean = Tensor::of_slice(&[0.0f32, 1.0]).reshape(&[1, 2]);
        let old_ls = Tensor::of_slice(&[0.0f32, 0.0]).reshape(&[1, 2]);
        let new_mean = Tensor::of_slice(&[1.0f32, 1.0]).reshape(&[1, 2]);
        let new_ls = Tensor::of_slice(&[0.0f32, (2.0f32).ln()]);
        let kl = gaussian_kl(&old_mean, &old_ls, &new_mean, &new_ls).double_value(&[0]);
        // dim 0: N(0,1) || N(1,1) = 1/2; dim 1: N(1,1) || N(1,4) = ln 2 + 1/8 - 1/2
        let expect = 0.5 + (2.0f64).ln() + 0.125 - 0.5;
        assert!((kl - expect).abs() < 1e-5, "{kl} vs {expect}");
        let same = gaussian_kl(
            &old_mean,
            &old_ls,
            &old_mean,
            &Tensor::zeros(&[2], (Kind::Float, Device::Cpu)),
        );
        assert!(same.double_value(&[0]).abs() < 1e-7);
    }

    #[test]
    fn samples_have_the_policy_spread_and_are_seeded() {
        tch::manual_seed(0);
        let vs = nn::VarStore::new(Device::Cpu);
        let pi = GaussianPolicy::new(&(vs.root() / "actor"), 3, &[8], -1.0);
        let mean = Tensor::zeros(&[4000, 2], (Kind::Float, Device::Cpu));
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let (a, lp) = pi.sample(&mean, &mut rng);
        let xs: Vec<f32> = a.iter().map(|a| a[0]).collect();
        let var = xs.iter().map(|x| x * x).sum::<f32>() / xs.len() as f32;
        assert!(
            (var.sqrt() - (-1.0f32).exp()).abs() < 0.02,
            "std {}",
            var.sqrt()
        );
        assert!(lp.iter().all(|l| l.is_finite()));
        let mut rng2 = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        assert_eq!(pi.sample(&mean, &mut rng2).0, a);
    }
}
