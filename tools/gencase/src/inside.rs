//! Which lattice points lie inside a closed surface, by signed ray crossings along lattice rows
//! (issue "gencase on real CAD hulls", item 2).
//!
//! The generalised winding number (`Surface::winding`) sums a solid angle over every triangle
//! for every point: exact and robust on imperfect meshes, but points x triangles, minutes to
//! hours on a CAD hull at a fine dp. Here every lattice row along x (fixed y, z) is crossed with
//! the triangles whose (y, z) box it passes through (found through the box, not by a search), the
//! crossings are sorted along the row, and a point's winding number is the sum of the signs of
//! the crossings after it (+1 where the row leaves through an outward face, -1 where it enters):
//! for a closed, consistently oriented surface that is the winding number itself, an integer,
//! so a point is inside when it is 1 or more, as `winding > 0.5` says. Cost: triangles times the
//! rows each one spans, plus points times a few crossings.
//!
//! Rows the test cannot decide exactly fall back to the winding number for each of their points:
//! a row that grazes a triangle's edge or vertex (a barycentric coordinate within 1e-10 of 0)
//! or lies in a triangle's plane, and a point within 1e-9 dp of a crossing (on the surface). An
//! open mesh (gencase --allow-open) is left entirely to the winding number, which bridges gaps
//! where parity cannot.

use crate::geom::{self, V3};
use crate::surface::Surface;
use rayon::prelude::*;

/// Barycentric margin under which a row is taken to graze an edge or a vertex.
const GRAZE: f64 = 1e-10;

/// Lattice rows along x: points (xs[i], ys[j], zs[k]), each axis increasing, dp apart.
pub struct Rows<'a> {
    pub xs: &'a [f64],
    pub ys: &'a [f64],
    pub zs: &'a [f64],
    pub dp: f64,
}

/// One row's crossings: (x, sign), or None where the row must fall back to the winding number.
type Crossings = Option<Vec<(f64, i32)>>;

impl Rows<'_> {
    /// Inside flags for every point, indexed (i * ys.len() + j) * zs.len() + k (x slowest, as
    /// gencase's body lattice), and how many points needed the winding number. None for an
    /// open surface.
    pub fn inside(&self, s: &Surface) -> Option<(Vec<bool>, usize)> {
        if !s.report.is_closed() {
            return None;
        }
        let (ny, nz) = (self.ys.len(), self.zs.len());
        let mut rows: Vec<Crossings> = vec![Some(Vec::new()); ny * nz];
        let span = |axis: &[f64], lo: f64, hi: f64| {
            // Indices of the (sorted) coordinates within [lo, hi], a margin either side.
            let a = axis.partition_point(|&v| v < lo - 1e-12 * (1.0 + lo.abs()));
            let b = axis.partition_point(|&v| v <= hi + 1e-12 * (1.0 + hi.abs()));
            a..b
        };
        for t in &s.triangles {
            let (a, b, c) = (s.vertices[t[0]], s.vertices[t[1]], s.vertices[t[2]]);
            let (ylo, yhi) = (a[1].min(b[1]).min(c[1]), a[1].max(b[1]).max(c[1]));
            let (zlo, zhi) = (a[2].min(b[2]).min(c[2]), a[2].max(b[2]).max(c[2]));
            // Twice the signed area of the (y, z) projection: the x component of the normal.
            let d = (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]);
            let scale = (yhi - ylo).max(zhi - zlo).powi(2);
            for j in span(self.ys, ylo, yhi) {
                for k in span(self.zs, zlo, zhi) {
                    let row = &mut rows[j * nz + k];
                    let Some(list) = row else { continue };
                    match crossing(a, b, c, d, scale, self.ys[j], self.zs[k]) {
                        Hit::None => {}
                        Hit::At(x, sign) => list.push((x, sign)),
                        Hit::Graze => *row = None,
                    }
                }
            }
        }
        let nx = self.xs.len();
        let on_surface = 1e-9 * self.dp;
        // Per row: Some(flags along x) or None (winding number for each point).
        let flags: Vec<Option<Vec<bool>>> = rows
            .into_par_iter()
            .map(|row| {
                let mut list = row?;
                list.sort_by(|p, q| p.0.total_cmp(&q.0));
                let mut out = vec![false; nx];
                // Walk from the right end: the winding number is the sum over crossings after x.
                let (mut w, mut next) = (0i32, list.len());
                for i in (0..nx).rev() {
                    let x = self.xs[i];
                    while next > 0 && list[next - 1].0 > x {
                        next -= 1;
                        w += list[next].1;
                    }
                    let near = |m: usize| (list[m].0 - x).abs() <= on_surface;
                    if (next < list.len() && near(next)) || (next > 0 && near(next - 1)) {
                        return None;
                    }
                    out[i] = w >= 1;
                }
                Some(out)
            })
            .collect();
        let fallback: Vec<usize> = (0..ny * nz).filter(|&r| flags[r].is_none()).collect();
        let mut inside = vec![false; nx * ny * nz];
        for (r, f) in flags.iter().enumerate() {
            if let Some(f) = f {
                for (i, &v) in f.iter().enumerate() {
                    inside[i * ny * nz + r] = v;
                }
            }
        }
        // The undecided rows, point by point, by the winding number.
        let decided: Vec<(usize, bool)> = fallback
            .par_iter()
            .flat_map_iter(|&r| {
                let (j, k) = (r / nz, r % nz);
                (0..nx).map(move |i| {
                    let p: V3 = [self.xs[i], self.ys[j], self.zs[k]];
                    (i * ny * nz + r, s.winding(p) > 0.5)
                })
            })
            .collect();
        for &(n, v) in &decided {
            inside[n] = v;
        }
        Some((inside, decided.len()))
    }
}

enum Hit {
    None,
    At(f64, i32),
    Graze,
}

/// Where the row {y, z} crosses triangle abc (d: twice its signed (y, z) area, `scale` the
/// square of its (y, z) size, for the test of a triangle seen edge-on).
fn crossing(a: V3, b: V3, c: V3, d: f64, scale: f64, y: f64, z: f64) -> Hit {
    if d.abs() <= 1e-12 * scale {
        // Edge-on to the row (a face along x, as a prismatic hull's bottom and sides): its
        // (y, z) shadow is a segment, and the row crosses nothing unless it runs in the face's
        // plane, on that segment: then it cannot be decided here.
        let q = [y, z];
        let on = [(a, b), (b, c), (c, a)].iter().any(|(p, r)| {
            let s = geom::closest_on_segment(q, [p[1], p[2]], [r[1], r[2]]);
            (s[0] - y).hypot(s[1] - z) <= 1e-9 * scale.sqrt().max(f64::MIN_POSITIVE)
        });
        return if on { Hit::Graze } else { Hit::None };
    }
    let l1 = ((y - a[1]) * (c[2] - a[2]) - (z - a[2]) * (c[1] - a[1])) / d;
    let l2 = ((b[1] - a[1]) * (z - a[2]) - (b[2] - a[2]) * (y - a[1])) / d;
    let l0 = 1.0 - l1 - l2;
    let lo = l0.min(l1).min(l2);
    if lo < -GRAZE {
        return Hit::None;
    }
    if lo <= GRAZE {
        return Hit::Graze;
    }
    Hit::At(
        l0 * a[0] + l1 * b[0] + l2 * c[0],
        if d > 0.0 { 1 } else { -1 },
    )
}
