//! A closed triangle surface: topology check (open edges, inconsistent orientation, degenerate
//! triangles), repair of orientation, volume and centroid by the divergence theorem, the
//! generalised winding number (inside test) and nearest surface points.

use crate::geom::{self, V3, closest_on_triangle, cross, dot, norm, solid_angle, sub};
use flume_schema::mesh::Mesh;
use std::collections::HashMap;

/// What the topology check found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshReport {
    pub triangles: usize,
    pub vertices: usize,
    /// Edges used by one triangle only.
    pub open_edges: usize,
    /// Edges used by more than two triangles.
    pub non_manifold_edges: usize,
    /// Triangles whose orientation disagreed with their neighbours (re-oriented).
    pub flipped: usize,
    /// Triangles of (near) zero area (dropped).
    pub degenerate: usize,
    /// A shell faced inwards (negative volume of its own) and was turned.
    pub inverted: bool,
    /// Connected pieces of the surface.
    pub shells: usize,
    /// Shells that faced inwards and were turned.
    pub inverted_shells: usize,
    /// Where the surface is open: first open edge and the box around all open edges.
    pub open_at: Option<(V3, V3)>,
    pub open_box: Option<(V3, V3)>,
    /// Every open (1) and non-manifold (2) edge, for `gencase --defects`.
    pub defects: Vec<(V3, V3, u8)>,
}

impl MeshReport {
    pub fn is_closed(&self) -> bool {
        self.open_edges == 0 && self.non_manifold_edges == 0
    }
    pub fn describe(&self) -> String {
        let mut s = format!(
            "{} triangles, {} vertices: {} open edges, {} non-manifold edges, {} flipped and {} degenerate triangles",
            self.triangles,
            self.vertices,
            self.open_edges,
            self.non_manifold_edges,
            self.flipped,
            self.degenerate
        );
        if self.inverted {
            s += &format!(
                ", {} of {} shells pointed inwards (turned)",
                self.inverted_shells, self.shells
            );
        }
        if let (Some((a, b)), Some((lo, hi))) = (self.open_at, self.open_box) {
            s += &format!(
                "; open at the edge ({:.4}, {:.4}, {:.4})-({:.4}, {:.4}, {:.4}), open edges within x [{:.4}, {:.4}], y [{:.4}, {:.4}], z [{:.4}, {:.4}]",
                a[0], a[1], a[2], b[0], b[1], b[2], lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]
            );
        }
        s
    }
}

/// A checked, consistently and outward-oriented triangle surface.
#[derive(Debug, Clone)]
pub struct Surface {
    pub vertices: Vec<V3>,
    pub triangles: Vec<[usize; 3]>,
    pub report: MeshReport,
}

fn edge_key(a: usize, b: usize) -> (usize, usize) {
    (a.min(b), a.max(b))
}

