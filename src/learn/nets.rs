//! Network building blocks: a tanh MLP and the coordinator's masked cross-attention.
//!
//! Every block is built from an `nn::Path`, so its variables carry stable names
//! (`actor.layer0.weight`, `coordinator.attention.query.weight`, ...) and checkpoints stay
//! loadable.

use tch::nn::{self, Init, LinearConfig, Module};
use tch::{Kind, Tensor};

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
        let n = query.size()[0];
        let m = tokens.size()[1];
        let dh = self.dim / self.heads;
        let empty = |slot: &Tensor| {
            slot.reshape(&[1, 1, self.dim])
                .expand(&[n, 1, self.dim], false)
        };
        // [N, M + 1, dim] with the empty slot last.
        let keys = Tensor::cat(&[self.key.forward(tokens), empty(&self.empty_key)], 1);
        let values = Tensor::cat(&[self.value.forward(tokens), empty(&self.empty_value)], 1);
        let split =
            |t: Tensor, len: i64| t.reshape(&[n, len, self.heads, dh]).permute(&[0, 2, 1, 3]);
        let q = split(self.query.forward(query).reshape(&[n, 1, self.dim]), 1); // [N,H,1,dh]
        let k = split(keys, m + 1); // [N,H,M+1,dh]
        let v = split(values, m + 1);
        let scores = q.matmul(&k.transpose(-2, -1)) / (dh as f64).sqrt(); // [N,H,1,M+1]
        let valid = Tensor::cat(
            &[
                mask.to_kind(Kind::Float),
                Tensor::ones(&[n, 1], (Kind::Float, mask.device())),
            ],
            1,
        );
        let padding = valid.eq(0.0).reshape(&[n, 1, 1, m + 1]);
        let weights = scores
            .masked_fill(&padding, f64::NEG_INFINITY)
            .softmax(-1, Kind::Float);
        let attended = weights
            .matmul(&v)
            .permute(&[0, 2, 1, 3])
            .reshape(&[n, self.dim]);
        (
            self.out.forward(&attended),
            weights.reshape(&[n, self.heads, m + 1]),
        )
    }

    /// See [`CrossAttention::forward_with_weights`].
    pub fn forward(&self, query: &Tensor, tokens: &Tensor, mask: &Tensor) -> Tensor {
        self.forward_with_weights(query, tokens, mask).0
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
