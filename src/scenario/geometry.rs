//! Planar geometry in SUMO's network coordinates (metres, x east, y north).

use serde::Serialize;

/// A point in network coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Point {
    pub x: f64,
    pub y: f64,
}

impl Point {
    pub const fn new(x: f64, y: f64) -> Self {
        Point { x, y }
    }

    pub fn distance(self, other: Point) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }
}

/// A polyline's total length.
pub fn polyline_length(points: &[Point]) -> f64 {
    points.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// The point at arc length `s` along a polyline (clamped to its ends) and the heading
/// there in radians (counter-clockwise from +x). `None` for fewer than two points.
pub fn point_at(points: &[Point], s: f64) -> Option<(Point, f64)> {
    if points.len() < 2 {
        return None;
    }
    let mut left = s.max(0.0);
    let last = points.len() - 2;
    for (i, w) in points.windows(2).enumerate() {
        let len = w[0].distance(w[1]);
        let heading = (w[1].y - w[0].y).atan2(w[1].x - w[0].x);
        if left <= len || i == last {
            let t = if len > 0.0 {
                (left / len).min(1.0)
            } else {
                0.0
            };
            let p = Point::new(
                w[0].x + t * (w[1].x - w[0].x),
                w[0].y + t * (w[1].y - w[0].y),
            );
            return Some((p, heading));
        }
        left -= len;
    }
    None
}

/// The outline of a polyline widened by `width` (a lane's area): left side forward, right
/// side backward. Vertex normals are averaged so bends stay closed.
pub fn widen(points: &[Point], width: f64) -> Vec<Point> {
    let n = points.len();
    if n < 2 {
        return Vec::new();
    }
    let seg_normal = |a: Point, b: Point| {
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        let len = dx.hypot(dy).max(1e-9);
        (-dy / len, dx / len)
    };
    let half = width / 2.0;
    let normals: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let before = if i > 0 {
                Some(seg_normal(points[i - 1], points[i]))
            } else {
                None
            };
            let after = if i + 1 < n {
                Some(seg_normal(points[i], points[i + 1]))
            } else {
                None
            };
            match (before, after) {
                (Some(a), Some(b)) => {
                    let (x, y) = (a.0 + b.0, a.1 + b.1);
                    let len = x.hypot(y);
                    if len < 1e-9 {
                        a
                    } else {
                        (x / len, y / len)
                    }
                }
                (Some(a), None) | (None, Some(a)) => a,
                (None, None) => (0.0, 0.0),
            }
        })
        .collect();
    let mut outline: Vec<Point> = points
        .iter()
        .zip(&normals)
        .map(|(p, nrm)| Point::new(p.x + half * nrm.0, p.y + half * nrm.1))
        .collect();
    outline.extend(
        points
            .iter()
            .zip(&normals)
            .rev()
            .map(|(p, nrm)| Point::new(p.x - half * nrm.0, p.y - half * nrm.1)),
    );
    outline
}

/// A rectangle with any heading: a toll booth, a parking space, a spawn slot, a zone.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OrientedRect {
    pub centre: Point,
    /// Extent along `heading`, metres.
    pub length: f64,
    /// Extent across `heading`, metres.
    pub width: f64,
    /// Radians, counter-clockwise from +x.
    pub heading: f64,
}

impl OrientedRect {
    /// The rectangle covering `[s0, s1]` of a polyline's first segment direction, `width`
    /// wide and centred on the line: how lanes turn into rectangles.
    pub fn along(points: &[Point], s0: f64, s1: f64, width: f64) -> Option<Self> {
        let (a, heading) = point_at(points, s0)?;
        let (b, _) = point_at(points, s1)?;
        Some(OrientedRect {
            centre: Point::new((a.x + b.x) / 2.0, (a.y + b.y) / 2.0),
            length: a.distance(b),
            width,
            heading,
        })
    }

    /// Corners counter-clockwise, starting rear-right.
    pub fn corners(&self) -> [Point; 4] {
        let (s, c) = self.heading.sin_cos();
        let (hl, hw) = (self.length / 2.0, self.width / 2.0);
        let at = |u: f64, v: f64| {
            Point::new(self.centre.x + u * c - v * s, self.centre.y + u * s + v * c)
        };
        [at(-hl, -hw), at(hl, -hw), at(hl, hw), at(-hl, hw)]
    }

    /// Whether a point lies inside (the boundary counts as inside).
    pub fn contains(&self, p: Point) -> bool {
        let (s, c) = self.heading.sin_cos();
        let (dx, dy) = (p.x - self.centre.x, p.y - self.centre.y);
        let u = dx * c + dy * s;
        let v = -dx * s + dy * c;
        u.abs() <= self.length / 2.0 + 1e-9 && v.abs() <= self.width / 2.0 + 1e-9
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn point_at_walks_segments_and_clamps() {
        let line = [
            Point::new(0.0, 0.0),
            Point::new(10.0, 0.0),
            Point::new(10.0, 10.0),
        ];
        let (p, h) = point_at(&line, 15.0).unwrap();
        assert!((p.x - 10.0).abs() < 1e-9 && (p.y - 5.0).abs() < 1e-9);
        assert!((h - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
        let (end, _) = point_at(&line, 99.0).unwrap();
        assert_eq!(end, Point::new(10.0, 10.0));
        assert!(point_at(&line[..1], 0.0).is_none());
    }

    #[test]
    fn rect_corners_and_containment_agree() {
        let r = OrientedRect {
            centre: Point::new(5.0, 0.0),
            length: 10.0,
            width: 2.0,
            heading: std::f64::consts::FRAC_PI_2,
        };
        let c = r.corners();
        assert!((c[0].x - 6.0).abs() < 1e-9 && (c[0].y + 5.0).abs() < 1e-9);
        assert!(r.contains(Point::new(5.5, 4.9)));
        assert!(!r.contains(Point::new(6.5, 0.0)));
    }

    #[test]
    fn widen_of_a_straight_line_is_its_rectangle() {
        let o = widen(&[Point::new(0.0, 0.0), Point::new(4.0, 0.0)], 2.0);
        assert_eq!(
            o,
            vec![
                Point::new(0.0, 1.0),
                Point::new(4.0, 1.0),
                Point::new(4.0, -1.0),
                Point::new(0.0, -1.0)
            ]
        );
    }
}
