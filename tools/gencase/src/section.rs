//! The centre-plane section of a closed surface, for 2D cases: the surface cut by the plane
//! y = y0 into oriented segments in the x-z plane, with the 2D winding number and nearest points.

use crate::geom::{closest_on_segment, subtended_angle};
use crate::surface::Surface;

/// Oriented segments of the section, in (x, z), with the outward in-plane normal of each.
#[derive(Debug, Clone)]
pub struct Section {
    pub segments: Vec<([f64; 2], [f64; 2])>,
    pub normals: Vec<[f64; 2]>,
}

impl Section {
    /// Cuts `s` at y = y0. Pass a y0 that no vertex lies on exactly (the shipped hull has its keel
    /// and deck centre line at y = 0, so 2D cases cut at a hair's breadth from it).
    pub fn cut(s: &Surface, y0: f64) -> Section {
        let mut out = Section {
            segments: Vec::new(),
            normals: Vec::new(),
        };
        for i in 0..s.triangles.len() {
            let (a, b, c) = s.tri(i);
            let pts = [a, b, c];
            let mut cut = Vec::with_capacity(2);
            for k in 0..3 {
                let (p, q) = (pts[k], pts[(k + 1) % 3]);
                let (dp, dq) = (p[1] - y0, q[1] - y0);
                if (dp < 0.0) != (dq < 0.0) {
                    let t = dp / (dp - dq);
                    cut.push([p[0] + t * (q[0] - p[0]), p[2] + t * (q[2] - p[2])]);
                }
            }
            if cut.len() != 2 {
                continue;
            }
            let n3 = s.face_normal(i);
            let n = [n3[0], n3[2]];
            let len = (n[0] * n[0] + n[1] * n[1]).sqrt();
            if len < 1e-12 {
                continue;
            }
            let n = [n[0] / len, n[1] / len];
            // Orient the segment so the outward normal is on its right: (dx, dz) x n > 0 ...
            let (p, q) = (cut[0], cut[1]);
            let d = [q[0] - p[0], q[1] - p[1]];
            let seg = if d[0] * n[1] - d[1] * n[0] < 0.0 {
                (p, q)
            } else {
                (q, p)
            };
            out.segments.push(seg);
            out.normals.push(n);
        }
        out
    }

    /// 2D winding number: 1 inside the section, 0 outside.
    pub fn winding(&self, p: [f64; 2]) -> f64 {
        let w: f64 = self
            .segments
            .iter()
            .map(|&(a, b)| subtended_angle(p, a, b))
            .sum();
        (w / (2.0 * std::f64::consts::PI)).abs()
    }

    /// Nearest point of the section, its segment and distance.
    pub fn nearest(&self, p: [f64; 2]) -> Option<([f64; 2], usize, f64)> {
        let mut best: Option<([f64; 2], usize, f64)> = None;
        for (i, &(a, b)) in self.segments.iter().enumerate() {
            let q = closest_on_segment(p, a, b);
            let d = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
            if best.is_none_or(|b| d < b.2) {
                best = Some((q, i, d));
            }
        }
        best
    }

    /// Enclosed area (shoelace over the oriented segments).
    pub fn area(&self) -> f64 {
        self.segments
            .iter()
            .map(|&(a, b)| 0.5 * (a[0] * b[1] - b[0] * a[1]))
            .sum::<f64>()
            .abs()
    }
}
