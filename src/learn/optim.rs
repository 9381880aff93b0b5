//! Adam whose state can be checkpointed.
//!
//! tch 0.10's `nn::Optimizer` keeps its moment estimates inside libtorch where they cannot
//! be read or written, so a resumed run would restart Adam from zero. This small Adam
//! (Kingma & Ba, with bias correction, as `torch.optim.Adam`) keeps its moments as named
//! tensors that [`super::checkpoint`] saves and restores. Gradient-norm clipping, when on,
//! is applied per network (the variables under one top-level path: `actor`, `critic`,
//! `coordinator`, ...), not over all of them at once: with one global norm the critics'
//! large value-loss gradients would set the actor's step size (RLlib, whose PPO produced
//! the reference numbers, does not clip at all by default).

use tch::{Kind, Tensor};

use super::LearnError;

/// Adam over a named group of variables.
#[derive(Debug)]
pub struct Adam {
    pub learning_rate: f64,
    pub beta1: f64,
    pub beta2: f64,
    pub eps: f64,
    /// Gradient-norm clip per network (0 = off).
    pub max_grad_norm: f64,
    params: Vec<(String, Tensor)>,
    first: Vec<Tensor>,
    second: Vec<Tensor>,
    steps: i64,
}

impl Adam {
    /// Adam over `params` (name, variable); the names key the checkpointed moments.
    pub fn new(
        mut params: Vec<(String, Tensor)>,
        learning_rate: f64,
        eps: f64,
        max_grad_norm: f64,
    ) -> Self {
        params.sort_by(|a, b| a.0.cmp(&b.0));
        let zeros =
            |p: &Vec<(String, Tensor)>| p.iter().map(|(_, t)| t.zeros_like()).collect::<Vec<_>>();
        Self {
            learning_rate,
            beta1: 0.9,
            beta2: 0.999,
            eps,
            max_grad_norm,
            first: zeros(&params),
            second: zeros(&params),
            params,
            steps: 0,
        }
    }

    /// Clears the gradients of the group's variables.
    pub fn zero_grad(&mut self) {
        for (_, p) in self.params.iter_mut() {
            p.zero_grad();
        }
    }

    /// The group's variables.
    pub fn params(&self) -> impl Iterator<Item = &Tensor> {
        self.params.iter().map(|(_, t)| t)
    }

    /// Number of steps taken.
    pub fn steps(&self) -> i64 {
        self.steps
    }

    /// One Adam step from the accumulated gradients; returns the global gradient norm
    /// before clipping. Variables without a gradient are left alone.
    pub fn step(&mut self) -> Result<f64, LearnError> {
        let grads: Vec<Option<Tensor>> = self
            .params
            .iter()
            .map(|(_, p)| {
                let g = p.grad();
                g.defined().then_some(g)
            })
            .collect();
        // Squared norm per network (top-level path), in the order of `params`: one tensor
        // per network, read back once (a read per variable cost more than the Adam math).
        let mut group_sq: Vec<(&str, Tensor)> = Vec::new();
        for ((name, _), g) in self.params.iter().zip(&grads) {
            let Some(g) = g else { continue };
            let sq = g.square().sum(Kind::Double);
            let group = network_of(name);
            match group_sq.iter_mut().find(|(n, _)| *n == group) {
                Some((_, s)) => *s += sq,
                None => group_sq.push((group, sq)),
            }
        }
        let groups: Vec<(&str, f64)> = if group_sq.is_empty() {
            Vec::new()
        } else {
            let all = Tensor::stack(
                &group_sq
                    .iter()
                    .map(|(_, t)| t.shallow_clone())
                    .collect::<Vec<_>>(),
                0,
            );
            let values = Vec::<f64>::from(&all);
            group_sq.iter().map(|(n, _)| *n).zip(values).collect()
        };
        let norm = groups.iter().map(|(_, s)| s).sum::<f64>().sqrt();
        if !norm.is_finite() {
            return Err(LearnError::NonFinite(format!("gradient norm is {norm}")));
        }
        let scale_of = |name: &str| {
            let group_norm = groups
                .iter()
                .find(|(n, _)| *n == network_of(name))
                .map_or(0.0, |(_, s)| s.sqrt());
            if self.max_grad_norm > 0.0 && group_norm > self.max_grad_norm {
                self.max_grad_norm / (group_norm + 1e-6)
            } else {
                1.0
            }
        };
        let scales: Vec<f64> = self.params.iter().map(|(n, _)| scale_of(n)).collect();
        self.steps += 1;
        let bc1 = 1.0 - self.beta1.powi(self.steps as i32);
        let bc2 = 1.0 - self.beta2.powi(self.steps as i32);
        tch::no_grad(|| {
            for ((((_, p), g), (m, v)), scale) in self
                .params
                .iter_mut()
                .zip(&grads)
                .zip(self.first.iter_mut().zip(self.second.iter_mut()))
                .zip(&scales)
            {
                let Some(g) = g else { continue };
                let g = g * *scale;
                let _ = m
                    .g_mul_scalar_(self.beta1)
                    .g_add_(&(&g * (1.0 - self.beta1)));
                let _ = v
                    .g_mul_scalar_(self.beta2)
                    .g_add_(&(g.square() * (1.0 - self.beta2)));
                let denom = (&*v / bc2).sqrt() + self.eps;
                let update = (&*m / bc1) / denom * self.learning_rate;
                let _ = p.g_sub_(&update);
            }
        });
        Ok(norm)
    }