impl Surface {
    /// Checks a mesh and orients it consistently outwards. Degenerate triangles are dropped;
    /// triangles oriented against their neighbours are turned. Open meshes are returned with the
    /// open edges counted: the caller decides whether to refuse them.
    pub fn new(mesh: &Mesh) -> Surface {
        let vertices = mesh.vertices.clone();
        let (lo, hi) = bounds(&vertices);
        let diag2 = dot(sub(hi, lo), sub(hi, lo)).max(1e-300);
        let mut report = MeshReport {
            triangles: mesh.triangles.len(),
            vertices: vertices.len(),
            ..Default::default()
        };
        let mut tris: Vec<[usize; 3]> = Vec::with_capacity(mesh.triangles.len());
        for t in &mesh.triangles {
            let area2 = norm(cross(
                sub(vertices[t[1]], vertices[t[0]]),
                sub(vertices[t[2]], vertices[t[0]]),
            ));
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || area2 <= 1e-14 * diag2 {
                report.degenerate += 1;
            } else {
                tris.push(*t);
            }
        }
        // Edge -> triangles using it.
        let mut edges: HashMap<(usize, usize), Vec<usize>> = HashMap::new();
        for (i, t) in tris.iter().enumerate() {
            for k in 0..3 {
                edges
                    .entry(edge_key(t[k], t[(k + 1) % 3]))
                    .or_default()
                    .push(i);
            }
        }
        let mut open_lo = [f64::INFINITY; 3];
        let mut open_hi = [f64::NEG_INFINITY; 3];
        let mut keys: Vec<_> = edges.keys().copied().collect();
        keys.sort_unstable();
        for key in &keys {
            let users = &edges[key];
            if users.len() == 1 {
                report.open_edges += 1;
                let (a, b) = (vertices[key.0], vertices[key.1]);
                report.defects.push((a, b, 1));
                report.open_at.get_or_insert((a, b));
                for p in [a, b] {
                    for k in 0..3 {
                        open_lo[k] = open_lo[k].min(p[k]);
                        open_hi[k] = open_hi[k].max(p[k]);
                    }
                }
            } else if users.len() > 2 {
                report.non_manifold_edges += 1;
                report.defects.push((vertices[key.0], vertices[key.1], 2));
            }
        }
        if report.open_edges > 0 {
            report.open_box = Some((open_lo, open_hi));
        }
        // Orientation: propagate from one triangle per connected piece across manifold edges;
        // a neighbour must traverse the shared edge in the opposite direction.
        let directed =
            |t: &[usize; 3], a: usize, b: usize| (0..3).any(|k| t[k] == a && t[(k + 1) % 3] == b);
        let mut state: Vec<Option<bool>> = vec![None; tris.len()]; // Some(true) = turn it
        let mut pieces: Vec<Vec<usize>> = Vec::new();
        for seed in 0..tris.len() {
            if state[seed].is_some() {
                continue;
            }
            state[seed] = Some(false);
            let mut stack = vec![seed];
            let mut piece = vec![seed];
            while let Some(i) = stack.pop() {
                let mut t = tris[i];
                if state[i] == Some(true) {
                    t.swap(1, 2);
                }
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    let users = &edges[&edge_key(a, b)];
                    if users.len() != 2 {
                        continue;
                    }
                    let j = if users[0] == i { users[1] } else { users[0] };
                    if state[j].is_none() {
                        // Consistent neighbour has b -> a.
                        state[j] = Some(directed(&tris[j], a, b));
                        stack.push(j);
                        piece.push(j);
                    }
                }
            }
            let turned = piece.iter().filter(|&&i| state[i] == Some(true)).count();
            // The minority is what was flipped: turn that one.
            if 2 * turned > piece.len() {
                for &i in &piece {
                    state[i] = state[i].map(|s| !s);
                }
            }
            report.flipped += turned.min(piece.len() - turned);
            pieces.push(piece);
        }
        for (t, s) in tris.iter_mut().zip(&state) {
            if *s == Some(true) {
                t.swap(1, 2);
            }
        }
        // Each closed shell faces outwards by its own signed volume: judged on the total, a
        // second, inverted shell would subtract its volume and lose its particles. (So a
        // cavity modelled as an inward-facing shell is not supported: it becomes a solid.)
        report.shells = pieces.len();
        for piece in &pieces {
            let v: f64 = piece
                .iter()
                .map(|&i| {
                    let t = tris[i];
                    let (a, b, c) = (vertices[t[0]], vertices[t[1]], vertices[t[2]]);
                    dot(a, cross(b, c))
                })
                .sum();
            if v < 0.0 {
                for &i in piece {
                    tris[i].swap(1, 2);
                }
                report.inverted_shells += 1;
            }
        }
        report.inverted = report.inverted_shells > 0;
        Surface {
            vertices,
            triangles: tris,
            report,
        }
    }

    pub fn tri(&self, i: usize) -> (V3, V3, V3) {
        let t = self.triangles[i];
        (
            self.vertices[t[0]],
            self.vertices[t[1]],
            self.vertices[t[2]],
        )
    }

    /// The enclosed volume on the y >= 0 side of the plane y = 0. By the divergence theorem
    /// with the field (0, y, 0), whose divergence is 1 and which vanishes on the plane (so the
    /// cut face adds nothing): the sum over the surface clipped to y >= 0 of y n_y dA, exact
    /// for flat triangles as (area vector)_y times the mean y of the piece.
    pub fn volume_y_positive(&self) -> f64 {
        let mut v = 0.0;
        let mut poly: Vec<V3> = Vec::with_capacity(4);
        for i in 0..self.triangles.len() {
            let (a, b, c) = self.tri(i);
            // Sutherland-Hodgman against y >= 0.
            poly.clear();
            let tri = [a, b, c];
            for k in 0..3 {
                let (p, q) = (tri[k], tri[(k + 1) % 3]);
                if p[1] >= 0.0 {
                    poly.push(p);
                }
                if (p[1] >= 0.0) != (q[1] >= 0.0) {
                    let t = p[1] / (p[1] - q[1]);
                    poly.push(std::array::from_fn(|d| p[d] + t * (q[d] - p[d])));
                }
            }
            for k in 1..poly.len().saturating_sub(1) {
                let (p, q, r) = (poly[0], poly[k], poly[k + 1]);
                let area_y = 0.5 * cross(sub(q, p), sub(r, p))[1];
                v += area_y * (p[1] + q[1] + r[1]) / 3.0;
            }
        }
        v
    }

    /// Enclosed volume, sum of signed tetrahedra (divergence theorem).
    pub fn volume(&self) -> f64 {
        (0..self.triangles.len())
            .map(|i| {
                let (a, b, c) = self.tri(i);
                dot(a, cross(b, c)) / 6.0
            })
            .sum()
    }

    /// Centroid of the enclosed volume.
    pub fn centroid(&self) -> V3 {
        let mut c = [0.0; 3];
        let mut v = 0.0;
        for i in 0..self.triangles.len() {
            let (a, b, d) = self.tri(i);
            let vi = dot(a, cross(b, d)) / 6.0;
            v += vi;
            for k in 0..3 {
                c[k] += vi * (a[k] + b[k] + d[k]) / 4.0;
            }
        }
        geom::scale(c, 1.0 / v)
    }

    pub fn bounds(&self) -> (V3, V3) {
        bounds(&self.vertices)
    }

    /// Generalised winding number at p: 1 inside a closed outward surface, 0 outside; smooth and
    /// close to 1/2 across small gaps, which makes it robust on imperfect meshes.
    pub fn winding(&self, p: V3) -> f64 {
        let mut w = 0.0;
        for t in &self.triangles {
            w += solid_angle(
                p,
                self.vertices[t[0]],
                self.vertices[t[1]],
                self.vertices[t[2]],
            );
        }
        w / (4.0 * std::f64::consts::PI)
    }

    /// Outward unit normal of triangle i.
    pub fn face_normal(&self, i: usize) -> V3 {
        let (a, b, c) = self.tri(i);
        geom::normalized(cross(sub(b, a), sub(c, a)))
    }

    /// Applies p' = position + R (p - cog) to every vertex.
    pub fn placed(&self, cog: V3, position: V3, rotation: V3) -> Surface {
        let mut s = self.clone();
        for v in &mut s.vertices {
            *v = Mesh::place(*v, cog, position, rotation);
        }
        s
    }
}

