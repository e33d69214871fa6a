//! One resolution level's fluid as the other level sees it (two levels, effects/refinement.rs):
//! a copy of its fluid particles near the interface, on a cell list of its own, and their
//! density and velocity at any point by the first-order consistent interpolation of mDBC
//! (mdbc.rs): with d = r_j - r, V_j = m_j / rho_j and grad W = -G d,
//!
//! ```text
//! [ sum V W      sum V W d^T   ] [ f    ]   [ sum V W f   ]
//! [ sum V G d    sum V G d d^T ] [ grad ] = [ sum V G d f ]
//! ```
//!
//! for f = rho - rho0 and each velocity component, the Shepard mean where |det| is under
//! `DET_THRESHOLD` (a free surface or a wall cutting the support). The Shepard sum sum V W itself
//! says how much of the support holds water (1 inside, about 1/2 at a flat free surface): the
//! other level's buffer exists only where it is at least `WET`.
//!
//! Sums in f64 over the donor's kernel (its own h): the buffers are a thin shell, a few per cent
//! of the particles, so this is not the pair loop's f32 blocks. No allocation once the vectors
//! have grown to the band's size.

use crate::kernel::Wendland;
use crate::roles::Role;
use crate::state::State;
use crate::y_images::YBoundary;
use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};

/// |det| of the moment matrix under which the Shepard mean is used (mDBC's, English et al.).
pub const DET_THRESHOLD: f64 = 1e-3;
/// The Shepard sum from which a point counts as wet: a new buffer particle is made only there.
pub const WET: f64 = 0.5;
/// The Shepard sum under which a buffer particle is in the air and removed. Under WET: a level's
/// top row lies half its dp under the surface, where the other level's sum is about WET, and
/// must not come and go with its noise.
pub const DRY: f64 = 0.25;

/// The donor's cells per kernel support.
const CELLS_PER_SUPPORT: i64 = 2;

/// The donor's values at a point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    pub rho: f64,
    pub v: [f64; 3],
    /// sum V W over the level's water (fluid, walls, bodies; not its buffer): the wet share of
    /// the support.
    pub shepard: f64,
    /// First-order (true) or Shepard (false).
    pub corrected: bool,
}

pub struct Donor {
    dim3: bool,
    kernel: Wendland,
    rho0: f64,
    /// The cell list: cells of half the support 2h from `lo`, `n` of them per axis (y: 1 in 2D).
    lo: [f64; 3],
    cell: f64,
    n: [usize; 3],
    /// Start of each cell's particles in the sorted arrays (CSR, one more than the cells).
    start: Vec<u32>,
    pos: Vec<[f64; 3]>,
    vel: Vec<[f64; 3]>,
    rho: Vec<f64>,
    vol: Vec<f64>,
    /// 1 for the level's fluid, walls and bodies, 0 for its buffer: what the Shepard sum counts.
    water: Vec<f64>,
    buffer: bool,
    // Scratch for the counting sort.
    cell_of: Vec<u32>,
    order: Vec<u32>,
    /// The level's periodic y or mirror planes (y_images.rs): a point within a support of one
    /// also sums the images of the particles beyond it, as the level's own pair loop does.
    y_boundary: YBoundary,
}

impl Donor {
    /// An empty donor for a level of kernel `kernel` over the box [lo, hi] (the band the other
    /// level's buffer can reach, grown by a support).
    pub fn new(dim3: bool, kernel: Wendland, rho0: f64, lo: [f64; 3], hi: [f64; 3]) -> Donor {
        // Cells of half a support, two a side around a point's: 125 cells of (s/2)^3 hold 58 %
        // of the candidates 27 cells of s^3 do, for the same 4.2 s^3 of support.
        let cell = kernel.support() / CELLS_PER_SUPPORT as f64;
        let n = std::array::from_fn(|k| {
            if k == 1 && !dim3 {
                1
            } else {
                (((hi[k] - lo[k]) / cell).ceil() as usize).max(1)
            }
        });
        Donor {
            dim3,
            kernel,
            rho0,
            lo,
            cell,
            n,
            start: Vec::new(),
            pos: Vec::new(),
            vel: Vec::new(),
            rho: Vec::new(),
            vol: Vec::new(),
            water: Vec::new(),
            buffer: false,
            cell_of: Vec::new(),
            order: Vec::new(),
            y_boundary: YBoundary::None,
        }
    }

