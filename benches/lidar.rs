//! Lidar micro-benchmark: one environment step's worth of scans (40 agents x 72 rays against
//! 40 vehicles, 8 toll booths and 4 road-edge polylines), timed with `std::time`.
//!
//! Run: `cargo bench --bench lidar`. Prints rays/s and environment steps/s for the culled scan
//! and for the exhaustive reference scan measured in the same run, and their ratio.

use std::hint::black_box;
use std::time::{Duration, Instant};

use nalgebra::Point2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use traco_sumo::env::geometry::{OrientedRect, Polyline};
use traco_sumo::env::lidar::{Lidar, LidarConfig, LidarScene};

const AGENTS: usize = 40;

struct Scene {
    vehicles: Vec<OrientedRect>,
    booths: Vec<OrientedRect>,
    edges: Vec<Polyline>,
}

/// A tollgate-like plaza: 150 m x 28 m, edges sampled every 5 m, booths in a row at x = 75.
fn scene() -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let vehicles = (0..AGENTS)
        .map(|_| {
            let c = Point2::new(rng.gen_range(0.0..150.0), rng.gen_range(-12.0..12.0));
            let heading = rng.gen_range(-0.3..0.3)
                + if rng.gen_bool(0.5) {
                    0.0
                } else {
                    std::f64::consts::PI
                };
            OrientedRect::new(c, heading, 4.515, 1.852).unwrap()
        })
        .collect();
    let booths = (0..8)
        .map(|i| {
            OrientedRect::new(Point2::new(75.0, -12.25 + 3.5 * i as f64), 0.0, 10.0, 1.0).unwrap()
        })
        .collect();
    let edge = |y: f64| {
        let pts: Vec<(f64, f64)> = (0..=30)
            .map(|i| (5.0 * i as f64, y + (i as f64 * 0.3).sin()))
            .collect();
        Polyline::from_xy(&pts).unwrap()
    };
    let edges = vec![edge(14.0), edge(-14.0), edge(0.2), edge(-0.2)];
    Scene {
        vehicles,
        booths,
        edges,
    }
}

/// Runs `steps` environment steps of scans and returns the elapsed time.
fn run(lidar: &Lidar, s: &Scene, steps: usize, exhaustive: bool) -> Duration {
    let view = LidarScene {
        vehicles: &s.vehicles,
        obstacles: &s.booths,
        boundaries: &s.edges,
    };
    let mut out = vec![0.0f32; lidar.num_rays()];
    let start = Instant::now();
    for _ in 0..steps {
        for (i, ego) in s.vehicles.iter().enumerate() {
            if exhaustive {
                lidar
                    .scan_exhaustive_into(ego.center(), ego.heading(), &view, Some(i), &mut out)
                    .unwrap();
            } else {
                lidar
                    .scan_into(ego.center(), ego.heading(), &view, Some(i), &mut out)
                    .unwrap();
            }
            black_box(&out);
        }
    }
    start.elapsed()
}

fn report(name: &str, rays: usize, steps: usize, t: Duration) -> f64 {
    let secs = t.as_secs_f64();
    let rays_per_s = (steps * AGENTS * rays) as f64 / secs;
    println!(
        "{name:<28} {steps:>6} env steps in {secs:>7.3} s: {:>12.0} rays/s, {:>9.0} env steps/s (40 agents)",
        rays_per_s,
        steps as f64 / secs
    );
    rays_per_s
}

fn main() {
    // `cargo bench` passes --bench; `cargo test --all-targets` does not, and then a short
    // smoke run checks that the benchmark still works without spending CI time on timings.
    let timed = std::env::args().any(|a| a == "--bench");
    let (fast_steps, slow_steps) = if timed { (2000, 200) } else { (2, 2) };
    if !timed {
        println!("smoke run; `cargo bench --bench lidar` for timings");
    }
    let s = scene();
    for (label, config) in [
        ("72 rays, 40 m", LidarConfig::default()),
        ("72 rays, 20 m (tollgate)", LidarConfig::new(72, 20.0)),
    ] {
        let lidar = Lidar::new(config).unwrap();
        run(&lidar, &s, 50, false); // warm-up
        let fast = report(
            &format!("culled   {label}"),
            config.num_rays,
            fast_steps,
            run(&lidar, &s, fast_steps, false),
        );
        let slow = report(
            &format!("exhaust. {label}"),
            config.num_rays,
            slow_steps,
            run(&lidar, &s, slow_steps, true),
        );
        println!("  culled / exhaustive speed ratio: {:.1}x", fast / slow);
    }
}
