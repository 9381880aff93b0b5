//! Checkpoints: weights, optimiser moments, config, counters and RNG state in one file,
//! written atomically and checksummed.
//!
//! Layout (format 2):
//!
//! ```text
//! "TRACO-SUMO-CKPT2"           16-byte magic
//! u64 LE  file length          the whole file, so a cut file says how much is missing
//! u64 LE  meta length
//! meta                         JSON CheckpointMeta
//! tensors                      libtorch's named-tensor stream (`var.<variable>` for weights,
//!                              `opt.<optimiser>.<variable>.{m,v}`, `opt.<optimiser>.steps`)
//! u32 LE  CRC-32 per 64 KiB block of everything above, in order
//! u32 LE  number of blocks
//! u32 LE  CRC-32 of the header's 32 bytes, the block CRCs and the block count
//! ```
//!
//! [`load`] checks the length and every block before it hands a byte to serde or libtorch,
//! so a cut or damaged file is one line naming the file and the damage ("truncated: 1048576
//! of 2013377 bytes", "damaged: bytes 98304-163839 do not match their checksum"), never a
//! config error from flipped bits, never libtorch's C++ backtrace. Format 1 (magic
//! `TRACO-SUMO-CKPT\n`, no length, no checksums) still loads.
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

/// Format 1: no file length, no checksums.
const MAGIC_V1: &[u8] = b"TRACO-SUMO-CKPT\n";
const MAGIC: &[u8; 16] = b"TRACO-SUMO-CKPT2";
/// Magic, file length, meta length.
const HEADER_LEN: usize = 32;
/// Bytes per checksummed block.
const BLOCK: usize = 64 * 1024;
/// Version of the checkpoint layout (the module doc's format 2).
pub const FORMAT_VERSION: u32 = 2;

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
    /// The update's own stream under overlapped sampling (absent in checkpoints written
    /// before it existed: the stream then restarts from its seed).
    #[serde(default)]
    pub update_rng: Option<RngState>,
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
        let mut config = LearnConfig::from_toml_str(&self.config_toml)?;
        // A checkpoint written before overlapped sampling existed has no `overlap` key: its
        // run collected, then updated, and a resume keeps that schedule.
        let has_overlap = self
            .config_toml
            .parse::<toml::Table>()
            .is_ok_and(|t| t.contains_key("overlap"));
        if !has_overlap {
            config.overlap = false;
        }
        config.resolve()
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

/// Serialises a checkpoint into bytes (format 2, see the module doc).
pub fn encode(learner: &dyn Learner, meta: &CheckpointMeta) -> Result<Vec<u8>, LearnError> {
    let json = serde_json::to_vec(meta).expect("checkpoint meta serialises");
    let mut tensors = Vec::new();
    Tensor::save_multi_to_stream(&named_tensors(learner), &mut tensors)?;
    let body_len = HEADER_LEN + json.len() + tensors.len();
    let blocks = body_len.div_ceil(BLOCK);
    let file_len = body_len + 4 * blocks + 8;
    let mut bytes = Vec::with_capacity(file_len);
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&(file_len as u64).to_le_bytes());
    bytes.extend_from_slice(&(json.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&json);
    bytes.extend_from_slice(&tensors);
    let mut footer = Vec::with_capacity(4 * blocks + 4);
    for block in bytes.chunks(BLOCK) {
        footer.extend_from_slice(&crc32fast::hash(block).to_le_bytes());
    }
    footer.extend_from_slice(&(blocks as u32).to_le_bytes());
    let footer_crc = footer_checksum(&bytes[..HEADER_LEN], &footer);
    bytes.extend_from_slice(&footer);
    bytes.extend_from_slice(&footer_crc.to_le_bytes());
    debug_assert_eq!(bytes.len(), file_len);
    Ok(bytes)
}

fn footer_checksum(header: &[u8], footer: &[u8]) -> u32 {
    let mut h = crc32fast::Hasher::new();
    h.update(header);
    h.update(footer);
    h.finalize()
}

