//! Planar geometry in SUMO's network coordinates: x east, y north, metres.
//!
//! Headings are kept internally as mathematical angles (radians, counter-clockwise from +x),
//! because that is what rotations and `atan2` use. SUMO reports *navigational* degrees
//! (0 = north, clockwise, 90 = east); [`navigational_to_heading`] converts.
//! SUMO also reports a vehicle's position at the **front-bumper centre**, so
//! [`VehicleBody::from_sumo`] moves it back by half a length to get the body centre.
//!
//! Nothing here panics on NaN or SUMO's INVALID value (-1073741824): constructors return a
//! [`GeometryError`] and queries on valid shapes are total.

use nalgebra::{Isometry2, Rotation2};
pub use nalgebra::{Point2, Vector2};

pub use crate::env::error::GeometryError;

/// SUMO's value for "unknown" doubles (`INVALID_DOUBLE_VALUE`).
pub const SUMO_INVALID: f64 = -1073741824.0;

/// Tolerance for parallel tests; far below any distance that matters for a car (1 nm).
const EPS: f64 = 1e-9;

/// True for a coordinate that can come from a real network: finite and not SUMO's INVALID.
///
/// Real networks stay far below 1e9 m, so anything at or beyond that is treated as INVALID.
pub fn is_valid_coordinate(value: f64) -> bool {
    value.is_finite() && value.abs() < 1.0e9
}

fn check(what: &'static str, value: f64) -> Result<f64, GeometryError> {
    if is_valid_coordinate(value) {
        Ok(value)
    } else {
        Err(GeometryError::NotFinite { what, value })
    }
}

fn check_positive(what: &'static str, value: f64) -> Result<f64, GeometryError> {
    check(what, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(GeometryError::NotPositive { what, value })
    }
}

/// Converts SUMO's navigational angle (degrees, 0 = north, clockwise) into a mathematical
/// heading (radians, 0 = east, counter-clockwise), wrapped into (-pi, pi].
pub fn navigational_to_heading(angle_deg: f64) -> f64 {
    wrap_angle((90.0 - angle_deg).to_radians())
}

/// Converts a mathematical heading (radians) back into SUMO's navigational degrees in [0, 360).
pub fn heading_to_navigational(heading: f64) -> f64 {
    (90.0 - heading.to_degrees()).rem_euclid(360.0)
}

/// Wraps an angle into (-pi, pi].
pub fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let a = (angle + PI).rem_euclid(TAU) - PI;
    if a <= -PI {
        a + TAU
    } else {
        a
    }
}

/// Unit vector of a mathematical heading.
pub fn heading_vector(heading: f64) -> Vector2<f64> {
    Vector2::new(heading.cos(), heading.sin())
}

/// z component of the 2-D cross product: positive when `b` is counter-clockwise of `a`.
#[inline]
pub fn cross(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

/// A rectangle with arbitrary orientation (a vehicle body, a toll booth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientedRect {
    center: Point2<f64>,
    /// Unit vector along the length ("forward").
    forward: Vector2<f64>,
    half_length: f64,
    half_width: f64,
}

impl OrientedRect {
    /// A rectangle centred at `center`, its length along `heading` (radians, counter-clockwise
    /// from east).
    pub fn new(
        center: Point2<f64>,
        heading: f64,
        length: f64,
        width: f64,
    ) -> Result<Self, GeometryError> {
        check("rectangle centre x", center.x)?;
        check("rectangle centre y", center.y)?;
        check("rectangle heading", heading)?;
        check_positive("rectangle length", length)?;
        check_positive("rectangle width", width)?;
        Ok(OrientedRect {
            center,
            forward: heading_vector(heading),
            half_length: length / 2.0,
            half_width: width / 2.0,
        })
    }

    /// The centre point.
    pub fn center(&self) -> Point2<f64> {
        self.center
    }

    /// Heading of the long axis (radians, counter-clockwise from east).
    pub fn heading(&self) -> f64 {
        self.forward.y.atan2(self.forward.x)
    }

