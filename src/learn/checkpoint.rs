//! Checkpoints: weights, optimiser moments, config, counters and RNG state in one file,
//! written atomically.
//!
//! Layout: the magic line `TRACO-SUMO-CKPT\n`, a little-endian `u64` length, that many
//! bytes of JSON [`CheckpointMeta`], then libtorch's named-tensor stream
//! (`var.<variable>` for weights, `opt.<optimiser>.<variable>.{m,v}` and
//! `opt.<optimiser>.steps` for Adam).
//!
//! Atomic write: the bytes go to a temporary file in the same folder (`.<name>.tmp`),
//! which is fsynced and then renamed over the target, and the folder is fsynced. A full
//! disk or an unwritable folder gives [`LearnError::CheckpointWrite`] and leaves the
//! previous checkpoint untouched (rename is atomic within a file system).

use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use tch::Tensor;

use super::collector::CollectorCounters;
use super::{LearnConfig, LearnError, Learner};

const MAGIC: &[u8] = b"TRACO-SUMO-CKPT\n";
/// Version of the checkpoint layout.
pub const FORMAT_VERSION: u32 = 1;

/// The RNG position, enough to continue the exact random stream.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RngState {
    pub seed: [u8; 32],
    pub stream: u64,
    /// `u128` word position, as a decimal string (JSON numbers are not 128-bit).
    pub word_pos: String,
}

impl RngState {
    pub fn of(rng: &ChaCha8Rng) -> Self {
        Self {
            seed: rng.get_seed(),
            stream: rng.get_stream(),
            word_pos: rng.get_word_pos().to_string(),
        }
    }

    pub fn restore(&self) -> Result<ChaCha8Rng, String> {
        use rand::SeedableRng;
        let mut rng = ChaCha8Rng::from_seed(self.seed);
        rng.set_stream(self.stream);
        rng.set_word_pos(
            self.word_pos
                .parse::<u128>()
                .map_err(|e| format!("rng word_pos: {e}"))?,
        );
        Ok(rng)
    }
}

/// Everything in a checkpoint except the tensors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckpointMeta {
    pub format_version: u32,
    /// The resolved learner config, as TOML.
    pub config_toml: String,
    pub obs_size: usize,
    /// Training iterations done.
    pub iteration: u64,
    /// Counters summed over the envs.
    pub counters: CollectorCounters,
    /// Counters of each env stepped side by side (empty in single-env checkpoints written
    /// before multi-env training existed: then `counters` is env 0's).
    #[serde(default)]
    pub env_counters: Vec<CollectorCounters>,
    pub rng: RngState,
}

impl CheckpointMeta {
    /// The counters of each env.
    pub fn per_env_counters(&self) -> Vec<CollectorCounters> {
        if self.env_counters.is_empty() {
            vec![self.counters]
        } else {
            self.env_counters.clone()
        }
    }

    pub fn config(&self) -> Result<LearnConfig, LearnError> {
        LearnConfig::from_toml_str(&self.config_toml)?.resolve()
    }
}

fn named_tensors(learner: &dyn Learner) -> Vec<(String, Tensor)> {
    let model = learner.model();
    let mut out: Vec<(String, Tensor)> = model
        .vs
        .variables()
        .into_iter()
        .map(|(n, t)| (format!("var.{n}"), t))
        .collect();
    for (name, opt) in &model.optimisers {
        out.extend(opt.state_tensors(&format!("opt.{name}")));
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// Serialises a checkpoint into bytes.
pub fn encode(learner: &dyn Learner, meta: &CheckpointMeta) -> Result<Vec<u8>, LearnError> {
    let json = serde_json::to_vec(meta).expect("checkpoint meta serialises");
    let mut bytes = Vec::new();
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&(json.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&json);
    Tensor::save_multi_to_stream(&named_tensors(learner), &mut bytes)?;
    Ok(bytes)
}

/// Writes a checkpoint atomically to `path` (see the module doc).
pub fn save(path: &Path, learner: &dyn Learner, meta: &CheckpointMeta) -> Result<(), LearnError> {
    let bytes = encode(learner, meta)?;
    write_atomically(path, &bytes).map_err(|source| LearnError::CheckpointWrite {
        path: path.to_path_buf(),
        source,
    })
}

/// Writes `bytes` to a temporary sibling of `path`, fsyncs it, renames it over `path` and
/// fsyncs the folder. On error the temporary file is removed and `path` is untouched.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "checkpoint path has no file name",
        )
    })?;
    let tmp = dir.join(format!(".{}.tmp", name.to_string_lossy()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)?;
        // Make the rename itself durable.
        std::fs::File::open(&dir)?.sync_all()
    })();
    if result.is_err() && tmp.is_file() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// A checkpoint read back: its meta and its named tensors.
pub struct LoadedCheckpoint {
    pub meta: CheckpointMeta,
    pub tensors: HashMap<String, Tensor>,
}

/// Reads and checks a checkpoint file.
pub fn load(path: &Path) -> Result<LoadedCheckpoint, LearnError> {
    let fail = |reason: String| LearnError::CheckpointRead {
        path: path.to_path_buf(),
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| fail(e.to_string()))?;
    if !bytes.starts_with(MAGIC) {
        return Err(fail("not a traco-sumo checkpoint (bad magic)".into()));
    }
    let rest = &bytes[MAGIC.len()..];
    if rest.len() < 8 {
        return Err(fail("truncated header".into()));
    }
    let len = u64::from_le_bytes(rest[..8].try_into().expect("8 bytes")) as usize;
    let rest = &rest[8..];
    if rest.len() < len {
        return Err(fail(format!(
            "truncated: meta says {len} bytes, {} left",
            rest.len()
        )));
    }
    let meta: CheckpointMeta =
        serde_json::from_slice(&rest[..len]).map_err(|e| fail(format!("meta: {e}")))?;
    if meta.format_version != FORMAT_VERSION {
        return Err(fail(format!(
            "format version {} (this build reads {FORMAT_VERSION})",
            meta.format_version
        )));
    }
    let tensors = Tensor::load_multi_from_stream(std::io::Cursor::new(&rest[len..]))
        .map_err(|e| fail(format!("tensors: {e}")))?
        .into_iter()
        .collect();
    Ok(LoadedCheckpoint { meta, tensors })
}

/// Copies a checkpoint's weights and optimiser state into a learner built from the same
/// config.
pub fn restore_into(
    learner: &mut dyn Learner,
    ckpt: &LoadedCheckpoint,
    path: &Path,
) -> Result<(), LearnError> {
    let fail = |reason: String| LearnError::CheckpointRead {
        path: path.to_path_buf(),
        reason,
    };
    let model = learner.model_mut();
    for (name, mut var) in model.vs.variables() {
        let src = ckpt
            .tensors
            .get(&format!("var.{name}"))
            .ok_or_else(|| fail(format!("missing variable {name}")))?;
        if src.size() != var.size() {
            return Err(fail(format!(
                "variable {name}: shape {:?} in file, {:?} in model",
                src.size(),
                var.size()
            )));
        }
        tch::no_grad(|| var.copy_(src));
    }
    for (name, opt) in model.optimisers.iter_mut() {
        opt.load_state(&format!("opt.{name}"), &ckpt.tensors)
            .map_err(|e| fail(format!("optimiser {name}: {e}")))?;
    }
    Ok(())
}
