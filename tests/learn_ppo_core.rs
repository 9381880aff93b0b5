//! The PPO core's controls, each shown to act: `target_kl` stops an update's epochs early,
//! the adaptive KL penalty holds the policy near the behaviour policy and its coefficient
//! follows the update's KL, and `max_grad_norm` reaches every algorithm's optimiser.
//! (Per-network clipping itself: `learn::optim` unit tests.)

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tch::{nn, Device, Kind, Tensor};
use traco_sumo::learn::buffer::action_matrix;
use traco_sumo::learn::config::PpoConfig;
use traco_sumo::learn::optim::Adam;
use traco_sumo::learn::policy::{decide, GaussianPolicy};
use traco_sumo::learn::ppo::{
    actor_terms, normalise, run_epochs, Behaviour, KlPenalty, MinibatchLoss,
};
use traco_sumo::learn::{build_learner, ActMode, AlgorithmName, LearnConfig, UpdateStats};

/// A fixed batch of 64 samples drawn from a small policy, with advantages that favour a
/// high first action component, and PPO updates on it.
struct Bench {
    vs: nn::VarStore,
    pi: GaussianPolicy,
    obs: Tensor,
    behaviour: Behaviour,
    adv: Tensor,
}

/// The batch draws from libtorch's process-global RNG: build one at a time, so that every
/// bench of a test holds the same batch.
static TORCH_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

impl Bench {
    fn new() -> Self {
        let _guard = TORCH_RNG.lock().unwrap_or_else(|e| e.into_inner());
        tch::manual_seed(3);
        let vs = nn::VarStore::new(Device::Cpu);
        let pi = GaussianPolicy::new(&(vs.root() / "actor"), 4, &[16], -0.5);
        let obs = Tensor::randn(&[64, 4], (Kind::Float, Device::Cpu));
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let d = decide(&pi, &obs, ActMode::Sample, &mut rng);
        let behaviour = Behaviour {
            actions: action_matrix(d.iter().map(|d| &d.raw_action)),
            log_prob: Tensor::of_slice(&d.iter().map(|d| d.log_prob).collect::<Vec<_>>()),
            mean: action_matrix(d.iter().map(|d| &d.dist.mean)),
            log_std: action_matrix(d.iter().map(|d| &d.dist.log_std)),
        };
        let adv = normalise(&behaviour.actions.select(1, 0));
        Self {
            vs,
            pi,
            obs,
            behaviour,
            adv,
        }
    }

    /// One update (`cfg.epochs` passes of minibatches) with Adam at `lr`; returns its
    /// stats, the number of minibatch losses built and the coefficient after it.
    fn update(&self, cfg: &PpoConfig, lr: f64) -> (UpdateStats, usize, f64) {
        let params: Vec<(String, Tensor)> = self
            .vs
            .variables()
            .into_iter()
            .filter(|(n, _)| n.starts_with("actor."))
            .collect();
        let mut opt = Adam::new(params, lr, 1e-5, 0.0);
        let mut penalty = KlPenalty::new(&(self.vs.root() / "ppo"), cfg);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut calls = 0;
        let rows = |t: &Tensor, idx: &Tensor| t.index_select(0, idx);
        let stats = run_epochs(cfg, 64, &mut rng, (&mut opt, &mut penalty), |idx| {
            calls += 1;
            let b = Behaviour {
                actions: rows(&self.behaviour.actions, idx),
                log_prob: rows(&self.behaviour.log_prob, idx),
                mean: rows(&self.behaviour.mean, idx),
                log_std: rows(&self.behaviour.log_std, idx),
            };
            let (s, entropy) = actor_terms(
                cfg,
                &self.pi,
                &rows(&self.obs, idx),
                &b,
                &rows(&self.adv, idx),
            );
            let zero = Tensor::zeros(&[], (Kind::Float, Device::Cpu));
            Ok(MinibatchLoss::compose(
                cfg,
                s,
                zero.shallow_clone(),
                entropy,
                zero,
                0.0,
            ))
        })
        .unwrap();
        (stats, calls, penalty.coeff())
    }
}

