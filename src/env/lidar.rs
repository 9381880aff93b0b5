//! A 2-D lidar: rays from the ego's body centre against vehicles, fixed obstacles and road
//! edges, and the few-ray line detectors (side detector, lane-line detector) built on it.
//!
//! Ray `i` points at `heading + i * 2 pi / n`: ray 0 straight ahead, then counter-clockwise
//! (ray n/4 points left). Readings are `distance / range` in [0, 1]; 1 means nothing within
//! range. Rays start at the body **centre** (as MetaDrive's do), so a reading of 0 can only
//! come from an object overlapping the ego's centre; the ego's own body is skipped.
//!
//! Speed: instead of testing every ray against every object, each object is visited once and
//! only the rays inside the angle it subtends are tested exactly (a bounding-circle cull first,
//! then an angular window). Nothing is allocated per scan. [`Lidar::scan_exhaustive_into`] is
//! the plain every-ray-against-everything version, kept as the reference the tests and the
//! benchmark compare against.

use nalgebra::{Point2, Vector2};

use crate::env::error::EnvError;
use crate::env::geometry::{is_valid_coordinate, ray_box_local, OrientedRect, Polyline, Segment};

/// Number of rays and their range.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LidarConfig {
    /// Number of rays spread evenly over 360 degrees.
    pub num_rays: usize,
    /// Maximum distance, metres.
    pub range: f64,
}

impl Default for LidarConfig {
    /// The reference lidar: 72 rays, 40 m.
    fn default() -> Self {
        LidarConfig {
            num_rays: 72,
            range: 40.0,
        }
    }
}

impl LidarConfig {
    /// A config with `num_rays` rays of `range` metres.
    pub fn new(num_rays: usize, range: f64) -> Self {
        LidarConfig { num_rays, range }
    }
}

/// What a lidar can see: other vehicles, fixed obstacles and road edges, all in world
/// coordinates.
#[derive(Debug, Clone, Copy, Default)]
pub struct LidarScene<'a> {
    pub vehicles: &'a [OrientedRect],
    pub obstacles: &'a [OrientedRect],
    pub boundaries: &'a [Polyline],
}

/// One scan's readings, `distance / range` per ray in [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub struct LidarScan {
    pub readings: Vec<f32>,
}

impl LidarScan {
    /// The readings as a slice.
    pub fn as_slice(&self) -> &[f32] {
        &self.readings
    }
}

/// A configured lidar with its ray directions precomputed.
#[derive(Debug, Clone)]
pub struct Lidar {
    config: LidarConfig,
    /// Ray directions in the ego frame (cos, sin of the ray's offset from the heading).
    rays: Vec<Vector2<f64>>,
    step: f64,
}

impl Lidar {
    /// Validates the config and precomputes the ray directions.
    pub fn new(config: LidarConfig) -> Result<Self, EnvError> {
        if config.num_rays == 0 || config.num_rays > 10_000 {
            return Err(EnvError::config(
                "lidar.num_rays",
                config.num_rays,
                "must be between 1 and 10000",
            ));
        }
        if !(config.range.is_finite() && config.range > 0.0) {
            return Err(EnvError::config(
                "lidar.range",
                config.range,
                "must be a positive number of metres",
            ));
        }
        let step = std::f64::consts::TAU / config.num_rays as f64;
        let rays = (0..config.num_rays)
            .map(|i| {
                let a = i as f64 * step;
                Vector2::new(a.cos(), a.sin())
            })
            .collect();
        Ok(Lidar { config, rays, step })
    }

    /// The config.
    pub fn config(&self) -> LidarConfig {
        self.config
    }

    /// Number of rays.
    pub fn num_rays(&self) -> usize {
        self.config.num_rays
    }

    /// Scans from `origin` facing `heading` (radians, counter-clockwise from east) and returns
    /// the readings. `skip_vehicle` is the ego's index in `scene.vehicles`.
    pub fn scan(
        &self,
        origin: Point2<f64>,
        heading: f64,
        scene: &LidarScene<'_>,
        skip_vehicle: Option<usize>,
    ) -> Result<LidarScan, EnvError> {
        let mut readings = vec![1.0; self.num_rays()];
        self.scan_into(origin, heading, scene, skip_vehicle, &mut readings)?;
        Ok(LidarScan { readings })
    }