pub use flume_schema::mesh::bounds;

/// Nearest surface points within a radius, through a uniform grid of triangle lists: a triangle
/// is listed in every cell its box, grown by the radius, touches, so a point's own cell lists
/// every triangle closer than the radius.
pub struct NearestGrid<'a> {
    surface: &'a Surface,
    lo: V3,
    cell: f64,
    dims: [usize; 3],
    cells: Vec<Vec<u32>>,
    pub radius: f64,
}

impl<'a> NearestGrid<'a> {
    pub fn new(surface: &'a Surface, radius: f64) -> NearestGrid<'a> {
        let (lo, hi) = surface.bounds();
        let lo = sub(lo, [radius; 3]);
        let cell = radius.max(1e-9);
        let dims: [usize; 3] =
            std::array::from_fn(|k| (((hi[k] + radius - lo[k]) / cell).ceil() as usize).max(1));
        let mut cells = vec![Vec::new(); dims[0] * dims[1] * dims[2]];
        for i in 0..surface.triangles.len() {
            let (a, b, c) = surface.tri(i);
            let tlo: V3 = std::array::from_fn(|k| a[k].min(b[k]).min(c[k]) - radius);
            let thi: V3 = std::array::from_fn(|k| a[k].max(b[k]).max(c[k]) + radius);
            let r0: [usize; 3] = std::array::from_fn(|k| {
                (((tlo[k] - lo[k]) / cell).floor().max(0.0) as usize).min(dims[k] - 1)
            });
            let r1: [usize; 3] = std::array::from_fn(|k| {
                (((thi[k] - lo[k]) / cell).floor().max(0.0) as usize).min(dims[k] - 1)
            });
            for x in r0[0]..=r1[0] {
                for y in r0[1]..=r1[1] {
                    for z in r0[2]..=r1[2] {
                        cells[(x * dims[1] + y) * dims[2] + z].push(i as u32);
                    }
                }
            }
        }
        NearestGrid {
            surface,
            lo,
            cell,
            dims,
            cells,
            radius,
        }
    }

    /// Nearest surface point and its triangle, if closer than the radius.
    pub fn nearest(&self, p: V3) -> Option<(V3, usize, f64)> {
        let idx: [i64; 3] =
            std::array::from_fn(|k| ((p[k] - self.lo[k]) / self.cell).floor() as i64);
        if (0..3).any(|k| idx[k] < 0 || idx[k] >= self.dims[k] as i64) {
            return None;
        }
        let list = &self.cells
            [(idx[0] as usize * self.dims[1] + idx[1] as usize) * self.dims[2] + idx[2] as usize];
        let mut best: Option<(V3, usize, f64)> = None;
        for &t in list {
            let (a, b, c) = self.surface.tri(t as usize);
            let q = closest_on_triangle(p, a, b, c);
            let d = norm(sub(q, p));
            if d <= self.radius && best.is_none_or(|b| d < b.2) {
                best = Some((q, t as usize, d));
            }
        }
        best
    }
}
