//! Network building blocks: a tanh MLP and the coordinator's masked cross-attention.
//!
//! Every block is built from an `nn::Path`, so its variables carry stable names
//! (`actor.layer0.weight`, `coordinator.attention.query.weight`, ...) and checkpoints stay
//! loadable.

use tch::nn::{self, Init, LinearConfig, Module};
use tch::{Kind, Tensor};

use super::buffer::NeighbourTable;

/// A linear layer with CleanRL's initialisation: orthogonal weights with `gain`, zero bias.
pub fn linear(p: nn::Path, input: i64, output: i64, gain: f64) -> nn::Linear {
    nn::linear(
        p,
        input,
        output,
        LinearConfig {
            ws_init: Init::Orthogonal { gain },
            bs_init: Some(Init::Const(0.0)),
            bias: true,
        },
    )
}

/// A multilayer perceptron with tanh between layers and a linear output.
#[derive(Debug)]
pub struct Mlp {
    layers: Vec<nn::Linear>,
}

impl Mlp {
    /// `hidden` widths, then an output layer of `output` units whose weights use
    /// `output_gain` (0.01 for a policy mean, 1 for a value, as in CleanRL).
    pub fn new(p: &nn::Path, input: i64, hidden: &[i64], output: i64, output_gain: f64) -> Self {
        let mut layers = Vec::with_capacity(hidden.len() + 1);
        let mut width = input;
        for (i, &h) in hidden.iter().enumerate() {
            layers.push(linear(p / format!("layer{i}"), width, h, 2f64.sqrt()));
            width = h;
        }
        layers.push(linear(p / "out", width, output, output_gain));
        Self { layers }
    }
}

impl Module for Mlp {
    fn forward(&self, x: &Tensor) -> Tensor {
        let last = self.layers.len() - 1;
        let mut h = x.shallow_clone();
        for (i, l) in self.layers.iter().enumerate() {
            h = l.forward(&h);
            if i < last {
                h = h.tanh();
            }
        }
        h
    }
}

/// Multi-head cross-attention from one query (the ego's observation) to a padded,
/// masked set of neighbour tokens.
///
/// A learned "empty" key/value slot is always present and never masked: an agent with zero
/// neighbours attends to it alone, so the softmax never sees a row of only `-inf` (no NaN),
/// and "nobody around" has a learned meaning. Padding slots get `-inf` scores, hence exactly
/// zero weight: their contents cannot change the output.
#[derive(Debug)]
pub struct CrossAttention {
    query: nn::Linear,
    key: nn::Linear,
    value: nn::Linear,
    out: nn::Linear,
    empty_key: Tensor,
    empty_value: Tensor,
    heads: i64,
    dim: i64,
}

impl CrossAttention {
    /// `query_size` -> attention over tokens of `token_size`, `dim` wide, `heads` heads.
    pub fn new(p: &nn::Path, query_size: i64, token_size: i64, dim: i64, heads: i64) -> Self {
        assert!(
            heads > 0 && dim % heads == 0,
            "dim must be a multiple of heads"
        );
        Self {
            query: linear(p / "query", query_size, dim, 1.0),
            key: linear(p / "key", token_size, dim, 1.0),
            value: linear(p / "value", token_size, dim, 1.0),
            out: linear(p / "out", dim, dim, 1.0),
            empty_key: p.var(
                "empty_key",
                &[dim],
                Init::Randn {
                    mean: 0.0,
                    stdev: 0.1,
                },
            ),
            empty_value: p.var("empty_value", &[dim], Init::Const(0.0)),
            heads,
            dim,
        }
    }

    /// Output width.
    pub fn dim(&self) -> i64 {
        self.dim
    }

    /// `query` `[N, Q]`, `tokens` `[N, M, T]`, `mask` `[N, M]` (1 real, 0 padding) ->
    /// `[N, dim]`. Also returns the attention weights `[N, heads, M + 1]` (the last slot is
    /// the empty slot).
    pub fn forward_with_weights(
        &self,
        query: &Tensor,
        tokens: &Tensor,
        mask: &Tensor,
    ) -> (Tensor, Tensor) {
        self.attend(
            query,
            self.key.forward(tokens),
            self.value.forward(tokens),
            mask,
        )
    }

    /// See [`CrossAttention::forward_with_weights`].
    pub fn forward(&self, query: &Tensor, tokens: &Tensor, mask: &Tensor) -> Tensor {
        self.forward_with_weights(query, tokens, mask).0
    }

