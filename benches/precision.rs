//! Does a lower-precision path pay on this CPU? `cargo bench --bench precision [-- REPS]`.
//!
//! Times, in one run, the work that dominates an update: a [256, 256] tanh MLP's forward
//! and backward on a minibatch of 512 rows of 164 inputs (TraCo's actor; IPPO's is alike),
//! in float32 and in bfloat16 (weights and activations converted once, as an autocast
//! would; the fp32 master weights an optimiser would keep are not counted), plus the bare
//! matrix product. Prints milliseconds (median of REPS) and the bf16 / fp32 ratios, with
//! the CPU flags that decide it (AVX-512 BF16 and AMX make oneDNN's bf16 kernels fast;
//! without them bf16 is emulated).

use std::time::Instant;

use tch::{Device, Kind, Tensor};

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(|a, b| a.partial_cmp(b).unwrap());
    xs[xs.len() / 2]
}

fn time(reps: usize, mut f: impl FnMut()) -> f64 {
    f(); // warm-up: allocations, kernel selection
    let ms: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    median(ms)
}

/// Forward and backward of a 164 -> 256 -> 256 -> 2 tanh MLP in `kind`.
fn mlp_pass(kind: Kind, reps: usize) -> f64 {
    tch::manual_seed(0);
    let opts = (kind, Device::Cpu);
    let weights: Vec<Tensor> = [(164, 256), (256, 256), (256, 2)]
        .iter()
        .map(|&(i, o)| (Tensor::randn(&[i, o], opts) * 0.05).set_requires_grad(true))
        .collect();
    let x = Tensor::randn(&[512, 164], opts);
    time(reps, || {
        let mut h = x.shallow_clone();
        for (k, w) in weights.iter().enumerate() {
            h = h.matmul(w);
            if k + 1 < weights.len() {
                h = h.tanh();
            }
        }
        h.to_kind(Kind::Float).square().mean(Kind::Float).backward();
        for w in &weights {
            let mut g = w.grad();
            let _ = g.zero_();
        }
    })
}

fn matmul(kind: Kind, reps: usize) -> f64 {
    let opts = (kind, Device::Cpu);
    let a = Tensor::randn(&[512, 256], opts);
    let b = Tensor::randn(&[256, 256], opts);
    time(reps, || {
        let _ = a.matmul(&b);
    })
}

fn cpu_flags() -> String {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let flags = info
        .lines()
        .find(|l| l.starts_with("flags"))
        .unwrap_or_default();
    let wanted = ["avx2", "avx512f", "avx512_bf16", "amx_bf16", "amx_tile"];
    let have: Vec<&str> = wanted
        .iter()
        .copied()
        .filter(|w| flags.split_whitespace().any(|f| f == *w))
        .collect();
    let model = info
        .lines()
        .find(|l| l.starts_with("model name"))
        .and_then(|l| l.split(':').nth(1))
        .unwrap_or("?")
        .trim()
        .to_string();
    format!("{model}; flags present: {}", have.join(" "))
}

fn main() {
    traco_sumo::learn::blas::reexec_with_fast_kernel();
    // Only speed depends on it; glibc without the settings works as before.
    let _ = traco_sumo::learn::malloc::retain_freed_memory();
    let reps: usize = std::env::args()
        .skip(1)
        .find(|a| a != "--bench")
        .map(|s| s.parse().expect("reps"))
        .unwrap_or(20);
    tch::set_num_threads(1);
    traco_sumo::learn::blas::limit_threads(1);
    let (mm32, mm16) = (matmul(Kind::Float, reps), matmul(Kind::BFloat16, reps));
    let (mlp32, mlp16) = (mlp_pass(Kind::Float, reps), mlp_pass(Kind::BFloat16, reps));
    println!(
        "precision bench, 1 thread, median of {reps} ({})",
        cpu_flags()
    );
    println!(
        "matmul 512x256 @ 256x256: fp32 {mm32:.3} ms, bf16 {mm16:.3} ms, bf16/fp32 {:.2}",
        mm16 / mm32
    );
    println!(
        "MLP [256, 256] forward + backward, 512 rows: fp32 {mlp32:.3} ms, bf16 {mlp16:.3} ms, bf16/fp32 {:.2}",
        mlp16 / mlp32
    );
}