/// Writes a checkpoint atomically to `path` (see the module doc).
pub fn save(path: &Path, learner: &dyn Learner, meta: &CheckpointMeta) -> Result<(), LearnError> {
    let bytes = encode(learner, meta)?;
    write_atomically(path, &bytes).map_err(|error| LearnError::CheckpointWrite {
        path: path.to_path_buf(),
        error,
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

/// Reads and checks a checkpoint file: any damage or cut is a [`LearnError::CheckpointRead`]
/// naming the file and what is wrong, in one line.
pub fn load(path: &Path) -> Result<LoadedCheckpoint, LearnError> {
    let fail = |reason: String| LearnError::CheckpointRead {
        path: path.to_path_buf(),
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| fail(e.to_string()))?;
    if bytes.starts_with(MAGIC_V1) {
        return decode_body(&bytes[MAGIC_V1.len()..], &[1]).map_err(fail);
    }
    let body = verified_body(&bytes).map_err(fail)?;
    decode_body(&body[MAGIC.len() + 8..], &[FORMAT_VERSION]).map_err(fail)
}

/// The header and payload of a format-2 file, once its length and checksums are right.
fn verified_body(bytes: &[u8]) -> Result<&[u8], String> {
    if !bytes.starts_with(MAGIC) {
        let what = if MAGIC.starts_with(&bytes[..bytes.len().min(MAGIC.len())]) {
            format!("truncated: {} bytes, not even a header", bytes.len())
        } else {
            "not a traco-sumo checkpoint (bad magic)".to_string()
        };
        return Err(what);
    }
    if bytes.len() < HEADER_LEN {
        return Err(format!(
            "truncated: {} bytes, not even a header",
            bytes.len()
        ));
    }
    let file_len = u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes"));
    if bytes.len() as u64 != file_len {
        return Err(if (bytes.len() as u64) < file_len {
            format!("truncated: {} of {file_len} bytes", bytes.len())
        } else {
            format!(
                "{} bytes where {file_len} were written (data appended, or the header is damaged)",
                bytes.len()
            )
        });
    }
    let damaged_table = || "damaged: its checksum table does not match".to_string();
    if bytes.len() < HEADER_LEN + 8 {
        return Err(damaged_table());
    }
    let n = bytes.len();
    let blocks = u32::from_le_bytes(bytes[n - 8..n - 4].try_into().expect("4 bytes")) as usize;
    let stored_crc = u32::from_le_bytes(bytes[n - 4..].try_into().expect("4 bytes"));
    let footer_len = blocks
        .checked_mul(4)
        .and_then(|b| b.checked_add(8))
        .filter(|&f| f <= n - HEADER_LEN)
        .ok_or_else(damaged_table)?;
    let body_len = n - footer_len;
    let footer = &bytes[body_len..n - 4];
    if body_len.div_ceil(BLOCK) != blocks
        || footer_checksum(&bytes[..HEADER_LEN], footer) != stored_crc
    {
        return Err(damaged_table());
    }
    let body = &bytes[..body_len];
    let mut bad: Vec<(usize, usize)> = Vec::new();
    for (i, block) in body.chunks(BLOCK).enumerate() {
        let stored = u32::from_le_bytes(footer[4 * i..4 * i + 4].try_into().expect("4 bytes"));
        if crc32fast::hash(block) != stored {
            let (start, end) = (i * BLOCK, i * BLOCK + block.len() - 1);
            match bad.last_mut() {
                Some(last) if last.1 + 1 == start => last.1 = end,
                _ => bad.push((start, end)),
            }
        }
    }
    if !bad.is_empty() {
        let shown: Vec<String> = bad
            .iter()
            .take(3)
            .map(|(a, b)| format!("{a}-{b}"))
            .collect();
        let more = if bad.len() > 3 {
            format!(" and {} more ranges", bad.len() - 3)
        } else {
            String::new()
        };
        return Err(format!(
            "damaged: bytes {}{more} do not match their checksum (the file changed after it was \
             written)",
            shown.join(", ")
        ));
    }
    Ok(body)
}

/// Meta length, meta and tensors (after the magic and, in format 2, the file length).
fn decode_body(rest: &[u8], versions: &[u32]) -> Result<LoadedCheckpoint, String> {
    if rest.len() < 8 {
        return Err("truncated header".into());
    }
    let len = u64::from_le_bytes(rest[..8].try_into().expect("8 bytes"));
    let rest = &rest[8..];
    if (rest.len() as u64) < len {
        return Err(format!(
            "truncated: meta says {len} bytes, {} left",
            rest.len()
        ));
    }
    let len = len as usize;
    let meta: CheckpointMeta =
        serde_json::from_slice(&rest[..len]).map_err(|e| format!("meta: {e}"))?;
    if !versions.contains(&meta.format_version) {
        return Err(format!(
            "format version {} (this build reads {versions:?} here)",
            meta.format_version
        ));
    }
    let tensors = Tensor::load_multi_from_stream(std::io::Cursor::new(&rest[len..]))
        .map_err(|e| format!("tensors: {}", first_line(&e.to_string())))?
        .into_iter()
        .collect();
    Ok(LoadedCheckpoint { meta, tensors })
}

/// libtorch's messages carry a C++ backtrace after their first line.
pub(crate) fn first_line(message: &str) -> &str {
    message.lines().next().unwrap_or("").trim_end()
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn a_checkpoint_from_before_overlap_resumes_without_it() {
        let meta = |toml: &str| CheckpointMeta {
            format_version: FORMAT_VERSION,
            config_toml: toml.to_string(),
            obs_size: 3,
            iteration: 1,
            counters: Default::default(),
            env_counters: Vec::new(),
            rng: RngState::of(&ChaCha8Rng::seed_from_u64(0)),
            update_rng: None,
        };
        assert!(!meta("seed = 1\n").config().unwrap().overlap);
        assert!(meta("overlap = true\n").config().unwrap().overlap);
        let now = LearnConfig::default().to_toml_string();
        assert!(
            meta(&now).config().unwrap().overlap,
            "today's configs say it"
        );
    }
}