    /// The same attention on a [`NeighbourTable`]: a token is [o_j, p_ij], so its key is
    /// W_o o_j + W_p p_ij + b with the key layer's own weights split by columns; W_o o_j is
    /// computed once per distinct observation and gathered per slot. Equal to
    /// [`CrossAttention::forward`] on the dense tokens (same parameters), at about 1/M of
    /// the projection cost.
    pub fn forward_table(&self, query: &Tensor, table: &NeighbourTable) -> Tensor {
        let d = table.observations.size()[1];
        let (n, m) = (table.index.size()[0], table.index.size()[1]);
        let index = table.index.reshape(&[-1]);
        let relative = table.relative.reshape(&[n * m, 2]);
        let project = |layer: &nn::Linear| {
            let mut of_obs = table.observations.matmul(&layer.ws.narrow(1, 0, d).tr());
            if let Some(b) = &layer.bs {
                of_obs += b;
            }
            of_obs
                .index_select(0, &index)
                .addmm(&relative, &layer.ws.narrow(1, d, 2).tr())
                .reshape(&[n, m, self.dim])
        };
        self.attend(query, project(&self.key), project(&self.value), &table.mask)
            .0
    }

    /// Attention of `query` over projected `keys` and `values` `[N, M, dim]`, plus the
    /// empty slot. Heads stay in the last axes (`[N, M, H, dh]`) and the products are
    /// broadcast multiplies and sums, not batched matmuls: with one query per agent a bmm
    /// is N x H BLAS calls on a 1 x dh row, and permuted copies of the `[N, M, dim]`
    /// tensors cost more than the arithmetic. The empty slot is scored on its own rather
    /// than concatenated to every agent's keys and values.
    fn attend(
        &self,
        query: &Tensor,
        keys: Tensor,
        values: Tensor,
        mask: &Tensor,
    ) -> (Tensor, Tensor) {
        let n = query.size()[0];
        let m = keys.size()[1];
        let (h, dh) = (self.heads, self.dim / self.heads);
        let q = (self.query.forward(query) / (dh as f64).sqrt()).reshape(&[n, 1, h, dh]);
        let sum_last = |t: Tensor| t.sum_dim_intlist(&[-1i64][..], false, Kind::Float);
        let scores = sum_last(&q * keys.reshape(&[n, m, h, dh])) // [N, M, H]
            .masked_fill(&mask.eq(0.0).unsqueeze(-1), f64::NEG_INFINITY);
        let empty_score = sum_last(&q * self.empty_key.reshape(&[1, 1, h, dh])); // [N, 1, H]
        let weights = Tensor::cat(&[scores, empty_score], 1).softmax(1, Kind::Float); // [N, M+1, H]
        let attended = (weights.narrow(1, 0, m).unsqueeze(-1) * values.reshape(&[n, m, h, dh]))
            .sum_dim_intlist(&[1i64][..], false, Kind::Float) // [N, H, dh]
            + weights.narrow(1, m, 1).squeeze_dim(1).unsqueeze(-1)
                * self.empty_value.reshape(&[1, h, dh]);
        (
            self.out.forward(&attended.reshape(&[n, self.dim])),
            weights.permute(&[0, 2, 1]),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tch::Device;

    fn setup() -> (nn::VarStore, CrossAttention) {
        tch::manual_seed(7);
        let vs = nn::VarStore::new(Device::Cpu);
        let att = CrossAttention::new(&(vs.root() / "att"), 3, 4, 8, 2);
        (vs, att)
    }

    fn max_abs_diff(a: &Tensor, b: &Tensor) -> f64 {
        (a - b).abs().max().double_value(&[])
    }

    #[test]
    fn attention_with_zero_neighbours_is_finite_and_uses_the_empty_slot() {
        let (_vs, att) = setup();
        let q = Tensor::randn(&[2, 3], (Kind::Float, Device::Cpu));
        let tokens = Tensor::randn(&[2, 5, 4], (Kind::Float, Device::Cpu)) * 100.0;
        let mask = Tensor::zeros(&[2, 5], (Kind::Float, Device::Cpu));
        let (out, w) = att.forward_with_weights(&q, &tokens, &mask);
        assert_eq!(out.size(), vec![2, 8]);
        assert!(
            bool::from(out.isfinite().all()),
            "NaN/inf with zero neighbours"
        );
        // All weight on the empty slot (index 5).
        let empty_w = w.select(2, 5);
        assert!(max_abs_diff(&empty_w, &Tensor::ones_like(&empty_w)) < 1e-6);
        // Also with M = 0 slots at all.
        let none = Tensor::zeros(&[2, 0, 4], (Kind::Float, Device::Cpu));
        let out0 = att.forward(
            &q,
            &none,
            &Tensor::zeros(&[2, 0], (Kind::Float, Device::Cpu)),
        );
        assert!(
            max_abs_diff(&out, &out0) < 1e-6,
            "padding-only equals no slots"
        );
    }

    #[test]
    fn padding_neighbours_do_not_change_the_output() {
        let (_vs, att) = setup();
        let q = Tensor::randn(&[1, 3], (Kind::Float, Device::Cpu));
        let real = Tensor::randn(&[1, 3, 4], (Kind::Float, Device::Cpu));
        // One real neighbour, then 3 real ones; each padded with garbage up to 6 slots.
        for k in [1i64, 3] {
            let used = real.narrow(1, 0, k);
            let exact_mask = Tensor::ones(&[1, k], (Kind::Float, Device::Cpu));
            let exact = att.forward(&q, &used, &exact_mask);
            let garbage = Tensor::randn(&[1, 6 - k, 4], (Kind::Float, Device::Cpu)) * 50.0;
            let padded = Tensor::cat(&[used.shallow_clone(), garbage], 1);
            let mask = Tensor::cat(
                &[
                    exact_mask,
                    Tensor::zeros(&[1, 6 - k], (Kind::Float, Device::Cpu)),
                ],
                1,
            );
            let out = att.forward(&q, &padded, &mask);
            assert!(
                max_abs_diff(&exact, &out) < 1e-5,
                "{k} neighbours: padding leaked"
            );
        }
        // And the real neighbours do matter (the test could fail).
        let one = att.forward(
            &q,
            &real.narrow(1, 0, 1),
            &Tensor::ones(&[1, 1], (Kind::Float, Device::Cpu)),
        );
        let three = att.forward(
            &q,
            &real,
            &Tensor::ones(&[1, 3], (Kind::Float, Device::Cpu)),
        );
        assert!(max_abs_diff(&one, &three) > 1e-4);
    }

    /// The table path (each distinct observation projected once) equals the dense path on
    /// the same neighbourhoods, values and gradients, padding and shared neighbours included.
    #[test]
    fn the_table_path_equals_the_dense_path() {
        use crate::env::api::AgentId;
        use crate::learn::buffer::{
            neighbour_table, neighbour_tensors, AgentState, NeighbourState,
        };
        let (vs, att) = setup();
        let obs: Vec<Vec<f32>> = (0..4)
            .map(|i| vec![0.1 * i as f32, 0.7 - 0.2 * i as f32])
            .collect();
        let states: Vec<AgentState> = (0..4)
            .map(|i| AgentState {
                obs: obs[i].clone(),
                // Agent i sees i of the others (agent 0 none), some farther than the radius.
                neighbours: (0..i)
                    .map(|j| NeighbourState {
                        id: AgentId(format!("a{j}")),
                        obs: obs[j].clone(),
                        relative_position: [3.0 * j as f32 - 2.0, 1.0],
                        distance: if j == 2 { 50.0 } else { 4.0 * j as f32 + 1.0 },
                        last_action: [0.0, 0.0],
                    })
                    .collect(),
            })
            .collect();
        let views: Vec<&AgentState> = states.iter().collect();
        let dense = neighbour_tensors(&views, None, 2, 3, 40.0);
        let table = neighbour_table(&views, 2, 3, 40.0);
        assert_eq!(
            table.observations.size()[0],
            3,
            "padding row + 2 distinct neighbours"
        );
        let q = Tensor::randn(&[4, 3], (Kind::Float, Device::Cpu));
        let a = att.forward(&q, &dense.tokens, &dense.mask);
        let b = att.forward_table(&q, &table);
        assert!(max_abs_diff(&a, &b) < 1e-5, "values differ");
        let grads = |out: Tensor| {
            for mut v in vs.trainable_variables() {
                v.zero_grad();
            }
            (out * Tensor::arange(8, (Kind::Float, Device::Cpu)))
                .sum(Kind::Float)
                .backward();
            vs.variables()
                .into_iter()
                .map(|(k, v)| (k, v.grad().copy()))
                .collect::<std::collections::BTreeMap<_, _>>()
        };
        // A minibatch's rows take a table of only the observations they use.
        let idx = Tensor::of_slice(&[1i64, 0]);
        let sub = table.rows(&idx);
        assert_eq!(
            sub.observations.size()[0],
            2,
            "the padding row and agent 0's"
        );
        let q_sub = q.index_select(0, &idx);
        let dense_sub = att.forward(
            &q_sub,
            &dense.tokens.index_select(0, &idx),
            &dense.mask.index_select(0, &idx),
        );
        assert!(
            max_abs_diff(&dense_sub, &att.forward_table(&q_sub, &sub)) < 1e-5,
            "rows differ"
        );
        let (ga, gb) = (
            grads(att.forward(&q, &dense.tokens, &dense.mask)),
            grads(att.forward_table(&q, &table)),
        );
        for ((name, x), (_, y)) in ga.iter().zip(&gb) {
            assert!(max_abs_diff(x, y) < 1e-4, "{name}: gradients differ");
        }
    }

    #[test]
    fn gradients_are_finite_with_zero_neighbours() {
        let (vs, att) = setup();
        let q = Tensor::randn(&[4, 3], (Kind::Float, Device::Cpu));
        let tokens = Tensor::zeros(&[4, 2, 4], (Kind::Float, Device::Cpu));
        let mask = Tensor::zeros(&[4, 2], (Kind::Float, Device::Cpu));
        att.forward(&q, &tokens, &mask).sum(Kind::Float).backward();
        for (name, v) in vs.variables() {
            let g = v.grad();
            if g.defined() {
                assert!(
                    bool::from(g.isfinite().all()),
                    "{name} has a non-finite gradient"
                );
            }
        }
    }
}