fn cfg() -> PpoConfig {
    PpoConfig {
        minibatch: 16,
        epochs: 5,
        kl_coeff: 0.0,
        ..Default::default()
    }
}

/// With `target_kl` set below what one epoch moves, the update stops after its first
/// epoch (4 minibatches of 16); off (0), it runs all 5 epochs.
#[test]
fn target_kl_stops_the_epochs_early() {
    let full = Bench::new().update(&cfg(), 1e-2);
    assert_eq!(full.1, 5 * 4, "all epochs without target_kl");
    assert!(full.0.approx_kl > 1e-4, "the policy moved: {:?}", full.0);
    let early = Bench::new().update(
        &PpoConfig {
            target_kl: 1e-6,
            ..cfg()
        },
        1e-2,
    );
    assert_eq!(early.1, 4, "one epoch, then the stop: {:?}", early.0);
    // A target the update never reaches does not stop it.
    let loose = Bench::new().update(
        &PpoConfig {
            target_kl: 1e3,
            ..cfg()
        },
        1e-2,
    );
    assert_eq!(loose.1, 5 * 4);
}

/// The same data and steps with a strong KL penalty end much closer to the behaviour
/// policy than without it.
#[test]
fn the_kl_penalty_holds_the_policy_near_the_behaviour_policy() {
    let free = Bench::new().update(&cfg(), 1e-2).0;
    let held = Bench::new()
        .update(
            &PpoConfig {
                kl_coeff: 200.0,
                ..cfg()
            },
            1e-2,
        )
        .0;
    eprintln!("KL without penalty {:e}, with {:e}", free.kl, held.kl);
    assert!(
        held.kl < 0.5 * free.kl,
        "KL {:e} with the penalty, {:e} without",
        held.kl,
        free.kl
    );
    assert_eq!(
        held.kl_coeff, 200.0,
        "the update reports the coefficient it used"
    );
}

/// After an update the coefficient follows RLlib's rule on that update's mean KL: x1.5
/// above 2 x target, x0.5 below target / 2, unchanged in between; 0 stays 0.
#[test]
fn the_kl_coefficient_adapts_to_the_update_kl() {
    let with_target = |kl_target: f64| {
        Bench::new().update(
            &PpoConfig {
                kl_coeff: 0.2,
                kl_target,
                ..cfg()
            },
            1e-2,
        )
    };
    let (stats, _, coeff) = with_target(1e-6);
    assert!(stats.kl > 2e-6, "{stats:?}");
    assert!((coeff - 0.3).abs() < 1e-6, "above target: {coeff}");
    let (stats, _, coeff) = with_target(1e3);
    assert!(stats.kl < 0.5e3);
    assert!((coeff - 0.1).abs() < 1e-6, "below target: {coeff}");
    // A target right at the update's KL: inside the band.
    let kl = with_target(1e-6).0.kl;
    let (stats, _, coeff) = with_target(kl);
    assert!((stats.kl - kl).abs() < 1e-9 * kl.max(1.0));
    assert!((coeff - 0.2).abs() < 1e-6, "inside the band: {coeff}");
    let off = Bench::new().update(&cfg(), 1e-2);
    assert_eq!(off.2, 0.0, "a zero coefficient stays off");
}

/// `ppo.max_grad_norm` reaches the main optimiser of every algorithm.
#[test]
fn max_grad_norm_reaches_every_algorithm() {
    for algorithm in AlgorithmName::ALL {
        let mut c = LearnConfig {
            algorithm,
            ..Default::default()
        };
        c.network.hidden = vec![8];
        c.ppo.max_grad_norm = 0.5;
        let mut learner = build_learner(&c, 7).unwrap();
        assert_eq!(
            learner.model_mut().optimiser("main").max_grad_norm,
            0.5,
            "{algorithm}"
        );
    }
}