    /// The moments as named tensors (`<prefix>.<var>.m`, `.v`) and the step count.
    pub fn state_tensors(&self, prefix: &str) -> Vec<(String, Tensor)> {
        let mut out = Vec::new();
        for ((name, _), (m, v)) in self.params.iter().zip(self.first.iter().zip(&self.second)) {
            out.push((format!("{prefix}.{name}.m"), m.shallow_clone()));
            out.push((format!("{prefix}.{name}.v"), v.shallow_clone()));
        }
        out.push((format!("{prefix}.steps"), Tensor::of_slice(&[self.steps])));
        out
    }

    /// Restores what [`Adam::state_tensors`] saved.
    pub fn load_state(
        &mut self,
        prefix: &str,
        tensors: &std::collections::HashMap<String, Tensor>,
    ) -> Result<(), LearnError> {
        let get = |key: String| {
            tensors.get(&key).ok_or_else(|| {
                LearnError::Torch(tch::TchError::TensorNameNotFound(key, "checkpoint".into()))
            })
        };
        for ((name, p), (m, v)) in self
            .params
            .iter()
            .zip(self.first.iter_mut().zip(self.second.iter_mut()))
        {
            let sm = get(format!("{prefix}.{name}.m"))?;
            let sv = get(format!("{prefix}.{name}.v"))?;
            if sm.size() != p.size() || sv.size() != p.size() {
                return Err(LearnError::Torch(tch::TchError::Shape(format!(
                    "optimiser moment {prefix}.{name}: {:?} in checkpoint, {:?} in model",
                    sm.size(),
                    p.size()
                ))));
            }
            tch::no_grad(|| {
                m.copy_(sm);
                v.copy_(sv);
            });
        }
        self.steps = get(format!("{prefix}.steps"))?.int64_value(&[0]);
        Ok(())
    }
}

/// The network a variable belongs to: the first component of its path (`actor.mean.l0.weight`
/// -> `actor`).
fn network_of(name: &str) -> &str {
    name.split('.').next().unwrap_or(name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::Device;

    #[test]
    fn adam_minimises_a_quadratic_like_torch() {
        let x = Tensor::of_slice(&[3.0f32, -2.0]).set_requires_grad(true);
        let mut adam = Adam::new(vec![("x".into(), x.shallow_clone())], 0.1, 1e-8, 0.0);
        // First Adam step moves each coordinate by lr against the sign of its gradient.
        adam.zero_grad();
        x.square().sum(Kind::Float).backward();
        adam.step().unwrap();
        let after: Vec<f32> = Vec::from(&x);
        assert!(
            (after[0] - 2.9).abs() < 1e-4 && (after[1] + 1.9).abs() < 1e-4,
            "{after:?}"
        );
        for _ in 0..300 {
            adam.zero_grad();
            x.square().sum(Kind::Float).backward();
            adam.step().unwrap();
        }
        assert!(x.abs().max().double_value(&[]) < 0.05);
        let state = adam.state_tensors("main");
        assert_eq!(state.len(), 3);
        let _ = Device::Cpu;
    }

    /// With clipping on, a network whose gradient is huge is clipped alone: the other
    /// network's step is what it would be without clipping.
    #[test]
    fn clipping_is_per_network() {
        let run = |clip: f64| {
            let a = Tensor::of_slice(&[1.0f32]).set_requires_grad(true);
            let c = Tensor::of_slice(&[1.0f32]).set_requires_grad(true);
            let mut adam = Adam::new(
                vec![
                    ("actor.w".into(), a.shallow_clone()),
                    ("critic.w".into(), c.shallow_clone()),
                ],
                0.1,
                1e-8,
                clip,
            );
            // Two Adam steps with gradients 1 (actor) and 1000 (critic), then 3 and 1000.
            for k in [1.0f64, 3.0] {
                adam.zero_grad();
                (&a * k + &c * 1000.0).sum(Kind::Float).backward();
                let norm = adam.step().unwrap();
                assert!((norm - (k * k + 1e6).sqrt()).abs() < 1e-3);
            }
            (a.double_value(&[0]), c.double_value(&[0]))
        };
        // Adam normalises each variable, so a clip shows only in how the steps' gradients
        // compare. Per network, the actor's gradients 1 and 3 are both clipped to 0.5: two
        // equal steps of lr (0.8 at the end). Unclipped (and under one global clip, which
        // the critic's 1000 dominates and which scales both steps alike) the actor moves
        // 0.1 + 0.092 (0.808).
        let (a_free, c_free) = run(0.0);
        let (a_clip, c_clip) = run(0.5);
        assert!((a_free - 0.808).abs() < 1e-3, "unclipped actor at {a_free}");
        assert!((a_clip - 0.8).abs() < 1e-4, "clipped actor at {a_clip}");
        // The critic's two gradients are equal (1000): clipped or not, the same steps.
        assert!((c_free - c_clip).abs() < 1e-6, "{c_free} vs {c_clip}");
    }
}
