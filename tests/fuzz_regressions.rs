//! The fuzz targets' bodies (`fuzz/harness.rs`) on every committed input: the seed corpus
//! (`fuzz/seeds/<target>/`) and the inputs a fuzzer once crashed on
//! (`tests/fuzz_regressions/<target>/`). To keep a crash found by `make fuzz`: copy its
//! `fuzz/artifacts/<target>/crash-*` file into `tests/fuzz_regressions/<target>/`, fix the
//! bug, and this test holds it fixed.

#[path = "../fuzz/harness.rs"]
mod harness;

use std::path::{Path, PathBuf};

fn inputs(target: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<PathBuf> = [
        root.join("fuzz/seeds").join(target),
        root.join("tests/fuzz_regressions").join(target),
    ]
    .iter()
    .flat_map(|dir| std::fs::read_dir(dir).into_iter().flatten().flatten())
    .map(|e| e.path())
    .filter(|p| p.is_file())
    .collect();
    files.sort();
    files
}

fn run_all(target: &str, body: fn(&[u8])) -> usize {
    let files = inputs(target);
    for file in &files {
        let data = std::fs::read(file).unwrap();
        let outcome = std::panic::catch_unwind(|| body(&data));
        assert!(outcome.is_ok(), "{target} panics on {}", file.display());
    }
    files.len()
}

#[test]
fn the_fcd_reader_survives_every_committed_input() {
    assert!(
        run_all("fcd_reader", harness::fcd_reader) >= 5,
        "seed corpus missing"
    );
}

#[test]
fn the_net_reader_survives_every_committed_input() {
    assert!(
        run_all("net_reader", harness::net_reader) >= 4,
        "seed corpus missing"
    );
}

#[test]
fn the_reply_decoder_survives_every_committed_input() {
    assert!(
        run_all("reply_decoder", harness::reply_decoder) >= 3,
        "seed corpus missing"
    );
}