    /// Like [`Lidar::scan`], writing into `out` (length `num_rays`) without allocating.
    pub fn scan_into(
        &self,
        origin: Point2<f64>,
        heading: f64,
        scene: &LidarScene<'_>,
        skip_vehicle: Option<usize>,
        out: &mut [f32],
    ) -> Result<(), EnvError> {
        self.check_inputs(&origin, heading, out)?;
        let range = self.config.range;
        // Work in metres; normalise at the end.
        out.fill(range as f32);
        let fwd = Vector2::new(heading.cos(), heading.sin());
        for (i, rect) in scene.vehicles.iter().enumerate() {
            if Some(i) != skip_vehicle {
                self.cast_rect(&origin, &fwd, rect, out);
            }
        }
        for rect in scene.obstacles {
            self.cast_rect(&origin, &fwd, rect, out);
        }
        for line in scene.boundaries {
            if line.aabb_distance_squared(&origin) <= range * range {
                for seg in line.segments() {
                    self.cast_segment(&origin, &fwd, &seg, out);
                }
            }
        }
        normalise(out, range);
        Ok(())
    }

    /// Reference implementation: every ray against every object, no culling. Same results as
    /// [`Lidar::scan_into`] up to floating-point rounding; used by tests and the benchmark.
    pub fn scan_exhaustive_into(
        &self,
        origin: Point2<f64>,
        heading: f64,
        scene: &LidarScene<'_>,
        skip_vehicle: Option<usize>,
        out: &mut [f32],
    ) -> Result<(), EnvError> {
        self.check_inputs(&origin, heading, out)?;
        let range = self.config.range;
        let fwd = Vector2::new(heading.cos(), heading.sin());
        for (ray, slot) in self.rays.iter().zip(out.iter_mut()) {
            let dir = rotate(&fwd, ray);
            let mut best = range;
            let rects = scene
                .vehicles
                .iter()
                .enumerate()
                .filter(|(i, _)| Some(*i) != skip_vehicle)
                .map(|(_, r)| r)
                .chain(scene.obstacles.iter());
            for r in rects {
                if let Some(t) = r.ray_distance(&origin, &dir) {
                    best = best.min(t);
                }
            }
            for line in scene.boundaries {
                for seg in line.segments() {
                    if let Some(t) = seg.ray_distance(&origin, &dir) {
                        best = best.min(t);
                    }
                }
            }
            *slot = best as f32;
        }
        normalise(out, range);
        Ok(())
    }

    fn check_inputs(
        &self,
        origin: &Point2<f64>,
        heading: f64,
        out: &[f32],
    ) -> Result<(), EnvError> {
        if out.len() != self.num_rays() {
            return Err(EnvError::SizeMismatch {
                what: "lidar output buffer",
                expected: self.num_rays(),
                got: out.len(),
            });
        }
        for (what, value) in [
            ("lidar origin x", origin.x),
            ("lidar origin y", origin.y),
            ("lidar heading", heading),
        ] {
            if !is_valid_coordinate(value) {
                return Err(crate::env::error::GeometryError::NotFinite { what, value }.into());
            }
        }
        Ok(())
    }

    /// Visits the rays in the angular window `[bearing - half, bearing + half]` (radians,
    /// relative to the heading), or every ray when `half` is `None`.
    #[inline]
    fn for_rays_in_window(&self, window: Option<(f64, f64)>, mut visit: impl FnMut(usize)) {
        let n = self.rays.len();
        match window {
            Some((bearing, half)) if 2.0 * half < std::f64::consts::TAU - self.step => {
                let lo = ((bearing - half) / self.step).ceil() as i64;
                let hi = ((bearing + half) / self.step).floor() as i64;
                for k in lo..=hi {
                    visit(k.rem_euclid(n as i64) as usize);
                }
            }
            _ => (0..n).for_each(visit),
        }
    }

