//! Pictures: the tollgate renders its zones where the net puts them, and the CLI writes
//! a real PNG.

use std::path::Path;
use std::process::Command;

use traco_sumo::scenario::{draw, Scenario};

fn tollgate() -> Scenario {
    Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo_nets/tollgate.net.xml"),
        None,
    )
    .unwrap()
}

#[test]
fn booths_are_drawn_where_the_obstacles_are() {
    let s = tollgate();
    let (buf, w, h) = draw::render_rgb(&s, 800).unwrap();
    assert_eq!(buf.len(), (w * h * 3) as usize);
    let colours: std::collections::BTreeSet<&[u8]> = buf.chunks(3).collect();
    assert!(colours.len() > 8, "only {} colours", colours.len());
    // Map a booth centre to its pixel the same way the picture does: the bounds span the
    // width minus 16 px padding on each side, y is flipped below a 36 px header.
    let (lo, hi) = s.network.bounds().unwrap();
    let scale = (w - 32) as f64 / (hi.x - lo.x);
    let booth = &s.obstacles[0].rect.centre;
    let px = (16.0 + (booth.x - lo.x) * scale).round() as u32;
    let py = (52.0 + (hi.y - booth.y) * scale).round() as u32;
    let i = ((py * w + px) * 3) as usize;
    assert_eq!(
        &buf[i..i + 3],
        &[210, 30, 30],
        "booth pixel at ({px}, {py})"
    );
}

#[test]
fn the_cli_draws_a_png() {
    let tmp = tempfile::tempdir().unwrap();
    let png = tmp.path().join("tollgate.png");
    let net = Path::new(env!("CARGO_MANIFEST_DIR")).join("sumo_nets/tollgate.net.xml");
    let out = Command::new(env!("CARGO_BIN_EXE_traco-sumo"))
        .args(["nets", "draw"])
        .arg(&net)
        .arg("-o")
        .arg(&png)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    assert_eq!(width, 1400);
    assert!(bytes.len() > 10_000, "{} bytes", bytes.len());
}
