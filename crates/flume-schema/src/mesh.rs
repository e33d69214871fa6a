//! Triangle meshes from STL files (binary or ASCII), in f64.

use std::collections::HashMap;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("{path}: cannot read STL: {message}")]
    Read { path: String, message: String },
    #[error("{path}: the STL has no triangles")]
    Empty { path: String },
}

#[derive(Debug, Clone)]
pub struct Mesh {
    pub vertices: Vec<[f64; 3]>,
    pub triangles: Vec<[usize; 3]>,
}

/// Rotation matrix for roll (x), pitch (y), yaw (z), applied in the order roll, pitch, yaw
/// (R = Rz Ry Rx). Pitch is positive about +y; with the bow at -x, a positive pitch raises the bow.
/// The same rotation as nalgebra's `from_euler_angles(roll, pitch, yaw)`, which the solver's
/// bodies use, so a placed mesh and a body's attitude agree.
pub fn rotation_matrix(rot: [f64; 3]) -> [[f64; 3]; 3] {
    let r = nalgebra::Rotation3::from_euler_angles(rot[0], rot[1], rot[2]);
    std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)]))
}

/// Bounding box of points.
pub fn bounds(v: &[[f64; 3]]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in v {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

impl Mesh {
    /// The closed, outward-oriented box [lo, hi] as 12 triangles (tests, simple bodies).
    pub fn cuboid(lo: [f64; 3], hi: [f64; 3]) -> Mesh {
        let v = |i: usize| -> [f64; 3] {
            std::array::from_fn(|k| if (i >> k) & 1 == 0 { lo[k] } else { hi[k] })
        };
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        Mesh {
            vertices: (0..8).map(v).collect(),
            triangles: quads
                .iter()
                .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
                .collect(),
        }
    }

    /// Every triangle split into n x n by a barycentric grid: the same surface, n^2 times the
    /// triangles. Points on an edge are computed from the edge's two vertices alone, by an
    /// expression whose bits do not depend on the triangle or the direction it runs the edge in
    /// (sums and products commute exactly), so neighbours share them and the result is as
    /// closed as the mesh; corners keep their vertex.
    pub fn subdivided(&self, n: usize) -> Mesh {
        if n <= 1 {
            return self.clone();
        }
        let mut out = Mesh {
            vertices: Vec::new(),
            triangles: Vec::new(),
        };
        let nf = n as f64;
        for t in &self.triangles {
            let v = t.map(|i| self.vertices[i]);
            // Grid point (i, j): weights (n - i - j, i, j) on the triangle's vertices.
            let point = |i: usize, j: usize| -> [f64; 3] {
                let w = [n - i - j, i, j];
                if let Some(k) = w.iter().position(|&wk| wk == n) {
                    return v[k];
                }
                std::array::from_fn(|c| {
                    // Zero-weight terms left out: an edge point is (wa a + wb b) / n only.
                    let mut terms = (0..3).filter(|&k| w[k] > 0).map(|k| w[k] as f64 * v[k][c]);
                    let first = terms.next().expect("some weight is positive");
                    terms.fold(first, |s, x| s + x) / nf
                })
            };
            let mut index = vec![vec![0usize; n + 1]; n + 1];
            for i in 0..=n {
                for j in 0..=(n - i) {
                    index[i][j] = out.vertices.len();
                    out.vertices.push(point(i, j));
                }
            }
            for i in 0..n {
                for j in 0..(n - i) {
                    out.triangles
                        .push([index[i][j], index[i + 1][j], index[i][j + 1]]);
                    if i + j + 1 < n {
                        out.triangles
                            .push([index[i + 1][j], index[i + 1][j + 1], index[i][j + 1]]);
                    }
                }
            }
        }
        out.weld(0.0);
        out
    }

    /// The mesh as ASCII STL text (facet normals left zero: readers recompute them).
    pub fn to_ascii_stl(&self) -> String {
        let mut s = String::from("solid flume\n");
        for t in &self.triangles {
            s += "facet normal 0 0 0\nouter loop\n";
            for &i in t {
                let p = self.vertices[i];
                s += &format!(
                    "vertex {:e} {:e} {:e}\n",
                    p[0] as f32, p[1] as f32, p[2] as f32
                );
            }
            s += "endloop\nendfacet\n";
        }
        s + "endsolid flume\n"
    }

    /// Reads an STL and welds its vertices by value ([`Mesh::weld`] with tolerance 0).
    pub fn read(path: &Path) -> Result<Mesh, MeshError> {
        Ok(Self::read_welded(path, 0.0)?.0)
    }

    /// Reads an STL and welds vertices closer than `tolerance` [in the file's units] (0: equal
    /// values); returns the mesh and how many vertices were merged into others.
    pub fn read_welded(path: &Path, tolerance: f64) -> Result<(Mesh, usize), MeshError> {
        let mut mesh = Self::read_raw(path)?;
        let merged = mesh.weld(tolerance);
        Ok((mesh, merged))
    }

    /// Merges vertices of equal value, or within `tolerance` of one another (0: equal values
    /// only), and points the triangles at the survivors; returns how many were merged. A mesh
    /// modelled as a half and mirrored has its centreline vertices at y = +0 on one side and -0
    /// on the other: equal values, different bits, so a reader that welds by bits (as stl_io
    /// does) leaves the two halves unjoined and the hull open. Within a tolerance, vertices are
    /// merged into the first one met within it (cells of the tolerance's size), so a chain of
    /// close vertices does not collapse beyond it.
    pub fn weld(&mut self, tolerance: f64) -> usize {
        // Adding 0 turns -0 into +0; then equal values have equal bits.
        let canon = |p: [f64; 3]| p.map(|c| c + 0.0);
        let n = self.vertices.len();
        let mut keep: Vec<[f64; 3]> = Vec::with_capacity(n);
        let mut remap = vec![0usize; n];
        if tolerance > 0.0 {
            let cell = |p: [f64; 3]| p.map(|c| (c / tolerance).floor() as i64);
            let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
            for (i, v) in self.vertices.iter().enumerate() {
                let p = canon(*v);
                let c = cell(p);
                let mut found = None;
                'search: for dx in -1..=1 {
                    for dy in -1..=1 {
                        for dz in -1..=1 {
                            let key = [c[0] + dx, c[1] + dy, c[2] + dz];
                            for &k in grid.get(&key).map(|v| v.as_slice()).unwrap_or(&[]) {
                                let q = keep[k];
                                let d2: f64 = (0..3).map(|j| (p[j] - q[j]).powi(2)).sum();
                                if d2 <= tolerance * tolerance {
                                    found = Some(k);
                                    break 'search;
                                }
                            }
                        }
                    }
                }
                remap[i] = found.unwrap_or_else(|| {
                    keep.push(p);
                    grid.entry(c).or_default().push(keep.len() - 1);
                    keep.len() - 1
                });
            }
        } else {
            let mut seen: HashMap<[u64; 3], usize> = HashMap::new();
            for (i, v) in self.vertices.iter().enumerate() {
                let p = canon(*v);
                remap[i] = *seen.entry(p.map(f64::to_bits)).or_insert_with(|| {
                    keep.push(p);
                    keep.len() - 1
                });
            }
        }
        let merged = n - keep.len();
        self.vertices = keep;
        for t in &mut self.triangles {
            *t = t.map(|i| remap[i]);
        }
        merged
    }

    fn read_raw(path: &Path) -> Result<Mesh, MeshError> {
        let name = path.display().to_string();
        let mut file = std::fs::File::open(path).map_err(|e| MeshError::Read {
            path: name.clone(),
            message: e.to_string(),
        })?;
        let m = stl_io::read_stl(&mut file).map_err(|e| MeshError::Read {
            path: name.clone(),
            message: e.to_string(),
        })?;
        if m.faces.is_empty() {
            return Err(MeshError::Empty { path: name });
        }
        Ok(Mesh {
            vertices: m
                .vertices
                .iter()
                .map(|v| [v.0[0] as f64, v.0[1] as f64, v.0[2] as f64])
                .collect(),
            triangles: m.faces.iter().map(|f| f.vertices).collect(),
        })
    }

    /// Maps a point of the STL frame into the domain: p' = position + R (p - cog).
    pub fn place(p: [f64; 3], cog: [f64; 3], position: [f64; 3], rot: [f64; 3]) -> [f64; 3] {
        let r = rotation_matrix(rot);
        let d = [p[0] - cog[0], p[1] - cog[1], p[2] - cog[2]];
        std::array::from_fn(|i| position[i] + r[i][0] * d[0] + r[i][1] * d[1] + r[i][2] * d[2])
    }

    /// Bounding box of the mesh placed in the domain.
    pub fn placed_bounds(
        &self,
        cog: [f64; 3],
        position: [f64; 3],
        rot: [f64; 3],
    ) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for v in &self.vertices {
            let q = Self::place(*v, cog, position, rot);
            for k in 0..3 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        (lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuboid_is_closed_and_reads_back_from_ascii() {
        let m = Mesh::cuboid([0.0; 3], [1.0, 2.0, 3.0]);
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("box.stl");
        std::fs::write(&p, m.to_ascii_stl()).unwrap();
        let back = Mesh::read(&p).unwrap();
        assert_eq!(back.triangles.len(), 12);
        assert_eq!(back.vertices.len(), 8);
    }

    #[test]
    fn positive_pitch_raises_the_bow() {
        // Bow at -x: a point 1 m ahead of the CG must go up under a positive pitch.
        let q = Mesh::place([-1.0, 0.0, 0.0], [0.0; 3], [0.0; 3], [0.0, 0.1, 0.0]);
        assert!(q[2] > 0.0, "{q:?}");
        assert!((q[2] - 0.1f64.sin()).abs() < 1e-12);
    }

    #[test]
    fn the_rotation_is_yaw_after_pitch_after_roll() {
        // R = Rz(yaw) Ry(pitch) Rx(roll), from the elementary rotations multiplied by hand.
        let (r, p, y) = (0.3f64, -0.2f64, 1.1f64);
        let rx = [
            [1.0, 0.0, 0.0],
            [0.0, r.cos(), -r.sin()],
            [0.0, r.sin(), r.cos()],
        ];
        let ry = [
            [p.cos(), 0.0, p.sin()],
            [0.0, 1.0, 0.0],
            [-p.sin(), 0.0, p.cos()],
        ];
        let rz = [
            [y.cos(), -y.sin(), 0.0],
            [y.sin(), y.cos(), 0.0],
            [0.0, 0.0, 1.0],
        ];
        let mul = |a: [[f64; 3]; 3], b: [[f64; 3]; 3]| -> [[f64; 3]; 3] {
            std::array::from_fn(|i| {
                std::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum())
            })
        };
        let want = mul(rz, mul(ry, rx));
        let got = rotation_matrix([r, p, y]);
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    (got[i][j] - want[i][j]).abs() < 1e-15,
                    "{got:?} vs {want:?}"
                );
            }
        }
    }
}