    fn cast_rect(
        &self,
        origin: &Point2<f64>,
        fwd: &Vector2<f64>,
        rect: &OrientedRect,
        out: &mut [f32],
    ) {
        let to_center = rect.center() - origin;
        let dist = to_center.norm();
        let radius = rect.bounding_radius();
        if dist - radius > self.config.range {
            return;
        }
        let window = if dist > radius {
            let bearing = cross_dot_angle(fwd, &to_center);
            // A little slack so rounding never drops a ray that grazes the box.
            Some((bearing, (radius / dist).asin() + 1e-9))
        } else {
            None
        };
        // Ray directions in the box's frame: rotate the ego-frame ray by (ego - box) heading.
        let u = rect.forward();
        let cos_d = fwd.dot(&u);
        let sin_d = u.x * fwd.y - u.y * fwd.x;
        let o = rect.to_local(origin);
        let (hx, hy) = (rect.half_length(), rect.half_width());
        self.for_rays_in_window(window, |i| {
            let r = &self.rays[i];
            let dx = cos_d * r.x - sin_d * r.y;
            let dy = sin_d * r.x + cos_d * r.y;
            if let Some(t) = ray_box_local(o.x, o.y, dx, dy, hx, hy) {
                let t = t as f32;
                if t < out[i] {
                    out[i] = t;
                }
            }
        });
    }

    fn cast_segment(
        &self,
        origin: &Point2<f64>,
        fwd: &Vector2<f64>,
        seg: &Segment,
        out: &mut [f32],
    ) {
        let (closest, _) = seg.closest_point(origin);
        let dist_sq = (closest - origin).norm_squared();
        if dist_sq > self.config.range * self.config.range {
            return;
        }
        let window = if dist_sq > 1e-12 {
            // Seen from a point off its line, a segment subtends less than 180 degrees: the
            // window is the short arc between the bearings of its two ends.
            let ba = cross_dot_angle(fwd, &(seg.a - origin));
            let bb = cross_dot_angle(fwd, &(seg.b - origin));
            let span = crate::env::geometry::wrap_angle(bb - ba);
            Some((ba + span / 2.0, span.abs() / 2.0 + 1e-9))
        } else {
            None
        };
        self.for_rays_in_window(window, |i| {
            let dir = rotate(fwd, &self.rays[i]);
            if let Some(t) = seg.ray_distance(origin, &dir) {
                let t = t as f32;
                if t < out[i] {
                    out[i] = t;
                }
            }
        });
    }
}

/// A few-ray detector that only sees lines: the side detector (road edges) and the lane-line
/// detector (lane markings) of the bottleneck and tollgate observations.
#[derive(Debug, Clone)]
pub struct LineDetector {
    lidar: Lidar,
}

impl LineDetector {
    /// A detector with `config.num_rays` rays laid out as the lidar's (ray 0 ahead,
    /// counter-clockwise; with 4 rays: ahead, left, behind, right).
    pub fn new(config: LidarConfig) -> Result<Self, EnvError> {
        Ok(LineDetector {
            lidar: Lidar::new(config)?,
        })
    }

    /// Number of rays.
    pub fn num_rays(&self) -> usize {
        self.lidar.num_rays()
    }

    /// The config.
    pub fn config(&self) -> LidarConfig {
        self.lidar.config()
    }

    /// Casts against `lines` only, writing `distance / range` into `out`.
    pub fn scan_into(
        &self,
        origin: Point2<f64>,
        heading: f64,
        lines: &[Polyline],
        out: &mut [f32],
    ) -> Result<(), EnvError> {
        let scene = LidarScene {
            boundaries: lines,
            ..LidarScene::default()
        };
        self.lidar.scan_into(origin, heading, &scene, None, out)
    }

    /// Casts against `lines` only and returns the readings.
    pub fn scan(
        &self,
        origin: Point2<f64>,
        heading: f64,
        lines: &[Polyline],
    ) -> Result<LidarScan, EnvError> {
        let mut readings = vec![1.0; self.num_rays()];
        self.scan_into(origin, heading, lines, &mut readings)?;
        Ok(LidarScan { readings })
    }
}

/// `v` expressed in world coordinates when `local` is given in the frame whose x axis is `fwd`.
#[inline]
fn rotate(fwd: &Vector2<f64>, local: &Vector2<f64>) -> Vector2<f64> {
    Vector2::new(
        fwd.x * local.x - fwd.y * local.y,
        fwd.y * local.x + fwd.x * local.y,
    )
}

/// Angle of `v` relative to the unit direction `fwd`, in (-pi, pi].
#[inline]
fn cross_dot_angle(fwd: &Vector2<f64>, v: &Vector2<f64>) -> f64 {
    (fwd.x * v.y - fwd.y * v.x).atan2(fwd.dot(v))
}

