//! A body's pressure load integrated over its mesh (`loads = "surface"`, docs/cases.md), in
//! place of the pair loop's pressure term summed over its particles.
//!
//! Why: the symmetric pressure term summed over a body's particles is exact only where the
//! fluid's kernel support is whole. At a waterline it is cut by the free surface, and the body
//! particles that have water below and beside them but none above are pushed up (docs/
//! validation.md, "Buoyancy against h / draft": about 0.1 rho g h^2 per waterline in still water,
//! +4 % of a box's buoyancy at a draft of 1.4 h). A planing hull is all waterline: its wetted
//! bottom ends at the spray root and the chines, where the pressure rises from zero to the
//! stagnation pressure over a smoothing length, and its calm-water rise above rest grows as
//! 0.78 h at one dp (docs/validation.md, "Calm-water planing against Savitsky").
//!
//! What: points spread over the body's triangles (3D: each triangle cut into m^2 similar ones,
//! m = ceil(longest edge / (dp / 2)), a point at each one's centroid with its area; 2D: the mesh's
//! section at y = 0 cut into pieces of at most dp / 4, per metre of width). Each point takes the
//! nearest body particle (in the body's frame, fixed once) as its owner, and at each force
//! evaluation the density of the owner's mDBC ghost node extrapolated linearly to the point,
//! rho(x) = rho_g + grad rho . (x - r_g), the same first-order field mDBC gives the particle
//! itself; Tait's equation gives the pressure, clamped at 0 from below as the boundary
//! particle's density is clamped at rho0 (at a free surface the extrapolation dips below rho0
//! within a smoothing length, which would pull the body into the air). The point's load is -p n
//! dA, summed into the body's force and moment about its CG. A point whose owner found no fluid,
//! or took the Shepard mean (a support cut beyond mdbc.rs's DET_THRESHOLD) with a kernel sum
//! under `FILL_WET`, takes p = 0: the Shepard mean is the water's mean density within the
//! support wherever the node stands, so a ghost in the air above a waterline would carry the
//! pressure of the water below it onto a dry face. The pair loop then sums only the viscous
//! part of the body particles' force (roles.rs, `ContinuityAndViscousForce`), which stays the
//! body's friction.
//!
//! The fluid still feels the body through the pair loop's symmetric terms, so the exchange of
//! momentum between the two is no longer exact pair by pair; the difference is the spurious
//! waterline force itself.
//!
//! With `symmetry_y0` only the points of the y >= 0 half are kept (the body's loads are doubled,
//! effects/rigid_body.rs).

use crate::hooks::{BodyLoad, StepView};
use crate::mdbc::GhostField;
use crate::solver::{Solver, tait};
use anyhow::{Context, Result, bail};
use flume_schema::Case;
use flume_schema::mesh::Mesh;
use flume_schema::particles::NO_BODY;
use nalgebra::{UnitQuaternion, Vector3};
use std::collections::HashMap;

/// The kernel sum sum V W at a Shepard ghost node from which its mean counts as the water's
/// state there. Measured on the held 2D box (dp 0.05 m, coefh 1.5): the ghosts above its dry
/// top 0 to 5e-4, those beside its dry sides just above the waterline 0.18 (their Shepard mean
/// 648 Pa, the water's some way below), the wetted ones 0.43 to 0.77.
const FILL_WET: f64 = 0.3;

/// A point of a body's surface, in the body's frame (about its CG).
#[derive(Debug, Clone, Copy)]
struct Point {
    position: Vector3<f64>,
    /// The outward normal times the point's area [m^2] (2D: times its length [m]).
    area: Vector3<f64>,
    /// Index into `SurfacePressure::now`.
    owner: u32,
}

pub struct SurfacePressure {
    /// Per body, its surface points.
    points: Vec<Vec<Point>>,
    /// Owner index by particle id (u32::MAX for a particle that owns no point).
    owner_of: Vec<u32>,
    /// Per owner, its ghost's field at the last evaluation (None: no ghost found).
    now: Vec<Option<GhostField>>,
    /// The solver's equation of state (rho0, b, gamma), as `solver::tait` takes it.
    eos: (f32, f32, f32),
}

