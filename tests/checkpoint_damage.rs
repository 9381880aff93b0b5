//! Checkpoints say when they are damaged: 4 KB of random bytes anywhere, a cut, a damaged
//! header or checksum table are one line naming the file and the damage, never a silent
//! load, a config error from flipped bits, or libtorch's C++ backtrace. Format-1 files (no
//! checksums) still load.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};
use std::process::Command;
use traco_sumo::env::synthetic::{SyntheticConfig, SyntheticTrack};
use traco_sumo::learn::trainer::Trainer;
use traco_sumo::learn::{checkpoint, AlgorithmName, LearnConfig, LearnError};

const BIN: &str = env!("CARGO_BIN_EXE_traco-sumo");

/// A checkpoint of about 2.5 MB (the offsets go up to 1.9 MB), after one iteration.
fn big_checkpoint(dir: &Path) -> PathBuf {
    let mut c = LearnConfig {
        algorithm: AlgorithmName::Traco,
        seed: 2,
        ..Default::default()
    };
    c.network.hidden = vec![384, 384];
    c.ppo.train_batch = 128;
    c.ppo.minibatch = 64;
    c.ppo.epochs = 1;
    let mut trainer = Trainer::new(SyntheticTrack::new(SyntheticConfig::default()), c).unwrap();
    trainer.train(1, &mut |_| {}).unwrap();
    let path = dir.join("last.ckpt");
    trainer.save_checkpoint(&path).unwrap();
    let len = std::fs::metadata(&path).unwrap().len();
    assert!(
        len > 1_904_096 + 4096,
        "checkpoint of {len} bytes is too small"
    );
    path
}

fn read_error(path: &Path) -> String {
    match checkpoint::load(path) {
        Err(e @ LearnError::CheckpointRead { .. }) => e.to_string(),
        Err(e) => panic!("wrong error: {e}"),
        Ok(_) => panic!("{} loaded", path.display()),
    }
}

fn one_line_naming(err: &str, path: &Path) {
    assert_eq!(err.lines().count(), 1, "more than one line:\n{err}");
    assert!(err.contains(&path.display().to_string()), "{err}");
    assert!(!err.contains("Exception raised"), "{err}");
}

#[test]
fn random_bytes_anywhere_are_named_damage() {
    let dir = tempfile::tempdir().unwrap();
    let good = big_checkpoint(dir.path());
    let bytes = std::fs::read(&good).unwrap();
    checkpoint::load(&good).expect("the undamaged checkpoint loads");
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    // The three offsets (one loaded silently, one as a NaN config error), the
    // header, and the last bytes (the checksum table).
    for offset in [100_000, 1_600_000, 1_900_000, 0, 20, bytes.len() - 4096] {
        let mut damaged = bytes.clone();
        for b in &mut damaged[offset..offset + 4096] {
            *b = rng.gen();
        }
        let path = dir.path().join(format!("at-{offset}.ckpt"));
        std::fs::write(&path, &damaged).unwrap();
        let err = read_error(&path);
        one_line_naming(&err, &path);
        assert!(
            err.contains("damaged")
                || err.contains("not a traco-sumo checkpoint")
                || err.contains("truncated")
                || err.contains("were written"),
            "offset {offset}: {err}"
        );
        if (100_000..bytes.len() - 8192).contains(&offset) {
            // The message places the damage: the 64 KiB blocks that hold the new bytes.
            let first = offset / 65_536 * 65_536;
            assert!(
                err.contains(&format!("damaged: bytes {first}-")),
                "offset {offset}: {err}"
            );
        }
    }
    // One flipped bit is enough.
    let mut flipped = bytes.clone();
    flipped[1_234_567] ^= 0x10;
    let path = dir.path().join("bit.ckpt");
    std::fs::write(&path, &flipped).unwrap();
    assert!(read_error(&path).contains("damaged: bytes 1179648-1245183"));
}