fn normalise(out: &mut [f32], range: f64) {
    let inv = 1.0 / range as f32;
    for v in out.iter_mut() {
        *v = (*v * inv).clamp(0.0, 1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn rect(x: f64, y: f64, heading: f64) -> OrientedRect {
        OrientedRect::new(Point2::new(x, y), heading, 4.0, 2.0).unwrap()
    }

    fn lidar(n: usize, range: f64) -> Lidar {
        Lidar::new(LidarConfig::new(n, range)).unwrap()
    }

    #[test]
    fn ray_hits_box_at_known_distance() {
        let l = lidar(72, 40.0);
        let vehicles = [rect(12.0, 0.0, 0.0)];
        let scene = LidarScene {
            vehicles: &vehicles,
            ..Default::default()
        };
        let s = l.scan(Point2::origin(), 0.0, &scene, None).unwrap();
        // Rear face at x = 10: 10 / 40.
        assert!((s.readings[0] - 0.25).abs() < 1e-6);
        // Ray 36 points backwards: nothing there.
        assert_eq!(s.readings[36], 1.0);
        // Ray 1 (5 degrees): hits the rear face at y = 10 tan 5 = 0.875 < 1 -> 10 / cos 5.
        let expect = (10.0 / 5f64.to_radians().cos() / 40.0) as f32;
        assert!((s.readings[1] - expect).abs() < 1e-6);
        // Ray 2 (10 degrees): y = 1.76 at x = 10 misses the rear face, and at the far face
        // (x = 14) y = 2.47 > 1, so it misses.
        assert_eq!(s.readings[2], 1.0);
    }

    #[test]
    fn heading_rotates_the_rays() {
        let l = lidar(4, 40.0);
        let vehicles = [rect(0.0, 20.0, 0.0)];
        let scene = LidarScene {
            vehicles: &vehicles,
            ..Default::default()
        };
        // Facing east, the box is to the left: ray 1 (90 degrees) sees it at 19 m.
        let s = l.scan(Point2::origin(), 0.0, &scene, None).unwrap();
        assert_eq!(s.readings[0], 1.0);
        assert!((s.readings[1] - 19.0 / 40.0).abs() < 1e-6);
        // Facing north it is ahead.
        let s = l.scan(Point2::origin(), FRAC_PI_2, &scene, None).unwrap();
        assert!((s.readings[0] - 19.0 / 40.0).abs() < 1e-6);
        assert_eq!(s.readings[1], 1.0);
    }

    #[test]
    fn nearest_hit_wins_and_skip_and_out_of_range() {
        let l = lidar(72, 40.0);
        let vehicles = [
            rect(0.0, 0.0, 0.0),
            rect(30.0, 0.0, 0.0),
            rect(8.0, 0.0, FRAC_PI_2),
            rect(60.0, 0.0, 0.0),
        ];
        let obstacles = [rect(-6.0, 0.0, 0.0)];
        let scene = LidarScene {
            vehicles: &vehicles,
            obstacles: &obstacles,
            ..Default::default()
        };
        let s = l.scan(Point2::origin(), 0.0, &scene, Some(0)).unwrap();
        // The box at x = 8 turned 90 degrees is 2 m deep: face at 7 m, nearer than the one at 28.
        assert!((s.readings[0] - 7.0 / 40.0).abs() < 1e-6);
        // The obstacle behind: face at 4 m.
        assert!((s.readings[36] - 4.0 / 40.0).abs() < 1e-6);
        // Without the skip, the ego's own body (origin inside) reads 0 everywhere.
        let s = l.scan(Point2::origin(), 0.0, &scene, None).unwrap();
        assert!(s.readings.iter().all(|&r| r == 0.0));
        // Only the 60 m box: out of range, all 1.
        let far = [rect(60.0, 0.0, 0.0)];
        let scene = LidarScene {
            vehicles: &far,
            ..Default::default()
        };
        assert!(l
            .scan(Point2::origin(), 0.0, &scene, None)
            .unwrap()
            .readings
            .iter()
            .all(|&r| r == 1.0));
    }

    #[test]
    fn road_edges_are_seen_and_line_detector_ignores_vehicles() {
        let l = lidar(4, 20.0);
        let edges = [
            Polyline::from_xy(&[(-100.0, 5.0), (0.0, 5.0), (100.0, 5.0)]).unwrap(),
            Polyline::from_xy(&[(-100.0, -2.0), (100.0, -2.0)]).unwrap(),
        ];
        let vehicles = [rect(10.0, 0.0, 0.0)];
        let scene = LidarScene {
            vehicles: &vehicles,
            boundaries: &edges,
            ..Default::default()
        };
        let s = l.scan(Point2::origin(), 0.0, &scene, None).unwrap();
        assert_eq!(s.readings, vec![8.0 / 20.0, 5.0 / 20.0, 1.0, 2.0 / 20.0]);
        let d = LineDetector::new(LidarConfig::new(4, 20.0)).unwrap();
        let s = d.scan(Point2::origin(), 0.0, &edges).unwrap();
        assert_eq!(s.readings, vec![1.0, 5.0 / 20.0, 1.0, 2.0 / 20.0]);
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(Lidar::new(LidarConfig::new(0, 40.0)).is_err());
        assert!(Lidar::new(LidarConfig::new(72, f64::NAN)).is_err());
        assert!(Lidar::new(LidarConfig::new(72, -1.0)).is_err());
        let l = lidar(72, 40.0);
        let scene = LidarScene::default();
        assert!(l
            .scan(Point2::new(f64::NAN, 0.0), 0.0, &scene, None)
            .is_err());
        assert!(l
            .scan(Point2::new(-1073741824.0, 0.0), 0.0, &scene, None)
            .is_err());
        let mut short = [0.0f32; 3];
        assert!(l
            .scan_into(Point2::origin(), 0.0, &scene, None, &mut short)
            .is_err());
    }

    use proptest::prelude::*;

    fn arb_rect() -> impl Strategy<Value = OrientedRect> {
        (
            -50.0..50.0f64,
            -50.0..50.0f64,
            -4.0..4.0f64,
            0.5..8.0f64,
            0.5..4.0f64,
        )
            .prop_map(|(x, y, h, l, w)| OrientedRect::new(Point2::new(x, y), h, l, w).unwrap())
    }

    proptest! {
        #[test]
        fn pruned_scan_matches_exhaustive_and_stays_in_unit_range(
            vehicles in proptest::collection::vec(arb_rect(), 0..20),
            obstacles in proptest::collection::vec(arb_rect(), 0..4),
            pts in proptest::collection::vec((-60.0..60.0f64, -60.0..60.0f64), 2..6),
            ox in -20.0..20.0f64, oy in -20.0..20.0f64, heading in -4.0..4.0f64,
            n in 1usize..100, range in 5.0..50.0f64,
        ) {
            let l = lidar(n, range);
            let lines: Vec<Polyline> = Polyline::from_xy(&pts).into_iter().collect();
            let scene = LidarScene { vehicles: &vehicles, obstacles: &obstacles, boundaries: &lines };
            let o = Point2::new(ox, oy);
            let mut fast = vec![0.0; n];
            let mut slow = vec![0.0; n];
            l.scan_into(o, heading, &scene, None, &mut fast).unwrap();
            l.scan_exhaustive_into(o, heading, &scene, None, &mut slow).unwrap();
            for (a, b) in fast.iter().zip(&slow) {
                prop_assert!((0.0..=1.0).contains(a));
                prop_assert!((a - b).abs() < 1e-5, "fast {:?} slow {:?}", fast, slow);
            }
        }

        #[test]
        fn rotating_the_scene_with_the_ego_keeps_the_readings(
            vehicles in proptest::collection::vec(arb_rect(), 0..10),
            turn in -4.0..4.0f64,
        ) {
            let l = lidar(72, 40.0);
            let frame = crate::env::geometry::EgoFrame::new(Point2::new(5.0, -3.0), turn);
            let moved: Vec<OrientedRect> = vehicles.iter().map(|r| OrientedRect::new(
                frame.to_world(&r.center()), r.heading() + turn, 2.0 * r.half_length(), 2.0 * r.half_width()).unwrap()).collect();
            let a = l.scan(Point2::origin(), 0.0, &LidarScene { vehicles: &vehicles, ..Default::default() }, None).unwrap();
            let b = l.scan(frame.to_world(&Point2::origin()), turn, &LidarScene { vehicles: &moved, ..Default::default() }, None).unwrap();
            for (x, y) in a.readings.iter().zip(&b.readings) {
                prop_assert!((x - y).abs() < 1e-4);
            }
        }
    }
}