/// A body's particles (in its frame) hashed by cells of dp, to find each surface point's owner.
struct Hash<'a> {
    local: &'a [Vector3<f64>],
    cells: HashMap<[i64; 3], Vec<u32>>,
    dp: f64,
}

impl<'a> Hash<'a> {
    fn new(local: &'a [Vector3<f64>], dp: f64) -> Hash<'a> {
        let mut cells: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        for (j, p) in local.iter().enumerate() {
            cells.entry(Self::key(p, dp)).or_default().push(j as u32);
        }
        Hash { local, cells, dp }
    }

    fn key(p: &Vector3<f64>, cell: f64) -> [i64; 3] {
        [0, 1, 2].map(|k| (p[k] / cell).floor() as i64)
    }

    /// The nearest particle to x within `r` cells of x's (None where there is none).
    fn nearest_within(&self, x: &Vector3<f64>, r: i64) -> Option<usize> {
        let c = Self::key(x, self.dp);
        let mut best = (f64::INFINITY, None);
        for dx in -r..=r {
            for dy in -r..=r {
                for dz in -r..=r {
                    let list = self.cells.get(&[c[0] + dx, c[1] + dy, c[2] + dz]);
                    for &j in list.into_iter().flatten() {
                        let d = (self.local[j as usize] - x).norm_squared();
                        if d < best.0 {
                            best = (d, Some(j as usize));
                        }
                    }
                }
            }
        }
        best.1
    }

    /// The nearest particle to x: two cells around cover every particle within 2 dp, and a
    /// point of the surface has one of the body's within about dp (the lattice inside the mesh);
    /// then six; then, for a part of the mesh thinner than the lattice, the nearest of all.
    fn nearest(&self, x: &Vector3<f64>) -> usize {
        self.nearest_within(x, 2)
            .or_else(|| self.nearest_within(x, 6))
            .unwrap_or_else(|| {
                (0..self.local.len())
                    .min_by(|&a, &b| {
                        let da = (self.local[a] - x).norm_squared();
                        let db = (self.local[b] - x).norm_squared();
                        da.total_cmp(&db)
                    })
                    .expect("a body with particles")
            })
    }
}

impl SurfacePressure {
    /// The points of every body of the case and their owners among the body particles now in
    /// `solver`'s state; `poses` are the bodies' CG and attitude at that state.
    pub fn new(
        case: &Case,
        solver: &Solver,
        poses: &[(Vector3<f64>, UnitQuaternion<f64>)],
    ) -> Result<SurfacePressure> {
        let s = &solver.state;
        let dp = solver.dp;
        let mut owner_of = vec![u32::MAX; s.next_id as usize];
        let mut owners = 0u32;
        let mut points = Vec::with_capacity(case.body.len());
        for (k, b) in case.body.iter().enumerate() {
            let (c, q) = poses[k];
            // The body's particles in its frame.
            let mut ids = Vec::new();
            let mut local = Vec::new();
            for i in 0..s.len() {
                if s.body[i] == NO_BODY || s.body[i] as usize != k || !s.role[i].is_solid() {
                    continue;
                }
                ids.push(s.id[i]);
                local.push(q.inverse_transform_vector(&(Vector3::new(s.x[i], s.y[i], s.z[i]) - c)));
            }
            if local.is_empty() {
                bail!(
                    "body {:?} has no particles to carry its surface pressure",
                    b.name
                );
            }
            let hash = Hash::new(&local, dp);
            let (mesh, _) = case.body_mesh(k, None).with_context(|| {
                format!("reading body {:?}'s mesh for its surface pressure", b.name)
            })?;
            let cog = Vector3::from(b.cog);
            let raw = if case.dimension == 3 {
                surface_points(&mesh, cog, 0.5 * dp)
            } else {
                section_points(&mesh, cog, 0.25 * dp)
            };
            let mut mine = Vec::with_capacity(raw.len());
            for (position, area) in raw {
                if case.symmetry_y0 && position.y < 0.0 {
                    continue;
                }
                let j = hash.nearest(&position);
                let id = ids[j] as usize;
                if owner_of[id] == u32::MAX {
                    owner_of[id] = owners;
                    owners += 1;
                }
                mine.push(Point {
                    position,
                    area,
                    owner: owner_of[id],
                });
            }
            points.push(mine);
        }
        Ok(SurfacePressure {
            points,
            owner_of,
            now: vec![None; owners as usize],
            eos: (solver.rho0, solver.b, solver.gamma),
        })
    }

