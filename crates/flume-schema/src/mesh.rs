//! Triangle meshes from STL files (binary or ASCII), in f64.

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

    pub fn read(path: &Path) -> Result<Mesh, MeshError> {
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
