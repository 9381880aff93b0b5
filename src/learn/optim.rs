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
    /// The first and second moments of all variables, flat in the order of `params`, so
    /// that a step is a dozen whole-buffer operations instead of a dozen per variable
    /// (TraCo has about 40 variables; per variable, Adam took 23 ms of a 190 ms update).
    first: Tensor,
    second: Tensor,
    /// Each variable's elements in the flat order.
    spans: Vec<std::ops::Range<i64>>,
    /// Each network's (top-level path's) elements in the flat order; the names are sorted,
    /// so a network's variables are contiguous (checked in [`Adam::new`]).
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
        let mut spans = Vec::with_capacity(params.len());
        let mut groups: Vec<(String, std::ops::Range<i64>)> = Vec::new();
        let mut offset = 0i64;
        for (name, t) in &params {
            let span = offset..offset + t.numel() as i64;
            match groups.last_mut() {
                Some((g, range)) if g == network_of(name) => range.end = span.end,
                _ => {
                    // A network split by the sort (a name such as `actor-x` between
                    // `actor` and `actor.w`) would be clipped as two.
                    debug_assert!(
                        groups.iter().all(|(g, _)| g != network_of(name)),
                        "network {} is not contiguous in the sorted names",
                        network_of(name)
                    );
                    groups.push((network_of(name).to_string(), span.clone()));
                }
            }
            offset = span.end;
            spans.push(span);
        }
        // The moments take the variables' kind and device (all alike in one VarStore).
        let options = params
            .first()
            .map_or((Kind::Float, tch::Device::Cpu), |(_, t)| {
                (t.kind(), t.device())
            });
        Self {
            learning_rate,
            beta1: 0.9,
            beta2: 0.999,
            eps,
            max_grad_norm,
            first: Tensor::zeros(&[offset], options),
            second: Tensor::zeros(&[offset], options),
            spans,
            groups,
            params,
            steps: 0,
        }
    }

    /// Variable `i`'s first and second moments, views into the flat buffers.
    fn moments(&self, i: usize) -> (Tensor, Tensor) {
        let (span, shape) = (&self.spans[i], self.params[i].1.size());
        let view = |flat: &Tensor| {
            flat.narrow(0, span.start, span.end - span.start)
                .view(shape.as_slice())
        };
        (view(&self.first), view(&self.second))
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
    /// before clipping. Variables without a gradient are left alone (moments included).
    ///
    /// The step works on runs of consecutive variables (in the sorted order) that have a
    /// gradient: each run's gradients are concatenated, and its moments are one slice of
    /// the flat buffers, so a step is a dozen operations per run plus one subtraction per
    /// variable, instead of a dozen per variable. Usually every variable has a gradient (one
    /// run); TraCo-nocaf's Q head never gets one (two runs).
    pub fn step(&mut self) -> Result<f64, LearnError> {
        let grads: Vec<Option<Tensor>> = self
            .params
            .iter()
            .map(|(_, p)| {
                let g = p.grad();
                g.defined().then_some(g)
            })
            .collect();
        // The runs: maximal ranges of consecutive variables with a gradient, each with its
        // elements in the flat order and its concatenated gradient.
        let mut runs: Vec<(std::ops::Range<usize>, std::ops::Range<i64>, Tensor)> = Vec::new();
        let mut i = 0;
        while i < grads.len() {
            let first = i;
            while i < grads.len() && grads[i].is_some() {
                i += 1;
            }
            if i > first {
                let flat = Tensor::cat(
                    &grads[first..i]
                        .iter()
                        .flatten()
                        .map(|g| g.reshape(&[-1]))
                        .collect::<Vec<_>>(),
                    0,
                );
                let elements = self.spans[first].start..self.spans[i - 1].end;
                runs.push((first..i, elements, flat));
            }
            i += 1;
        }
        // Squared norm per network over the runs, read back once.
        let parts: Vec<Tensor> = self
            .groups
            .iter()
            .map(|(_, g)| {
                let mut sum = Tensor::zeros(&[], (Kind::Double, tch::Device::Cpu));
                for (_, r, flat) in &runs {
                    let (lo, hi) = (g.start.max(r.start), g.end.min(r.end));
                    if lo < hi {
                        sum += flat
                            .narrow(0, lo - r.start, hi - lo)
                            .square()
                            .sum(Kind::Double);
                    }
                }
                sum
            })
            .collect();
        let group_sq = if parts.is_empty() {
            Vec::new()
        } else {
            Vec::<f64>::from(&Tensor::stack(&parts, 0))
        };
        let (scales, norm) = self.clip_scales(&group_sq)?;
        self.steps += 1;
        let bc1 = 1.0 - self.beta1.powi(self.steps as i32);
        let bc2 = 1.0 - self.beta2.powi(self.steps as i32);
        tch::no_grad(|| {
            for (vars, r, g) in &runs {
                for ((_, gr), scale) in self.groups.iter().zip(&scales) {
                    let (lo, hi) = (gr.start.max(r.start), gr.end.min(r.end));
                    if lo < hi && *scale != 1.0 {
                        let _ = g.narrow(0, lo - r.start, hi - lo).g_mul_scalar_(*scale);
                    }
                }
                let len = r.end - r.start;
                let mut m = self.first.narrow(0, r.start, len);
                let mut v = self.second.narrow(0, r.start, len);
                let _ = m
                    .g_mul_scalar_(self.beta1)
                    .g_add_(&(g * (1.0 - self.beta1)));
                let _ = v
                    .g_mul_scalar_(self.beta2)
                    .g_add_(&(g.square() * (1.0 - self.beta2)));
                let denom = (&v / bc2).sqrt() + self.eps;
                let update = (&m / bc1) / denom * self.learning_rate;
                for k in vars.clone() {
                    let (span, p) = (&self.spans[k], &mut self.params[k].1);
                    let part = update.narrow(0, span.start - r.start, span.end - span.start);
                    let _ = p.g_sub_(&part.view(p.size().as_slice()));
                }
            }
        });
        Ok(norm)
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

    /// The moments as named tensors (`<prefix>.<var>.m`, `.v`) and the step count.
    pub fn state_tensors(&self, prefix: &str) -> Vec<(String, Tensor)> {
        let mut out = Vec::new();
        for (i, (name, _)) in self.params.iter().enumerate() {
            let (m, v) = self.moments(i);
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
        for (i, (name, p)) in self.params.iter().enumerate() {
            let (mut m, mut v) = self.moments(i);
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

    /// Adam as `torch.optim.Adam` with per-network clipping, variable by variable in plain
    /// Rust (f32 elements, f64 norms): the reference for the tensor implementation.
    struct ReferenceAdam {
        m: Vec<Vec<f32>>,
        v: Vec<Vec<f32>>,
        steps: i32,
    }

    impl ReferenceAdam {
        /// `grads[i]` is variable i's gradient (None: no gradient, left alone), `network[i]`
        /// its network; returns the new values.
        fn step(
            &mut self,
            values: &mut [Vec<f32>],
            grads: &[Option<Vec<f32>>],
            network: &[&str],
            (lr, eps, clip): (f64, f64, f64),
        ) {
            let mut sq: Vec<(&str, f64)> = Vec::new();
            for (g, n) in grads.iter().zip(network) {
                let Some(g) = g else { continue };
                let s: f64 = g.iter().map(|x| f64::from(*x) * f64::from(*x)).sum();
                match sq.iter_mut().find(|(k, _)| k == n) {
                    Some((_, t)) => *t += s,
                    None => sq.push((n, s)),
                }
            }
            self.steps += 1;
            let (b1, b2) = (0.9f64, 0.999f64);
            let bc1 = (1.0 - b1.powi(self.steps)) as f32;
            let bc2 = (1.0 - b2.powi(self.steps)) as f32;
            for (i, g) in grads.iter().enumerate() {
                let Some(g) = g else { continue };
                let norm = sq.iter().find(|(k, _)| *k == network[i]).unwrap().1.sqrt();
                let scale = if clip > 0.0 && norm > clip {
                    clip / (norm + 1e-6)
                } else {
                    1.0
                };
                for (k, g) in g.iter().enumerate() {
                    let g = g * scale as f32;
                    self.m[i][k] = self.m[i][k] * b1 as f32 + g * (1.0 - b1) as f32;
                    self.v[i][k] = self.v[i][k] * b2 as f32 + g * g * (1.0 - b2) as f32;
                    let denom = (self.v[i][k] / bc2).sqrt() + eps as f32;
                    values[i][k] -= self.m[i][k] / bc1 / denom * lr as f32;
                }
            }
        }
    }

    /// The step against the reference: a network of two variables clipped, one under the
    /// clip, and a variable in the middle of the order whose first gradient comes at step 3
    /// (before, the step runs on two runs of variables, then on one); a variable without a
    /// gradient does not move.
    #[test]
    fn the_step_matches_a_reference_adam_with_and_without_gaps() {
        let names = ["actor.a", "actor.b", "critic.w", "q_tot.w", "v_tot.w"];
        let network = ["actor", "actor", "critic", "q_tot", "v_tot"];
        let init: [Vec<f32>; 5] = [
            vec![1.0, -2.0, 0.5, 3.0],
            vec![0.3, -0.7, 2.0],
            vec![0.1, -0.2],
            vec![5.0],
            vec![-1.5, 0.25],
        ];
        let vars: Vec<Tensor> = init
            .iter()
            .map(|v| Tensor::of_slice(v).set_requires_grad(true))
            .collect();
        let (lr, eps, clip) = (0.05, 1e-8, 1.0);
        let mut adam = Adam::new(
            names
                .iter()
                .zip(&vars)
                .map(|(n, t)| (n.to_string(), t.shallow_clone()))
                .collect(),
            lr,
            eps,
            clip,
        );
        let mut reference = ReferenceAdam {
            m: init.iter().map(|v| vec![0.0; v.len()]).collect(),
            v: init.iter().map(|v| vec![0.0; v.len()]).collect(),
            steps: 0,
        };
        let mut expected: Vec<Vec<f32>> = init.to_vec();
        for step in 1..=5 {
            adam.zero_grad();
            // The actor's gradient is far above the clip, the critic's below it (0.2 x
            // values of at most 0.2); the Q variable, between the critic and V in the
            // sorted order, joins the loss at step 3 (two runs of variables before, one
            // after).
            let mut loss = (vars[0].square().sum(Kind::Float) * 3.0)
                + (&vars[1] * 10.0).exp().sum(Kind::Float)
                + vars[2].square().sum(Kind::Float) * 0.1;
            loss += (&vars[4] * 2.0).sin().sum(Kind::Float);
            if step >= 3 {
                loss += vars[3].square().sum(Kind::Float);
            }
            loss.backward();
            let grads: Vec<Option<Vec<f32>>> = vars
                .iter()
                .map(|t| {
                    let g = t.grad();
                    g.defined().then(|| Vec::<f32>::from(&g))
                })
                .collect();
            assert_eq!(grads[3].is_some(), step >= 3);
            adam.step().unwrap();
            reference.step(&mut expected, &grads, &network, (lr, eps, clip));
            for ((t, want), name) in vars.iter().zip(&expected).zip(names) {
                let got = Vec::<f32>::from(t);
                for (g, w) in got.iter().zip(want) {
                    assert!(
                        (g - w).abs() <= 1e-6 * w.abs().max(1.0),
                        "step {step}, {name}: {got:?} against {want:?}"
                    );
                }
            }
        }
        assert_ne!(Vec::<f32>::from(&vars[2]), init[2], "the critic moved");
        assert_ne!(Vec::<f32>::from(&vars[4]), init[4], "V moved");
        assert_eq!(adam.steps(), 5);
    }

    #[test]
    fn an_empty_group_steps_without_error() {
        let mut adam = Adam::new(Vec::new(), 0.1, 1e-8, 0.0);
        assert_eq!(adam.step().unwrap(), 0.0);
        assert_eq!(adam.steps(), 1);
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