    /// Adds each body's surface pressure load about its CG to `loads` (the pair loop's viscous
    /// part), from the ghost fields of the evaluation `v` follows; `poses` are the bodies' CG
    /// and attitude at that evaluation.
    pub fn add(
        &mut self,
        v: &StepView<'_>,
        poses: impl IntoIterator<Item = (Vector3<f64>, UnitQuaternion<f64>)>,
        loads: &mut [BodyLoad],
    ) {
        self.now.fill(None);
        for &(i, f) in v.ghost_fields {
            let id = v.id[i as usize] as usize;
            if let Some(&o) = self.owner_of.get(id)
                && o != u32::MAX
            {
                self.now[o as usize] = Some(f);
            }
        }
        let (rho0, b, gamma) = self.eos;
        for ((points, (c, q)), load) in self.points.iter().zip(poses).zip(loads.iter_mut()) {
            let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
            for p in points {
                let Some(f) = self.now[p.owner as usize] else {
                    continue;
                };
                if !f.corrected && f.fill < FILL_WET {
                    continue;
                }
                let arm = q.transform_vector(&p.position);
                let x = c + arm;
                let rho = f.rho + (0..3).map(|a| f.grad[a] * (x[a] - f.at[a])).sum::<f64>();
                let pressure = tait(rho as f32, rho0, b, gamma) as f64;
                if pressure <= 0.0 {
                    continue;
                }
                let df = -pressure * q.transform_vector(&p.area);
                force += df;
                moment += arm.cross(&df);
            }
            for a in 0..3 {
                load.force[a] += force[a];
                load.moment[a] += moment[a];
            }
        }
    }
}

/// The outward orientation's sign of a closed mesh: +1 when its signed volume is positive.
fn orientation(mesh: &Mesh) -> f64 {
    let vol: f64 = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| Vector3::from(mesh.vertices[i]));
            a.dot(&b.cross(&c))
        })
        .sum();
    if vol < 0.0 { -1.0 } else { 1.0 }
}

/// 3D: each triangle cut into m^2 similar ones (m = ceil(longest edge / spacing)), their
/// centroids about `cog` and their outward area vectors.
fn surface_points(
    mesh: &Mesh,
    cog: Vector3<f64>,
    spacing: f64,
) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    let sign = orientation(mesh);
    let mut out = Vec::new();
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| Vector3::from(mesh.vertices[i]) - cog);
        let (e1, e2) = (b - a, c - a);
        let area = 0.5 * sign * e1.cross(&e2);
        let longest = e1.norm().max(e2.norm()).max((c - b).norm());
        let m = (longest / spacing).ceil().max(1.0) as usize;
        let share = area / (m * m) as f64;
        let at = |u: f64, w: f64| a + e1 * (u / m as f64) + e2 * (w / m as f64);
        for i in 0..m {
            for j in 0..m - i {
                out.push((at(i as f64 + 1.0 / 3.0, j as f64 + 1.0 / 3.0), share));
                if i + j + 1 < m {
                    out.push((at(i as f64 + 2.0 / 3.0, j as f64 + 2.0 / 3.0), share));
                }
            }
        }
    }
    out
}