    /// Unit vector along the length.
    pub fn forward(&self) -> Vector2<f64> {
        self.forward
    }

    /// Unit vector across, pointing left of `forward`.
    pub fn left(&self) -> Vector2<f64> {
        Vector2::new(-self.forward.y, self.forward.x)
    }

    /// Half the length.
    pub fn half_length(&self) -> f64 {
        self.half_length
    }

    /// Half the width.
    pub fn half_width(&self) -> f64 {
        self.half_width
    }

    /// Radius of the circle around the centre that contains the whole rectangle.
    pub fn bounding_radius(&self) -> f64 {
        self.half_length.hypot(self.half_width)
    }

    /// The corners counter-clockwise: front-left, rear-left, rear-right, front-right.
    pub fn corners(&self) -> [Point2<f64>; 4] {
        let f = self.forward * self.half_length;
        let l = self.left() * self.half_width;
        [
            self.center + f + l,
            self.center - f + l,
            self.center - f - l,
            self.center + f - l,
        ]
    }

    /// A point in the rectangle's own frame (x along the length, y to the left).
    #[inline]
    pub fn to_local(&self, p: &Point2<f64>) -> Vector2<f64> {
        let d = p - self.center;
        Vector2::new(
            d.x * self.forward.x + d.y * self.forward.y,
            -d.x * self.forward.y + d.y * self.forward.x,
        )
    }

    /// True when `p` lies inside or on the rectangle.
    pub fn contains_point(&self, p: &Point2<f64>) -> bool {
        let q = self.to_local(p);
        q.x.abs() <= self.half_length && q.y.abs() <= self.half_width
    }

    /// Half the extent of the rectangle projected onto the unit `axis`.
    fn projected_radius(&self, axis: &Vector2<f64>) -> f64 {
        self.half_length * self.forward.dot(axis).abs()
            + self.half_width * self.left().dot(axis).abs()
    }

    /// Separating-axis test: true when the rectangles overlap or touch.
    pub fn overlaps(&self, other: &OrientedRect) -> bool {
        let d = other.center - self.center;
        // Cheap reject first: bounding circles apart means no contact.
        let r = self.bounding_radius() + other.bounding_radius();
        if d.norm_squared() > r * r {
            return false;
        }
        let axes = [self.forward, self.left(), other.forward, other.left()];
        axes.iter().all(|axis| {
            d.dot(axis).abs() <= self.projected_radius(axis) + other.projected_radius(axis)
        })
    }

    /// True when the segment touches the rectangle (inside it or crossing its border).
    pub fn intersects_segment(&self, segment: &Segment) -> bool {
        // Liang-Barsky clipping of the segment against the box in the box's frame.
        let a = self.to_local(&segment.a);
        let b = self.to_local(&segment.b);
        let d = b - a;
        let mut t0: f64 = 0.0;
        let mut t1: f64 = 1.0;
        for (p, q) in [
            (-d.x, a.x + self.half_length),
            (d.x, self.half_length - a.x),
            (-d.y, a.y + self.half_width),
            (d.y, self.half_width - a.y),
        ] {
            if p.abs() < EPS {
                if q < 0.0 {
                    return false;
                }
            } else {
                let t = q / p;
                if p < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
                if t0 > t1 {
                    return false;
                }
            }
        }
        true
    }

    /// True when any segment of the polyline touches the rectangle.
    pub fn intersects_polyline(&self, polyline: &Polyline) -> bool {
        if polyline.aabb_distance(&self.center) > self.bounding_radius() {
            return false;
        }
        polyline.segments().any(|s| self.intersects_segment(&s))
    }

    /// Distance along a ray (unit direction `dir`) to the first point of the rectangle;
    /// 0 when the origin is inside, `None` when the ray misses.
    pub fn ray_distance(&self, origin: &Point2<f64>, dir: &Vector2<f64>) -> Option<f64> {
        let o = self.to_local(origin);
        let d = Vector2::new(
            dir.x * self.forward.x + dir.y * self.forward.y,
            -dir.x * self.forward.y + dir.y * self.forward.x,
        );
        ray_box_local(o.x, o.y, d.x, d.y, self.half_length, self.half_width)
    }
}