    /// Whether the level's own buffer takes part in the interpolation (not by default; both
    /// levels' donors with `[refine] two_sided`, `Levels::two_sided`). The Shepard sum counts
    /// the water alone either way.
    pub fn set_buffer(&mut self, on: bool) {
        self.buffer = on;
    }

    /// The level's y boundary, whose images the sums include (none by default).
    pub fn with_y_boundary(mut self, y_boundary: YBoundary) -> Donor {
        self.y_boundary = if self.dim3 {
            y_boundary
        } else {
            YBoundary::None
        };
        self
    }

    fn cell_index(&self, p: [f64; 3]) -> Option<usize> {
        let mut idx = [0usize; 3];
        for k in 0..3 {
            if k == 1 && !self.dim3 {
                continue;
            }
            let c = ((p[k] - self.lo[k]) / self.cell).floor();
            if c < 0.0 || c >= self.n[k] as f64 {
                return None;
            }
            idx[k] = c as usize;
        }
        Some((idx[2] * self.n[1] + idx[1]) * self.n[0] + idx[0])
    }

    /// Copies the fluid and boundary particles of `state` that fall in the donor's box (and its
    /// level buffer, `set_buffer`), sorted by cell. The walls and bodies take part with their
    /// density (mDBC's or DBC's, the fluid's own extrapolated onto them) and their velocity:
    /// without them a point near a wall has a cut support, and the Shepard mean there, biased to
    /// the water above, gave a still tank's buffer by its bottom corner a pressure low enough to
    /// pull the other level's water in at 0.5 m/s (tests/levels.rs). The level's buffer takes
    /// part where asked (`[refine] two_sided`: levels.rs, `Levels::two_sided`, says what it
    /// does), with the values the other level gave it at the step's start; the Shepard sum
    /// (`shepard`, `Sample::shepard`: the wet share, which makes and removes the other level's
    /// buffer) counts the level's water alone even then: counted with the buffer, a dam break's
    /// front kept the other level's buffer ahead of the water, on values that went back and
    /// forth between the two buffers, and reached the coarse level 3 % late.
    pub fn refill(&mut self, state: &State) {
        let cells = self.n[0] * self.n[1] * self.n[2];
        self.cell_of.clear();
        self.order.clear();
        for i in 0..state.len() {
            let take = match state.role[i] {
                Role::Fluid | Role::Wall | Role::Body => true,
                Role::LevelBuffer => self.buffer,
                _ => false,
            };
            if !take {
                continue;
            }
            if let Some(c) = self.cell_index([state.x[i], state.y[i], state.z[i]]) {
                self.order.push(i as u32);
                self.cell_of.push(c as u32);
            }
        }
        self.start.clear();
        self.start.resize(cells + 1, 0);
        for &c in &self.cell_of {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..cells {
            self.start[c + 1] += self.start[c];
        }
        let m = self.order.len();
        self.pos.resize(m, [0.0; 3]);
        self.vel.resize(m, [0.0; 3]);
        self.rho.resize(m, 0.0);
        self.vol.resize(m, 0.0);
        self.water.resize(m, 0.0);
        // Place each particle at its cell's next free slot (start[] advanced, then restored).
        for (&i, &c) in self.order.iter().zip(&self.cell_of) {
            let i = i as usize;
            let slot = self.start[c as usize] as usize;
            self.start[c as usize] += 1;
            self.pos[slot] = [state.x[i], state.y[i], state.z[i]];
            self.vel[slot] = [state.vx[i] as f64, state.vy[i] as f64, state.vz[i] as f64];
            self.rho[slot] = state.rho[i];
            self.vol[slot] = state.mass[i] as f64 / state.rho[i];
            self.water[slot] = if state.role[i] == Role::LevelBuffer {
                0.0
            } else {
                1.0
            };
        }
        for c in (1..=cells).rev() {
            self.start[c] = self.start[c - 1];
        }
        self.start[0] = 0;
    }

    /// Particles copied at the last refill.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// The cells around `p`'s: a range per axis, clipped to the grid.
    fn around(&self, p: [f64; 3]) -> [std::ops::RangeInclusive<i64>; 3] {
        std::array::from_fn(|k| {
            if k == 1 && !self.dim3 {
                0..=0
            } else {
                let c = ((p[k] - self.lo[k]) / self.cell).floor() as i64;
                let w = CELLS_PER_SUPPORT;
                (c - w).max(0)..=(c + w).min(self.n[k] as i64 - 1)
            }
        })
    }

    /// The Shepard sum sum V W at `p` over the level's water (not its buffer) alone (the wet share
    /// of its support), without the interpolation `at` solves for: what the exchange needs to
    /// know a buffer particle is dry.
    pub fn shepard(&self, p: [f64; 3]) -> f64 {
        let mut sum = 0.0;
        self.near(p, |j, _, r, _| {
            sum += self.water[j] * self.vol[j] * self.kernel.w(r)
        });
        sum
    }

    /// Visits each copied particle j within the support of `p`, in the cells' order, with
    /// d = r_j - p (y 0 in 2D), its length and the sign its y velocity is seen with (1); then
    /// each image within the support (y_images.rs): through a mirror at y = a, particle j seen
    /// at y' = 2a - y_j is near p where j is near p* = (x, 2a - y, z), with d's y and the
    /// velocity's y reversed; through the period L, j at y_j -+ L where j is near y +- L.
    fn near(&self, p: [f64; 3], mut visit: impl FnMut(usize, [f64; 3], f64, f64)) {
        let s = self.kernel.support();
        self.walk(p, 1.0, &mut visit);
        match self.y_boundary {
            YBoundary::None => {}
            YBoundary::Mirror { lo, hi } => {
                for a in [lo, hi] {
                    if (p[1] - a).abs() < s {
                        self.walk([p[0], 2.0 * a - p[1], p[2]], -1.0, &mut visit);
                    }
                }
            }
            YBoundary::Periodic { y0, y1 } => {
                let l = y1 - y0;
                if p[1] - y0 < s {
                    self.walk([p[0], p[1] + l, p[2]], 1.0, &mut visit);
                }
                if y1 - p[1] < s {
                    self.walk([p[0], p[1] - l, p[2]], 1.0, &mut visit);
                }
            }
        }
    }

    /// `near`'s walk around one point, each d's y times `ysign`.
    fn walk(&self, p: [f64; 3], ysign: f64, visit: &mut impl FnMut(usize, [f64; 3], f64, f64)) {
        let s2 = self.kernel.support().powi(2);
        let [sx, sy, sz] = self.around(p);
        for cz in sz {
            for cy in sy.clone() {
                for cx in sx.clone() {
                    let cell = ((cz as usize * self.n[1]) + cy as usize) * self.n[0] + cx as usize;
                    let (a, b) = (self.start[cell] as usize, self.start[cell + 1] as usize);
                    for j in a..b {
                        let d = [
                            self.pos[j][0] - p[0],
                            if self.dim3 {
                                ysign * (self.pos[j][1] - p[1])
                            } else {
                                0.0
                            },
                            self.pos[j][2] - p[2],
                        ];
                        let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                        if r2 < s2 {
                            visit(j, d, r2.sqrt(), ysign);
                        }
                    }
                }
            }
        }
    }

    /// The donor's density and velocity at `p`; a point with no donor particle within its
    /// support gets rho0, zero velocity and a Shepard sum of 0.
    pub fn at(&self, p: [f64; 3]) -> Sample {
        // Sums: [W, W d (3), G d (3), G d d^T (6: xx xy xz yy yz zz)] and per field f (rho - rho0,
        // vx, vy, vz): W f, G d f (3).
        let mut m = [0.0f64; 13];
        let mut f = [[0.0f64; 4]; 4];
        let mut water = 0.0;
        self.near(p, |j, d, r, sy| {
            let vw = self.vol[j] * self.kernel.w(r);
            water += self.water[j] * vw;
            // grad W = F r_ab with r_ab = r - r_j = -d: grad W = -F d, so G = -F.
            let vg = -self.vol[j] * self.kernel.f(r);
            m[0] += vw;
            for k in 0..3 {
                m[1 + k] += vw * d[k];
                m[4 + k] += vg * d[k];
            }
            m[7] += vg * d[0] * d[0];
            m[8] += vg * d[0] * d[1];
            m[9] += vg * d[0] * d[2];
            m[10] += vg * d[1] * d[1];
            m[11] += vg * d[1] * d[2];
            m[12] += vg * d[2] * d[2];
            let vals = [
                self.rho[j] - self.rho0,
                self.vel[j][0],
                sy * self.vel[j][1],
                self.vel[j][2],
            ];
            for (q, &v) in vals.iter().enumerate() {
                f[q][0] += vw * v;
                for k in 0..3 {
                    f[q][1 + k] += vg * d[k] * v;
                }
            }
        });
        // The interpolation weighs the buffer in; the wet share is the water's alone.
        let (all, shepard) = (m[0], water);
        if all <= 0.0 {
            return Sample {
                rho: self.rho0,
                v: [0.0; 3],
                shepard: 0.0,
                corrected: false,
            };
        }
        let mean = |q: usize| f[q][0] / all;
        // Each field's value at p from one factorisation (None where any solve fails).
        let each = |solve: &dyn Fn(usize) -> Option<f64>| -> Option<[f64; 4]> {
            let mut out = [0.0; 4];
            for (q, o) in out.iter_mut().enumerate() {
                *o = solve(q)?;
            }
            Some(out)
        };
        let solved: Option<[f64; 4]> = if self.dim3 {
            let a = Matrix4::new(
                m[0], m[1], m[2], m[3], m[4], m[7], m[8], m[9], m[5], m[8], m[10], m[11], m[6],
                m[9], m[11], m[12],
            );
            let lu = (a.determinant().abs() >= DET_THRESHOLD).then(|| a.lu());
            lu.and_then(|lu| {
                each(&|q| Some(lu.solve(&Vector4::new(f[q][0], f[q][1], f[q][2], f[q][3]))?[0]))
            })
        } else {
            // x and z only: the y rows and columns are empty.
            let a = Matrix3::new(m[0], m[1], m[3], m[4], m[7], m[9], m[6], m[9], m[12]);
            let lu = (a.determinant().abs() >= DET_THRESHOLD).then(|| a.lu());
            lu.and_then(|lu| {
                each(&|q| Some(lu.solve(&Vector3::new(f[q][0], f[q][1], f[q][3]))?[0]))
            })
        };
        let (vals, corrected) = match solved {
            Some(v) => (v, true),
            None => ([mean(0), mean(1), mean(2), mean(3)], false),
        };
        Sample {
            rho: self.rho0 + vals[0],
            v: [vals[1], if self.dim3 { vals[2] } else { 0.0 }, vals[3]],
            shepard,
            corrected,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flume_schema::particles::{NO_BODY, ParticleKind, ParticleSet};

    /// A lattice of dp over [0, 1]^2 (2D) or [0, 0.4]^3 with rho = 1000 + 3 x - 2 z (+ y) and
    /// v = (1 + z, 2 - x, 0.5 y): the interpolation at an inner point is exact, and at a point
    /// above the lattice's top the support is cut and the Shepard sum falls to about a half.
    fn lattice(dim3: bool, dp: f64) -> (State, Donor) {
        let n = if dim3 {
            (0.4 / dp) as usize
        } else {
            (1.0 / dp) as usize
        };
        let mut set = ParticleSet {
            dimension: if dim3 { 3 } else { 2 },
            dp,
            ..Default::default()
        };
        for i in 0..n {
            for j in 0..if dim3 { n } else { 1 } {
                for k in 0..n {
                    let p = [
                        (i as f64 + 0.5) * dp,
                        if dim3 { (j as f64 + 0.5) * dp } else { 0.0 },
                        (k as f64 + 0.5) * dp,
                    ];
                    let rho = 1000.0 + 3.0 * p[0] - 2.0 * p[2] + p[1];
                    let v = [1.0 + p[2], 2.0 - p[0], 0.5 * p[1]];
                    let m = rho * dp.powi(if dim3 { 3 } else { 2 });
                    set.push(p, v, rho, m, ParticleKind::Fluid, NO_BODY, [0.0; 3], p);
                }
            }
        }
        let s = State::from_particles(&set);
        let h = if dim3 {
            1.5 * 3f64.sqrt()
        } else {
            1.2 * 2f64.sqrt()
        } * dp;
        let k = Wendland::new(h, if dim3 { 3 } else { 2 });
        let mut d = Donor::new(dim3, k, 1000.0, [-0.1; 3], [1.1; 3]);
        d.refill(&s);
        (s, d)
    }

    #[test]
    fn a_linear_field_is_interpolated_exactly_inside_and_the_surface_is_half_wet() {
        for dim3 in [false, true] {
            let dp = if dim3 { 0.04 } else { 0.02 };
            let (s, d) = lattice(dim3, dp);
            assert_eq!(d.len(), s.len());
            let top = if dim3 { 0.4 } else { 1.0 };
            let p = [0.21, if dim3 { 0.19 } else { 0.0 }, 0.17];
            let at = d.at(p);
            assert!(at.corrected);
            let rho = 1000.0 + 3.0 * p[0] - 2.0 * p[2] + p[1];
            assert!(
                (at.rho - rho).abs() < 1e-9 * rho,
                "{} against {rho}",
                at.rho
            );
            let v = [1.0 + p[2], 2.0 - p[0], 0.5 * p[1]];
            for c in [0, 2].into_iter().chain(dim3.then_some(1)) {
                // The velocities are f32.
                assert!((at.v[c] - v[c]).abs() < 1e-5, "{:?} against {v:?}", at.v);
            }
            assert!((at.shepard - 1.0).abs() < 0.02, "{}", at.shepard);
            let surface = d.at([0.2, p[1], top]);
            assert!((surface.shepard - 0.5).abs() < 0.1, "{}", surface.shepard);
            assert_eq!(d.at([0.2, p[1], top + 1.0]).shepard, 0.0);
            // The Shepard sum alone is the interpolation's, bit for bit.
            for q in [p, [0.2, p[1], top], [0.2, p[1], top + 1.0]] {
                assert_eq!(d.shepard(q).to_bits(), d.at(q).shepard.to_bits());
            }
        }
    }

    /// Beside a mirror plane (the near field's symmetry plane) the support is whole again with
    /// the images: the Shepard sum is 1 where without them it is about 0.6, and a field even in
    /// y (vx = 1 + z) is still interpolated exactly.
    #[test]
    fn a_mirror_plane_completes_the_support_beside_it() {
        let (_, bare) = lattice(true, 0.04);
        let (_, d) = lattice(true, 0.04);
        let d = d.with_y_boundary(YBoundary::Mirror {
            lo: 0.0,
            hi: f64::INFINITY,
        });
        let p = [0.21, 0.01, 0.17];
        let (a, b) = (bare.at(p), d.at(p));
        assert!(a.shepard < 0.8, "{}", a.shepard);
        assert!((b.shepard - 1.0).abs() < 0.02, "{}", b.shepard);
        assert!(
            b.corrected && (b.v[0] - (1.0 + p[2])).abs() < 1e-5,
            "{:?}",
            b.v
        );
        // Far from the plane the images add nothing.
        let q = [0.21, 0.2, 0.17];
        assert_eq!(bare.at(q), d.at(q));
    }

    /// The level's buffer (x >= 0.5 here, its particles at 3 m/s where the fluid's are at 1 m/s)
    /// takes part in the interpolation only with `set_buffer`, and never in the wet share: at
    /// the interface the velocity is the fluid's alone without it and halfway with it, the
    /// Shepard sum the same to the bit (about 1/2, the fluid's half of the support).
    #[test]
    fn the_buffer_takes_part_in_the_values_on_request_and_never_in_the_wet_share() {
        let (mut s, _) = lattice(false, 0.02);
        for i in 0..s.len() {
            let buffer = s.x[i] >= 0.5;
            s.role[i] = if buffer {
                Role::LevelBuffer
            } else {
                Role::Fluid
            };
            s.vx[i] = if buffer { 3.0 } else { 1.0 };
            s.vz[i] = 0.0;
            s.rho[i] = 1000.0;
        }
        let h = 1.2 * 2f64.sqrt() * 0.02;
        let k = Wendland::new(h, 2);
        let mut one = Donor::new(false, k, 1000.0, [-0.1; 3], [1.1; 3]);
        one.refill(&s);
        let mut two = Donor::new(false, k, 1000.0, [-0.1; 3], [1.1; 3]);
        two.set_buffer(true);
        two.refill(&s);
        assert_eq!(two.len(), s.len());
        assert!(one.len() < s.len());
        let p = [0.5, 0.0, 0.5];
        let (a, b) = (one.at(p), two.at(p));
        assert!((a.v[0] - 1.0).abs() < 1e-9, "{:?}", a.v);
        assert!((b.v[0] - 2.0).abs() < 0.05, "{:?}", b.v);
        assert_eq!(a.shepard.to_bits(), b.shepard.to_bits());
        assert_eq!(one.shepard(p).to_bits(), two.shepard(p).to_bits());
        assert!((a.shepard - 0.5).abs() < 0.1, "{}", a.shepard);
        // Deep in the buffer: no water, but values from the buffer.
        let q = [0.8, 0.0, 0.5];
        assert_eq!(two.at(q).shepard, 0.0);
        assert!((two.at(q).v[0] - 3.0).abs() < 1e-9);
    }
}