#[test]
fn a_cut_checkpoint_says_how_much_is_missing() {
    let dir = tempfile::tempdir().unwrap();
    let good = big_checkpoint(dir.path());
    let bytes = std::fs::read(&good).unwrap();
    for keep in [bytes.len() / 2, bytes.len() - 1, 40, 10, 0] {
        let path = dir.path().join(format!("cut-{keep}.ckpt"));
        std::fs::write(&path, &bytes[..keep]).unwrap();
        let err = read_error(&path);
        one_line_naming(&err, &path);
        if keep >= 32 {
            assert!(
                err.contains(&format!("truncated: {keep} of {} bytes", bytes.len())),
                "{err}"
            );
        } else {
            assert!(err.contains("truncated"), "{err}");
        }
    }
    let mut longer = bytes.clone();
    longer.extend_from_slice(b"junk");
    let path = dir.path().join("longer.ckpt");
    std::fs::write(&path, &longer).unwrap();
    assert!(read_error(&path).contains("were written"));
}

/// Rewrites a format-2 checkpoint as format 1 (what earlier builds wrote).
fn as_format_1(v2: &[u8]) -> Vec<u8> {
    let meta_len = u64::from_le_bytes(v2[24..32].try_into().unwrap()) as usize;
    let meta = String::from_utf8(v2[32..32 + meta_len].to_vec()).unwrap();
    let meta = meta.replace("\"format_version\":2", "\"format_version\":1");
    let blocks = u32::from_le_bytes(v2[v2.len() - 8..v2.len() - 4].try_into().unwrap()) as usize;
    let tensors = &v2[32 + meta_len..v2.len() - 4 * blocks - 8];
    let mut v1 = b"TRACO-SUMO-CKPT\n".to_vec();
    v1.extend_from_slice(&(meta.len() as u64).to_le_bytes());
    v1.extend_from_slice(meta.as_bytes());
    v1.extend_from_slice(tensors);
    v1
}

#[test]
fn format_1_checkpoints_still_load_and_a_cut_one_is_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let good = big_checkpoint(dir.path());
    let v2 = checkpoint::load(&good).unwrap();
    let v1_bytes = as_format_1(&std::fs::read(&good).unwrap());
    let v1_path = dir.path().join("v1.ckpt");
    std::fs::write(&v1_path, &v1_bytes).unwrap();
    let v1 = checkpoint::load(&v1_path).expect("format 1 loads");
    assert_eq!(v1.meta.format_version, 1);
    assert_eq!(v1.meta.iteration, v2.meta.iteration);
    assert_eq!(v1.tensors.len(), v2.tensors.len());
    for (name, t) in &v2.tensors {
        assert!(t.equal(&v1.tensors[name]), "{name}");
    }
    // Cut in its tensors: libtorch's error, first line only.
    let cut = dir.path().join("v1-cut.ckpt");
    std::fs::write(&cut, &v1_bytes[..v1_bytes.len() / 2]).unwrap();
    let err = read_error(&cut);
    one_line_naming(&err, &cut);
    assert!(err.contains("tensors:"), "{err}");
}

#[test]
fn eval_and_resume_of_a_damaged_run_print_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("tiny.toml");
    std::fs::write(
        &cfg,
        "[run]\nsteps = 100\n\n[env]\nnet = \"synthetic\"\n\n[learn]\nalgorithm = \"ippo\"\n\n\
         [learn.ppo]\ntrain_batch = 128\nminibatch = 64\nepochs = 1\n\n[learn.network]\nhidden = [16, 16]\n",
    )
    .unwrap();
    let run = dir.path().join("run");
    let r = run.to_str().unwrap();
    let out = Command::new(BIN)
        .args(["train", "--config", cfg.to_str().unwrap(), "--out", r])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ckpt = run.join("checkpoints/last.ckpt");
    let mut bytes = std::fs::read(&ckpt).unwrap();
    let at = bytes.len() / 2;
    bytes[at] ^= 0xff;
    std::fs::write(&ckpt, &bytes).unwrap();
    for args in [
        vec!["eval", "--run", r],
        vec!["train", "--resume", r, "--steps", "300"],
    ] {
        let out = Command::new(BIN).args(&args).output().unwrap();
        assert!(!out.status.success());
        let stderr = String::from_utf8_lossy(&out.stderr);
        // The error and nothing after it (eval says what it evaluates first).
        let err = &stderr[stderr.find("error: ").expect("an error line")..];
        let err = err.trim_end();
        assert_eq!(err.lines().count(), 1, "{args:?}:\n{stderr}");
        assert!(
            err.starts_with("error: ")
                && err.contains(&ckpt.display().to_string())
                && err.contains("damaged: bytes"),
            "{args:?}: {err}"
        );
    }
}