/// Slab test of a ray against an axis-aligned box centred at the origin, in the box's frame.
#[inline]
pub(crate) fn ray_box_local(ox: f64, oy: f64, dx: f64, dy: f64, hx: f64, hy: f64) -> Option<f64> {
    let mut t_near = f64::NEG_INFINITY;
    let mut t_far = f64::INFINITY;
    for (o, d, h) in [(ox, dx, hx), (oy, dy, hy)] {
        if d.abs() < EPS {
            if o.abs() > h {
                return None;
            }
        } else {
            let inv = 1.0 / d;
            let (mut t1, mut t2) = ((-h - o) * inv, (h - o) * inv);
            if t1 > t2 {
                std::mem::swap(&mut t1, &mut t2);
            }
            t_near = t_near.max(t1);
            t_far = t_far.min(t2);
        }
    }
    if t_far < t_near.max(0.0) {
        None
    } else {
        Some(t_near.max(0.0))
    }
}

/// Index pairs `(i, j)`, `i < j`, of the rectangles that overlap or touch.
pub fn overlapping_pairs<'a>(
    rects: impl IntoIterator<Item = &'a OrientedRect>,
) -> Vec<(usize, usize)> {
    let rects: Vec<&OrientedRect> = rects.into_iter().collect();
    let mut out = Vec::new();
    for i in 0..rects.len() {
        for j in i + 1..rects.len() {
            if rects[i].overlaps(rects[j]) {
                out.push((i, j));
            }
        }
    }
    out
}

/// A vehicle's body, built from what SUMO reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleBody {
    rect: OrientedRect,
    front: Point2<f64>,
}

impl VehicleBody {
    /// Builds the body from SUMO's front-bumper centre, navigational angle (degrees, 0 = north,
    /// clockwise), length and width. Fails on NaN or INVALID inputs and non-positive sizes.
    ///
    /// ```
    /// use traco_sumo::env::geometry::VehicleBody;
    /// // Heading east (90 degrees) with the front bumper at x = 10: the centre is 2 m behind.
    /// let body = VehicleBody::from_sumo(10.0, 0.0, 90.0, 4.0, 2.0).unwrap();
    /// assert!((body.center().x - 8.0).abs() < 1e-9);
    /// ```
    pub fn from_sumo(
        front_x: f64,
        front_y: f64,
        angle_deg: f64,
        length: f64,
        width: f64,
    ) -> Result<Self, GeometryError> {
        let front = Point2::new(check("vehicle x", front_x)?, check("vehicle y", front_y)?);
        let heading = navigational_to_heading(check("vehicle angle", angle_deg)?);
        let length = check_positive("vehicle length", length)?;
        let center = front - heading_vector(heading) * (length / 2.0);
        let rect = OrientedRect::new(center, heading, length, width)?;
        Ok(VehicleBody { rect, front })
    }

    /// The body as a rectangle.
    pub fn rect(&self) -> &OrientedRect {
        &self.rect
    }

    /// The body centre.
    pub fn center(&self) -> Point2<f64> {
        self.rect.center
    }

    /// The front-bumper centre (SUMO's reported position).
    pub fn front(&self) -> Point2<f64> {
        self.front
    }

    /// Heading in radians, counter-clockwise from east.
    pub fn heading(&self) -> f64 {
        self.rect.heading()
    }

    /// The ego frame at the body centre.
    pub fn frame(&self) -> EgoFrame {
        EgoFrame::new(self.center(), self.heading())
    }
}

/// A straight segment from `a` to `b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub a: Point2<f64>,
    pub b: Point2<f64>,
}

