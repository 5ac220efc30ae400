//! Convex polygons in the world `xy` plane, as vertices and half-planes, for the ZMP.

use crate::error::ContactError;

/// A half-plane `normal · p ≤ offset` with a unit outward `normal`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Halfplane {
    pub normal: [f64; 2],
    pub offset: f64,
}

/// A convex polygon: counter-clockwise vertices and one half-plane per edge.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    pub vertices: Vec<[f64; 2]>,
    pub edges: Vec<Halfplane>,
}

impl Polygon {
    /// The convex hull of `points` (at least three, not all on one line).
    pub fn convex_hull(points: &[[f64; 2]]) -> Result<Polygon, ContactError> {
        if points
            .iter()
            .any(|p| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Err(ContactError::Input("polygon vertex is not finite".into()));
        }
        let mut pts = points.to_vec();
        pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        pts.dedup();
        let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
            (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
        };
        // Andrew's monotone chain: lower hull then upper hull, counter-clockwise.
        let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * pts.len());
        for pass in 0..2 {
            let start = hull.len();
            let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
                Box::new(pts.iter())
            } else {
                Box::new(pts.iter().rev())
            };
            for &p in iter {
                while hull.len() >= start + 2
                    && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
                {
                    hull.pop();
                }
                hull.push(p);
            }
            hull.pop();
        }
        let scale = pts
            .iter()
            .flat_map(|p| p.iter())
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(1e-3);
        let area: f64 = (0..hull.len())
            .map(|k| cross([0.0, 0.0], hull[k], hull[(k + 1) % hull.len()]))
            .sum::<f64>()
            * 0.5;
        if hull.len() < 3 || area <= 1e-12 * scale * scale {
            return Err(ContactError::Input(format!(
                "a support polygon needs three points not on one line (got {} distinct)",
                pts.len()
            )));
        }
        Ok(Polygon::from_ccw(hull))
    }

    /// The regular polygon with `edges` vertices on the circle of `radius` around `center`
    /// (inscribed, so it lies inside the disc).
    pub fn regular(center: [f64; 2], radius: f64, edges: usize) -> Polygon {
        let vertices = (0..edges)
            .map(|k| {
                let t = 2.0 * std::f64::consts::PI * k as f64 / edges as f64;
                [center[0] + radius * t.cos(), center[1] + radius * t.sin()]
            })
            .collect();
        Polygon::from_ccw(vertices)
    }

    fn from_ccw(vertices: Vec<[f64; 2]>) -> Polygon {
        let n = vertices.len();
        let edges = (0..n)
            .map(|k| {
                let (a, b) = (vertices[k], vertices[(k + 1) % n]);
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let len = dx.hypot(dy);
                let normal = [dy / len, -dx / len];
                Halfplane {
                    normal,
                    offset: normal[0] * a[0] + normal[1] * a[1],
                }
            })
            .collect();
        Polygon { vertices, edges }
    }

    /// Distance from `p` to the boundary, positive inside, negative outside (exact inside;
    /// outside, the largest violation of an edge's half-plane).
    pub fn signed_distance(&self, p: [f64; 2]) -> f64 {
        self.edges
            .iter()
            .map(|e| e.offset - e.normal[0] * p[0] - e.normal[1] * p[1])
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_of_a_square_with_inner_points() {
        let p = Polygon::convex_hull(&[
            [0.0, 0.0],
            [1.0, 0.0],
            [0.5, 0.5],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.2, 0.9],
        ])
        .unwrap();
        assert_eq!(p.vertices.len(), 4);
        assert!((p.signed_distance([0.5, 0.5]) - 0.5).abs() < 1e-15);
        assert!((p.signed_distance([0.9, 0.5]) - 0.1).abs() < 1e-15);
        assert!((p.signed_distance([1.5, 0.5]) + 0.5).abs() < 1e-15);
    }

    #[test]
    fn degenerate_hulls_are_refused() {
        assert!(Polygon::convex_hull(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).is_err());
        assert!(Polygon::convex_hull(&[[0.0, 0.0], [1.0, 1.0]]).is_err());
        assert!(Polygon::convex_hull(&[[0.0, 0.0], [1.0, f64::NAN], [0.0, 1.0]]).is_err());
    }

    #[test]
    fn regular_polygon_is_inscribed() {
        let p = Polygon::regular([1.0, 2.0], 0.05, 16);
        let apothem = 0.05 * (std::f64::consts::PI / 16.0).cos();
        assert!((p.signed_distance([1.0, 2.0]) - apothem).abs() < 1e-15);
        for v in &p.vertices {
            assert!(p.signed_distance(*v).abs() < 1e-15);
        }
    }
}
