//! Running normalisation of value targets (MAPPO's "ValueNorm", Yu et al. 2022): a value
//! network predicts its targets standardised by running statistics, and its outputs are
//! mapped back before they enter returns and advantages.
//!
//! Why: Adam moves each weight by about the learning rate per step, so a network whose
//! targets are in the hundreds (TraCo's domain returns sum the rewards of up to 16
//! neighbours) needs thousands of steps just to reach their scale, and meanwhile fits
//! nothing else. Standardised targets are of order 1 whatever the reward's scale.
//!
//! The statistics are a debiased exponential average of the batches' mean and mean square
//! (MAPPO's rule; with `beta` close to 1 the average of all batches so far, which moves
//! slowly enough that the network's outputs keep their meaning from one update to the
//! next). The price: after k updates the newest batch weighs about 1/k, so the statistics
//! lag returns that keep rising (the std then includes that drift). They are non-trainable
//! variables of the model, so checkpoints carry them; stored in f32, whose rounding (about
//! 1e-7 of the value per update) is far below what the targets' noise allows.

use tch::{nn, Tensor};

/// Running mean and standard deviation of a value network's targets.
#[derive(Debug)]
pub struct ValueNorm {
    /// [debiased weight, mean, mean square] as one variable `p/stats`.
    stats: Tensor,
    beta: f64,
}

/// The smallest standard deviation used, so that constant targets do not divide by 0.
const MIN_STD: f64 = 1e-2;

impl ValueNorm {
    /// Statistics under `p` (variable `p/stats`), starting empty (mean 0, std 1).
    pub fn new(p: &nn::Path, beta: f64) -> Self {
        Self {
            stats: p.zeros_no_train("stats", &[3]),
            beta,
        }
    }

    fn raw(&self) -> [f64; 3] {
        [0, 1, 2].map(|i| self.stats.double_value(&[i]))
    }

    /// Folds one batch of targets into the statistics.
    pub fn update(&mut self, targets: &[f32]) {
        if targets.is_empty() {
            return;
        }
        let n = targets.len() as f64;
        let mean = targets.iter().map(|&v| v as f64).sum::<f64>() / n;
        let mean_sq = targets.iter().map(|&v| (v as f64).powi(2)).sum::<f64>() / n;
        let [w, m, s] = self.raw();
        let b = self.beta;
        let next = [
            b * w + (1.0 - b),
            b * m + (1.0 - b) * mean,
            b * s + (1.0 - b) * mean_sq,
        ];
        tch::no_grad(|| {
            self.stats.copy_(&Tensor::of_slice(&next.map(|v| v as f32)));
        });
    }

    /// The debiased mean and standard deviation (0 and 1 before the first batch).
    pub fn mean_std(&self) -> (f64, f64) {
        let [w, m, s] = self.raw();
        if w <= 0.0 {
            return (0.0, 1.0);
        }
        let (mean, mean_sq) = (m / w, s / w);
        (mean, (mean_sq - mean * mean).max(0.0).sqrt().max(MIN_STD))
    }

    /// (x - mean) / std, element-wise.
    pub fn normalise(&self, x: &[f32]) -> Vec<f32> {
        let (mean, std) = self.mean_std();
        x.iter()
            .map(|&v| ((v as f64 - mean) / std) as f32)
            .collect()
    }

    /// x * std + mean: a network output in target units.
    pub fn denormalise(&self, x: &Tensor) -> Tensor {
        let (mean, std) = self.mean_std();
        x * std + mean
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_statistics_are_the_debiased_average_of_the_batches() {
        let vs = nn::VarStore::new(tch::Device::Cpu);
        let mut norm = ValueNorm::new(&vs.root(), 0.5);
        assert_eq!(norm.mean_std(), (0.0, 1.0));
        norm.update(&[100.0, 300.0]); // mean 200, mean square 50,000
        let (m, s) = norm.mean_std();
        assert!(
            (m - 200.0).abs() < 1e-3 && (s - 100.0).abs() < 1e-3,
            "{m} {s}"
        );
        norm.update(&[0.0, 0.0]);
        // weights 0.25 (first) and 0.5 (second) over 0.75: mean 200 / 3, mean square 50,000 / 3
        let (m, s) = norm.mean_std();
        let expected_std = (50_000.0f64 / 3.0 - (200.0f64 / 3.0).powi(2)).sqrt();
        assert!((m - 200.0 / 3.0).abs() < 1e-2, "{m}");
        assert!((s - expected_std).abs() < 1e-2, "{s} {expected_std}");
        let back = norm.denormalise(&Tensor::of_slice(&norm.normalise(&[5.0, -7.0])));
        let back = crate::learn::buffer::to_vec(&back);
        assert!(
            (back[0] - 5.0).abs() < 1e-3 && (back[1] + 7.0).abs() < 1e-3,
            "{back:?}"
        );
        norm.update(&[]);
        assert!((norm.mean_std().0 - 200.0 / 3.0).abs() < 1e-2);
        let mut constant = ValueNorm::new(&(vs.root() / "c"), 0.9);
        constant.update(&[4.0, 4.0]);
        assert_eq!(constant.mean_std().1, MIN_STD);
        assert!(vs.variables().contains_key("stats") && vs.variables().contains_key("c.stats"));
    }
}