impl Segment {
    /// The closest point of the segment to `p` and its parameter in [0, 1].
    pub fn closest_point(&self, p: &Point2<f64>) -> (Point2<f64>, f64) {
        let e = self.b - self.a;
        let len2 = e.norm_squared();
        let t = if len2 < EPS * EPS {
            0.0
        } else {
            ((p - self.a).dot(&e) / len2).clamp(0.0, 1.0)
        };
        (self.a + e * t, t)
    }

    /// Distance along a ray (unit `dir`) to the segment, `None` when it misses.
    /// A ray running exactly along the segment counts as a miss: the segment has no width.
    #[inline]
    pub fn ray_distance(&self, origin: &Point2<f64>, dir: &Vector2<f64>) -> Option<f64> {
        let e = self.b - self.a;
        let denom = cross(dir, &e);
        if denom.abs() < EPS {
            return None;
        }
        let ao = self.a - origin;
        let t = cross(&ao, &e) / denom;
        let s = cross(&ao, dir) / denom;
        if t >= 0.0 && (0.0..=1.0).contains(&s) {
            Some(t)
        } else {
            None
        }
    }
}

/// The closest point of a polyline to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestPoint {
    pub point: Point2<f64>,
    pub distance: f64,
    /// Index of the segment the point lies on.
    pub segment: usize,
    /// Distance along the polyline from its first point, metres.
    pub along: f64,
}

/// An open polyline: a lane or road boundary, a lane centre line, a lane marking.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    points: Vec<Point2<f64>>,
    aabb_min: Point2<f64>,
    aabb_max: Point2<f64>,
    length: f64,
}

impl Polyline {
    /// Builds a polyline; consecutive duplicate points are dropped. Needs 2 distinct valid points.
    pub fn new(points: Vec<Point2<f64>>) -> Result<Self, GeometryError> {
        let mut clean: Vec<Point2<f64>> = Vec::with_capacity(points.len());
        for p in points {
            check("polyline x", p.x)?;
            check("polyline y", p.y)?;
            if clean.last().is_none_or(|q| (p - q).norm() > EPS) {
                clean.push(p);
            }
        }
        if clean.len() < 2 {
            return Err(GeometryError::TooFewPoints { got: clean.len() });
        }
        let mut aabb_min = clean[0];
        let mut aabb_max = clean[0];
        for p in &clean {
            aabb_min = Point2::new(aabb_min.x.min(p.x), aabb_min.y.min(p.y));
            aabb_max = Point2::new(aabb_max.x.max(p.x), aabb_max.y.max(p.y));
        }
        let length = clean.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        Ok(Polyline {
            points: clean,
            aabb_min,
            aabb_max,
            length,
        })
    }

    /// Builds a polyline from `(x, y)` pairs, as SUMO's `shape` attribute lists them.
    pub fn from_xy(points: &[(f64, f64)]) -> Result<Self, GeometryError> {
        Self::new(points.iter().map(|&(x, y)| Point2::new(x, y)).collect())
    }

    /// The points.
    pub fn points(&self) -> &[Point2<f64>] {
        &self.points
    }

    /// Total length, metres.
    pub fn length(&self) -> f64 {
        self.length
    }