/// 2D: the mesh's section at the CG's y (where gencase cuts a 2D body, its CG on y = 0),
/// each segment cut into pieces of at most `spacing`: their midpoints and outward normals times
/// their lengths (per metre of width).
fn section_points(
    mesh: &Mesh,
    cog: Vector3<f64>,
    spacing: f64,
) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    let sign = orientation(mesh);
    let mut out = Vec::new();
    for t in &mesh.triangles {
        // About the CG: a 2D body's CG stands on y = 0 (docs/cases.md), so its section is the
        // body frame's y = 0.
        let v = t.map(|i| Vector3::from(mesh.vertices[i]) - cog);
        let mut cut = Vec::with_capacity(2);
        for e in 0..3 {
            let (p, q) = (v[e], v[(e + 1) % 3]);
            if (p.y >= 0.0) != (q.y >= 0.0) {
                let s = p.y / (p.y - q.y);
                cut.push(p + (q - p) * s);
            }
        }
        if cut.len() != 2 {
            continue;
        }
        let n = sign * (v[1] - v[0]).cross(&(v[2] - v[0]));
        let nxz = Vector3::new(n.x, 0.0, n.z);
        let (p, q) = (cut[0], cut[1]);
        let len = (q - p).norm();
        if nxz.norm() == 0.0 || len == 0.0 {
            continue;
        }
        let normal = nxz / nxz.norm();
        let m = (len / spacing).ceil().max(1.0) as usize;
        for i in 0..m {
            let x = p + (q - p) * ((i as f64 + 0.5) / m as f64);
            out.push((Vector3::new(x.x, 0.0, x.z), normal * (len / m as f64)));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cube_s_points_hold_its_area_and_close_its_surface() {
        let mesh = Mesh::cuboid([-0.1, -0.2, -0.3], [0.1, 0.2, 0.3]);
        let pts = surface_points(&mesh, Vector3::zeros(), 0.05);
        let total: f64 = pts.iter().map(|(_, a)| a.norm()).sum();
        let exact = 2.0 * (0.2 * 0.4 + 0.2 * 0.6 + 0.4 * 0.6);
        assert!((total - exact).abs() < 1e-12, "{total} against {exact}");
        // A closed surface's vector area vanishes, and a uniform pressure's moment with it.
        let sum: Vector3<f64> = pts.iter().map(|(_, a)| *a).sum();
        assert!(sum.norm() < 1e-12, "{sum:?}");
        // Outward: the first moment sum x . n dA is the volume (divergence theorem) times 3.
        let flux: f64 = pts.iter().map(|(x, a)| x.dot(a)).sum();
        assert!((flux - 3.0 * 0.2 * 0.4 * 0.6).abs() < 1e-12, "{flux}");
        // The inside-out mesh gives the same outward points.
        let mut flipped = mesh.clone();
        for t in &mut flipped.triangles {
            t.swap(1, 2);
        }
        let f2: f64 = surface_points(&flipped, Vector3::zeros(), 0.05)
            .iter()
            .map(|(x, a)| x.dot(a))
            .sum();
        assert!((f2 - flux).abs() < 1e-12);
    }

    #[test]
    fn a_box_s_section_is_its_rectangle_in_x_z() {
        // The CG off the mesh's y = 0: the section is at the CG's y.
        let mesh = Mesh::cuboid([-0.15, 0.9, -0.1], [0.15, 1.1, 0.1]);
        let pts = section_points(&mesh, Vector3::new(0.0, 1.0, 0.0), 0.0125);
        let total: f64 = pts.iter().map(|(_, a)| a.norm()).sum();
        assert!((total - 2.0 * (0.3 + 0.2)).abs() < 1e-12, "{total}");
        let sum: Vector3<f64> = pts.iter().map(|(_, a)| *a).sum();
        assert!(sum.norm() < 1e-12);
        // The area of the section, by the divergence theorem in the plane: sum x . n dl = 2 A.
        let flux: f64 = pts.iter().map(|(x, a)| x.dot(a)).sum();
        assert!((flux - 2.0 * 0.3 * 0.2).abs() < 1e-12, "{flux}");
        assert!(pts.iter().all(|(x, a)| x.y == 0.0 && a.y == 0.0));
    }
}
