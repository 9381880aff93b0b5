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
    /// The first and second moments of all variables, flat in the order of `params`:
    /// when every variable has a gradient, one step is a dozen whole-buffer operations
    /// instead of a dozen per variable (TraCo has about 40 variables, and at a [64, 64]
    /// minibatch the per-variable steps cost as much as the actor's backward).
    first_flat: Tensor,
    second_flat: Tensor,
    /// Per-variable views into the flat moments (the checkpoint's named tensors).
    first: Vec<Tensor>,
    second: Vec<Tensor>,
    /// Each network's (top-level path's) range in the flat order; the names are sorted,
    /// so a network's variables are contiguous.
    groups: Vec<(String, std::ops::Range<i64>)>,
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
        let total: i64 = params.iter().map(|(_, t)| t.numel() as i64).sum();
        let zeros = || Tensor::zeros(&[total], (Kind::Float, tch::Device::Cpu));
        let (first_flat, second_flat) = (zeros(), zeros());
        let mut groups: Vec<(String, std::ops::Range<i64>)> = Vec::new();
        let (mut first, mut second) = (Vec::new(), Vec::new());
        let mut offset = 0i64;
        for (name, t) in &params {
            let len = t.numel() as i64;
            first.push(first_flat.narrow(0, offset, len).view(t.size().as_slice()));
            second.push(second_flat.narrow(0, offset, len).view(t.size().as_slice()));
            match groups.last_mut() {
                Some((g, range)) if g == network_of(name) => range.end = offset + len,
                _ => groups.push((network_of(name).to_string(), offset..offset + len)),
            }
            offset += len;
        }
        Self {
            learning_rate,
            beta1: 0.9,
            beta2: 0.999,
            eps,
            max_grad_norm,
            first_flat,
            second_flat,
            first,
            second,
            groups,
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
        if grads.iter().all(Option::is_some) && !grads.is_empty() {
            let flat = Tensor::cat(
                &grads
                    .iter()
                    .flatten()
                    .map(|g| g.reshape(&[-1]))
                    .collect::<Vec<_>>(),
                0,
            );
            self.step_flat(flat)
        } else {
            self.step_each(&grads)
        }
    }

    /// Per-network clip scales from the squared norms, and the global norm.
    fn clip_scales(&self, group_sq: &[f64]) -> Result<(Vec<f64>, f64), LearnError> {
        let norm = group_sq.iter().sum::<f64>().sqrt();
        if !norm.is_finite() {
            return Err(LearnError::NonFinite(format!("gradient norm is {norm}")));
        }
        let scales = group_sq
            .iter()
            .map(|s| {
                let group_norm = s.sqrt();
                if self.max_grad_norm > 0.0 && group_norm > self.max_grad_norm {
                    self.max_grad_norm / (group_norm + 1e-6)
                } else {
                    1.0
                }
            })
            .collect();
        Ok((scales, norm))
    }

    /// The step when every variable has a gradient, on the flat gradient (`params` order).
    fn step_flat(&mut self, g: Tensor) -> Result<f64, LearnError> {
        let sq = g.square();
        let group_sq = Tensor::stack(
            &self
                .groups
                .iter()
                .map(|(_, r)| sq.narrow(0, r.start, r.end - r.start).sum(Kind::Double))
                .collect::<Vec<_>>(),
            0,
        );
        let (scales, norm) = self.clip_scales(&Vec::<f64>::from(&group_sq))?;
        self.steps += 1;
        let bc1 = 1.0 - self.beta1.powi(self.steps as i32);
        let bc2 = 1.0 - self.beta2.powi(self.steps as i32);
        tch::no_grad(|| {
            for ((_, r), scale) in self.groups.iter().zip(&scales) {
                if *scale != 1.0 {
                    let _ = g.narrow(0, r.start, r.end - r.start).g_mul_scalar_(*scale);
                }
            }
            let m = &mut self.first_flat;
            let v = &mut self.second_flat;
            let _ = m
                .g_mul_scalar_(self.beta1)
                .g_add_(&(&g * (1.0 - self.beta1)));
            let _ = v
                .g_mul_scalar_(self.beta2)
                .g_add_(&(g.square() * (1.0 - self.beta2)));
            let denom = (&*v / bc2).sqrt() + self.eps;
            let update = (&*m / bc1) / denom * self.learning_rate;
            let mut offset = 0i64;
            for (_, p) in self.params.iter_mut() {
                let len = p.numel() as i64;
                let _ = p.g_sub_(&update.narrow(0, offset, len).view(p.size().as_slice()));
                offset += len;
            }
        });
        Ok(norm)
    }

    /// The step variable by variable (some variables have no gradient: a network the loss
    /// does not reach, such as TraCo-nocaf's Q head).
    fn step_each(&mut self, grads: &[Option<Tensor>]) -> Result<f64, LearnError> {
        // Squared norm per network, read back once (a read per variable cost more than
        // the Adam math).
        let mut offset = 0i64;
        let mut group_of = Vec::with_capacity(grads.len());
        let mut group_sq: Vec<Option<Tensor>> = self.groups.iter().map(|_| None).collect();
        for ((_, p), g) in self.params.iter().zip(grads) {
            let k = self
                .groups
                .iter()
                .position(|(_, r)| r.contains(&offset))
                .unwrap_or(0);
            group_of.push(k);
            offset += p.numel() as i64;
            let Some(g) = g else { continue };
            let sq = g.square().sum(Kind::Double);
            group_sq[k] = Some(match group_sq[k].take() {
                Some(s) => s + sq,
                None => sq,
            });
        }
        let sq = Tensor::stack(
            &group_sq
                .iter()
                .map(|t| {
                    t.as_ref().map_or_else(
                        || Tensor::zeros(&[], (Kind::Double, tch::Device::Cpu)),
                        Tensor::shallow_clone,
                    )
                })
                .collect::<Vec<_>>(),
            0,
        );
        let (scales, norm) = self.clip_scales(&Vec::<f64>::from(&sq))?;
        self.steps += 1;
        let bc1 = 1.0 - self.beta1.powi(self.steps as i32);
        let bc2 = 1.0 - self.beta2.powi(self.steps as i32);
        tch::no_grad(|| {
            for ((((_, p), g), (m, v)), k) in self
                .params
                .iter_mut()
                .zip(grads)
                .zip(self.first.iter_mut().zip(self.second.iter_mut()))
                .zip(&group_of)
            {
                let Some(g) = g else { continue };
                let g = g * scales[*k];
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
            // Copies: a view would save the whole flat buffer's storage with it.
            out.push((format!("{prefix}.{name}.m"), m.copy()));
            out.push((format!("{prefix}.{name}.v"), v.copy()));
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

    /// The flat step (every variable has a gradient) and the per-variable one (some do
    /// not) move the same variables identically, clip included; a variable without a
    /// gradient does not move.
    #[test]
    fn the_flat_step_equals_the_per_variable_step() {
        let make = || {
            (
                Tensor::of_slice(&[1.0f32, -2.0, 0.5, 3.0])
                    .reshape(&[2, 2])
                    .set_requires_grad(true),
                Tensor::of_slice(&[0.3f32, 0.7]).set_requires_grad(true),
            )
        };
        let (xa, ya) = make();
        let (xb, yb) = make();
        let unused = Tensor::of_slice(&[5.0f32]).set_requires_grad(true);
        let mut flat = Adam::new(
            vec![
                ("actor.w".into(), xa.shallow_clone()),
                ("critic.w".into(), ya.shallow_clone()),
            ],
            0.05,
            1e-8,
            2.0,
        );
        let mut each = Adam::new(
            vec![
                ("actor.w".into(), xb.shallow_clone()),
                ("critic.w".into(), yb.shallow_clone()),
                ("q_tot.w".into(), unused.shallow_clone()),
            ],
            0.05,
            1e-8,
            2.0,
        );
        let loss = |x: &Tensor, y: &Tensor| {
            (x.square().sum(Kind::Float) * 3.0 + (y * 10.0).exp().sum(Kind::Float)).backward()
        };
        for _ in 0..4 {
            flat.zero_grad();
            each.zero_grad();
            loss(&xa, &ya);
            loss(&xb, &yb);
            let (na, nb) = (flat.step().unwrap(), each.step().unwrap());
            assert!((na - nb).abs() < 1e-9 * na.max(1.0), "{na} vs {nb}");
        }
        assert_eq!(
            Vec::<f32>::from(&xa.reshape(&[-1])),
            Vec::<f32>::from(&xb.reshape(&[-1]))
        );
        assert_eq!(Vec::<f32>::from(&ya), Vec::<f32>::from(&yb));
        assert_eq!(unused.double_value(&[0]), 5.0);
        assert_ne!(Vec::<f32>::from(&ya), vec![0.3, 0.7]);
        // The checkpointed moments are per variable, whichever path made them.
        let moments = |a: &Adam| {
            a.state_tensors("main")
                .into_iter()
                .filter(|(n, _)| !n.starts_with("main.q_tot") && n != "main.steps")
                .map(|(n, t)| (n, Vec::<f32>::from(&t.reshape(&[-1]))))
                .collect::<Vec<_>>()
        };
        assert_eq!(moments(&flat), moments(&each));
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