    /// The segments in order.
    pub fn segments(&self) -> impl Iterator<Item = Segment> + '_ {
        self.points.windows(2).map(|w| Segment { a: w[0], b: w[1] })
    }

    /// Distance from `p` to the axis-aligned bounding box (0 inside); a cheap lower bound.
    pub fn aabb_distance(&self, p: &Point2<f64>) -> f64 {
        self.aabb_distance_squared(p).sqrt()
    }

    /// The square of [`Polyline::aabb_distance`]: the lidar culls every polyline for every
    /// ray fan with it, where `hypot` showed up as a tenth of the observation time.
    #[inline]
    pub fn aabb_distance_squared(&self, p: &Point2<f64>) -> f64 {
        let dx = (self.aabb_min.x - p.x).max(p.x - self.aabb_max.x).max(0.0);
        let dy = (self.aabb_min.y - p.y).max(p.y - self.aabb_max.y).max(0.0);
        dx * dx + dy * dy
    }

    /// The point at distance `s` along the polyline (clamped to its ends) and the unit
    /// direction of the segment there.
    pub fn point_at(&self, s: f64) -> (Point2<f64>, Vector2<f64>) {
        let s = if s.is_finite() {
            s.clamp(0.0, self.length)
        } else {
            0.0
        };
        let mut walked = 0.0;
        let mut last = (self.points[0], Vector2::x());
        for seg in self.segments() {
            let e = seg.b - seg.a;
            let len = e.norm();
            let dir = e / len;
            if walked + len >= s {
                return (seg.a + dir * (s - walked), dir);
            }
            walked += len;
            last = (seg.b, dir);
        }
        last
    }

    /// The closest point of the polyline to `p`.
    pub fn closest(&self, p: &Point2<f64>) -> ClosestPoint {
        let mut best = ClosestPoint {
            point: self.points[0],
            distance: f64::INFINITY,
            segment: 0,
            along: 0.0,
        };
        let mut walked = 0.0;
        for (i, seg) in self.segments().enumerate() {
            let (q, t) = seg.closest_point(p);
            let d = (p - q).norm();
            let len = (seg.b - seg.a).norm();
            if d < best.distance {
                best = ClosestPoint {
                    point: q,
                    distance: d,
                    segment: i,
                    along: walked + t * len,
                };
            }
            walked += len;
        }
        best
    }

    /// True when `p` lies before the polyline's start or after its end: its projection on
    /// the first (last) segment's line falls outside the polyline. A road boundary says
    /// nothing about such points (they are in the junction before or after the edge).
    pub fn is_beyond_ends(&self, p: &Point2<f64>) -> bool {
        let n = self.points.len();
        let (a, b) = (self.points[0], self.points[1]);
        let (y, z) = (self.points[n - 2], self.points[n - 1]);
        (p - a).dot(&(b - a)) < 0.0 || (p - z).dot(&(z - y)) > 0.0
    }

    /// Signed distance from `p`: positive to the left of the direction of travel along the
    /// polyline, negative to the right. Beyond the ends the end segments are extended.
    pub fn signed_distance(&self, p: &Point2<f64>) -> f64 {
        let c = self.closest(p);
        let n = self.points.len();
        let seg_dir = |i: usize| (self.points[i + 1] - self.points[i]).normalize();
        let i = c.segment;
        // At an interior vertex the side is decided by the bisector of the two segments:
        // points whose nearest feature is the vertex lie on the outside of the bend, and the
        // bisector's side test classifies them correctly.
        let at_start = (c.point - self.points[i]).norm() < EPS;
        let at_end = (c.point - self.points[i + 1]).norm() < EPS;
        let tangent = if at_start && i > 0 {
            seg_dir(i - 1) + seg_dir(i)
        } else if at_end && i + 2 < n {
            seg_dir(i) + seg_dir(i + 1)
        } else {
            seg_dir(i)
        };
        let side = cross(&tangent, &(p - c.point));
        if side < 0.0 {
            -c.distance
        } else if side > 0.0 {
            c.distance
        } else {
            // On the polyline's line beyond an end, or on it: report the plain distance with
            // the sign of "not right", which only matters for exactly collinear points.
            let along_end = cross(&seg_dir(i), &(p - self.points[i]));
            if along_end < 0.0 {
                -c.distance
            } else {
                c.distance
            }
        }
    }
}

/// Crossing-number test: true when `p` is inside the polygon (given by its vertices, open or
/// closed). Points exactly on an edge may fall either way.
pub fn point_in_polygon(p: &Point2<f64>, polygon: &[Point2<f64>]) -> bool {
    if polygon.len() < 3 {
        return false;
    }
    let mut inside = false;
    let mut j = polygon.len() - 1;
    for i in 0..polygon.len() {
        let (a, b) = (polygon[i], polygon[j]);
        if (a.y > p.y) != (b.y > p.y) {
            let x_cross = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x_cross {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

/// An ego vehicle's frame: origin at the body centre, x forward, y to the left.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EgoFrame {
    iso: Isometry2<f64>,
}

impl EgoFrame {
    /// The frame at `origin` facing `heading` (radians, counter-clockwise from east).
    pub fn new(origin: Point2<f64>, heading: f64) -> Self {
        EgoFrame {
            iso: Isometry2::new(origin.coords, heading),
        }
    }

    /// World point -> ego frame.
    pub fn to_local(&self, p: &Point2<f64>) -> Point2<f64> {
        self.iso.inverse_transform_point(p)
    }

    /// World direction -> ego frame.
    pub fn vector_to_local(&self, v: &Vector2<f64>) -> Vector2<f64> {
        self.iso.inverse_transform_vector(v)
    }

    /// Ego frame point -> world.
    pub fn to_world(&self, p: &Point2<f64>) -> Point2<f64> {
        self.iso.transform_point(p)
    }

    /// The frame's rotation (ego -> world).
    pub fn rotation(&self) -> Rotation2<f64> {
        self.iso.rotation.to_rotation_matrix()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn front_bumper_to_centre_for_sumo_angles() {
        // angle 0 = north: the centre is half a length south of the front bumper.
        let b = VehicleBody::from_sumo(0.0, 10.0, 0.0, 4.0, 2.0).unwrap();
        assert!(close(b.center().x, 0.0) && close(b.center().y, 8.0));
        assert!(close(b.heading(), FRAC_PI_2));
        // 90 = east: the centre is west of the bumper.
        let b = VehicleBody::from_sumo(10.0, 0.0, 90.0, 4.0, 2.0).unwrap();
        assert!(close(b.center().x, 8.0) && close(b.center().y, 0.0));
        assert!(close(b.heading(), 0.0));
        // 180 = south: the centre is north of the bumper.
        let b = VehicleBody::from_sumo(0.0, 10.0, 180.0, 4.0, 2.0).unwrap();
        assert!(close(b.center().x, 0.0) && close(b.center().y, 12.0));
        assert!(close(b.heading(), -FRAC_PI_2));
        // 270 = west; the body is 4 long along x and 2 wide along y.
        let b = VehicleBody::from_sumo(0.0, 0.0, 270.0, 4.0, 2.0).unwrap();
        assert!(close(b.center().x, 2.0));
        let xs: Vec<f64> = b.rect().corners().iter().map(|c| c.x).collect();
        let ys: Vec<f64> = b.rect().corners().iter().map(|c| c.y).collect();
        assert!(close(xs.iter().cloned().fold(f64::MIN, f64::max), 4.0));
        assert!(close(ys.iter().cloned().fold(f64::MIN, f64::max), 1.0));
    }

    #[test]
    fn invalid_sumo_values_are_errors_not_panics() {
        assert!(VehicleBody::from_sumo(SUMO_INVALID, 0.0, 0.0, 4.5, 1.8).is_err());
        assert!(VehicleBody::from_sumo(0.0, f64::NAN, 0.0, 4.5, 1.8).is_err());
        assert!(VehicleBody::from_sumo(0.0, 0.0, f64::INFINITY, 4.5, 1.8).is_err());
        assert!(VehicleBody::from_sumo(0.0, 0.0, 0.0, 0.0, 1.8).is_err());
        assert!(VehicleBody::from_sumo(0.0, 0.0, 0.0, 4.5, -1.0).is_err());
        assert!(Polyline::from_xy(&[(0.0, 0.0), (0.0, 0.0)]).is_err());
        assert!(Polyline::from_xy(&[(0.0, 0.0), (f64::NAN, 1.0)]).is_err());
    }

    #[test]
    fn angle_conversions_round_trip() {
        for deg in [0.0, 45.0, 90.0, 180.0, 270.0, 359.0] {
            assert!(close(
                heading_to_navigational(navigational_to_heading(deg)),
                deg
            ));
        }
        assert!(close(wrap_angle(3.0 * PI), PI));
        assert!(close(wrap_angle(-PI), PI));
    }

    fn rect(x: f64, y: f64, heading: f64, l: f64, w: f64) -> OrientedRect {
        OrientedRect::new(Point2::new(x, y), heading, l, w).unwrap()
    }

    #[test]
    fn overlap_axis_aligned_and_rotated() {
        let a = rect(0.0, 0.0, 0.0, 4.0, 2.0);
        assert!(a.overlaps(&rect(3.0, 0.0, 0.0, 4.0, 2.0)));
        assert!(!a.overlaps(&rect(4.1, 0.0, 0.0, 4.0, 2.0)));
        assert!(!a.overlaps(&rect(0.0, 2.1, 0.0, 4.0, 2.0)));
        // A box rotated 45 degrees at (3.2, 0): its nearest corner reaches x = 3.2 - sqrt(2)
        // = 1.79 < 2, so it overlaps; at (3.5, 0) the corner is at 2.09 and it does not.
        let s = 2.0;
        assert!(a.overlaps(&rect(3.2, 0.0, PI / 4.0, s, s)));
        assert!(!a.overlaps(&rect(3.5, 0.0, PI / 4.0, s, s)));
        // Two long thin bars crossing like an X overlap although no corner lies in the other.
        let bar1 = rect(0.0, 0.0, PI / 4.0, 10.0, 0.5);
        let bar2 = rect(0.0, 0.0, -PI / 4.0, 10.0, 0.5);
        assert!(bar1.overlaps(&bar2));
        // Bounding circles intersect but SAT separates along a rotated axis.
        let c = rect(2.9, 2.9, PI / 4.0, 4.0, 0.4);
        assert!(!a.overlaps(&c));
    }

    #[test]
    fn ray_hits_box_at_known_distance_and_misses() {
        let b = rect(10.0, 0.0, 0.0, 4.0, 2.0);
        let o = Point2::origin();
        assert!(close(b.ray_distance(&o, &Vector2::x()).unwrap(), 8.0));
        assert!(b.ray_distance(&o, &-Vector2::x()).is_none());
        assert!(b.ray_distance(&o, &Vector2::y()).is_none());
        // Grazing the corner at (8, 1) at 45 degrees from (7, 0).
        let d = Vector2::new(1.0, 1.0).normalize();
        let t = b.ray_distance(&Point2::new(7.0, 0.0), &d).unwrap();
        assert!(close(t, 2f64.sqrt()));
        // Inside the box: distance 0.
        assert_eq!(
            b.ray_distance(&Point2::new(10.0, 0.5), &Vector2::x()),
            Some(0.0)
        );
        // A box rotated 90 degrees (2 m along x now): front face at x = 9.
        let r = rect(10.0, 0.0, FRAC_PI_2, 4.0, 2.0);
        assert!(close(r.ray_distance(&o, &Vector2::x()).unwrap(), 9.0));
    }

    #[test]
    fn segment_ray_and_box_polyline_intersection() {
        let s = Segment {
            a: Point2::new(5.0, -1.0),
            b: Point2::new(5.0, 1.0),
        };
        let o = Point2::origin();
        assert!(close(s.ray_distance(&o, &Vector2::x()).unwrap(), 5.0));
        assert!(s.ray_distance(&o, &Vector2::y()).is_none());
        assert!(s
            .ray_distance(&Point2::new(6.0, 0.0), &Vector2::x())
            .is_none());
        let b = rect(0.0, 0.0, 0.0, 4.0, 2.0);
        let edge = Polyline::from_xy(&[(-10.0, 0.9), (10.0, 0.9)]).unwrap();
        assert!(b.intersects_polyline(&edge));
        let edge = Polyline::from_xy(&[(-10.0, 1.1), (0.0, 1.1), (10.0, 5.0)]).unwrap();
        assert!(!b.intersects_polyline(&edge));
        // A segment fully inside the box counts.
        let inner = Polyline::from_xy(&[(-0.5, 0.0), (0.5, 0.0)]).unwrap();
        assert!(b.intersects_polyline(&inner));
    }

    #[test]
    fn signed_distance_left_positive_right_negative() {
        // Heading east along y = 0, then turning north at x = 10.
        let l = Polyline::from_xy(&[(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)]).unwrap();
        assert!(close(l.signed_distance(&Point2::new(5.0, 2.0)), 2.0));
        assert!(close(l.signed_distance(&Point2::new(5.0, -3.0)), -3.0));
        // Outside the bend (south-east of the corner): right side.
        let d = l.signed_distance(&Point2::new(11.0, -1.0));
        assert!(close(d, -(2f64.sqrt())));
        // Inside the bend: left.
        assert!(l.signed_distance(&Point2::new(8.0, 1.0)) > 0.0);
        // On the second leg, right of it is east.
        assert!(close(l.signed_distance(&Point2::new(12.0, 5.0)), -2.0));
        let c = l.closest(&Point2::new(12.0, 5.0));
        assert!(close(c.along, 15.0));
    }

    #[test]
    fn point_at_and_polygon() {
        let l = Polyline::from_xy(&[(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)]).unwrap();
        assert!(close(l.length(), 20.0));
        let (p, d) = l.point_at(15.0);
        assert!(close(p.x, 10.0) && close(p.y, 5.0) && close(d.y, 1.0));
        let (p, _) = l.point_at(f64::NAN);
        assert_eq!(p, Point2::origin());
        let square = [
            Point2::new(0.0, 0.0),
            Point2::new(4.0, 0.0),
            Point2::new(4.0, 4.0),
            Point2::new(0.0, 4.0),
        ];
        assert!(point_in_polygon(&Point2::new(2.0, 2.0), &square));
        assert!(!point_in_polygon(&Point2::new(5.0, 2.0), &square));
        assert!(!point_in_polygon(&Point2::new(2.0, 2.0), &square[..2]));
    }

    #[test]
    fn ego_frame_x_forward_y_left() {
        // Ego at (1, 1) facing north: a point 3 m north is ahead, one 2 m west is to the left.
        let f = EgoFrame::new(Point2::new(1.0, 1.0), FRAC_PI_2);
        let ahead = f.to_local(&Point2::new(1.0, 4.0));
        assert!(close(ahead.x, 3.0) && close(ahead.y, 0.0));
        let left = f.to_local(&Point2::new(-1.0, 1.0));
        assert!(close(left.x, 0.0) && close(left.y, 2.0));
        let back = f.to_world(&left);
        assert!(close(back.x, -1.0) && close(back.y, 1.0));
    }

    proptest::proptest! {
        #[test]
        fn overlap_is_symmetric_and_contains_implies_overlap(
            x in -10.0..10.0f64, y in -10.0..10.0f64, h1 in -4.0..4.0f64, h2 in -4.0..4.0f64,
            l in 0.5..6.0f64, w in 0.5..3.0f64,
        ) {
            let a = rect(0.0, 0.0, h1, 4.5, 1.8);
            let b = rect(x, y, h2, l, w);
            proptest::prop_assert_eq!(a.overlaps(&b), b.overlaps(&a));
            if a.contains_point(&b.center()) {
                proptest::prop_assert!(a.overlaps(&b));
            }
            // Rotating and translating the whole scene keeps the answer.
            let frame = EgoFrame::new(Point2::new(3.0, -7.0), 0.7);
            let move_rect = |r: &OrientedRect| {
                OrientedRect::new(frame.to_world(&r.center()), r.heading() + 0.7,
                    2.0 * r.half_length(), 2.0 * r.half_width()).unwrap()
            };
            proptest::prop_assert_eq!(a.overlaps(&b), move_rect(&a).overlaps(&move_rect(&b)));
        }
    }
}
