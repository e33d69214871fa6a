//! mDBC, the modified dynamic boundary condition (English et al. 2022, the paper's ref. 54), for
//! walls and bodies. DBC lets a boundary particle's density grow from the fluid that presses on
//! it, which leaves a gap of about h between the fluid and the wall and makes the wall's
//! pressure (and a body's buoyancy) a few per cent off. mDBC instead gives each boundary particle
//! the fluid's state mirrored across the boundary surface:
//!
//! - its ghost node r_g = 2 s - r, with s its nearest point of the boundary surface (gencase
//!   writes it; a body's turns with the body, effects/rigid_body.rs);
//! - the fluid's density at r_g by a first-order consistent interpolation: with
//!   d = r_j - r_g, V_j = m_j / rho_j, and the test functions W_j and G_j d_j (G = -F >= 0, so
//!   that grad W = -G d), the Taylor expansion f_j = f_g + grad f . d summed against them gives
//!
//!   ```text
//!   [ sum V W      sum V W d^T    ] [ f_g    ]   [ sum V W f     ]
//!   [ sum V G d    sum V G d d^T  ] [ grad f ] = [ sum V G d f   ]
//!   ```
//!
//!   whose matrix A is the identity for a full support (sum V G d d^T = I, the kernel's exact
//!   gradient of r, kernel.rs). Where the support is cut (a free surface, a corner) A loses rank:
//!   below |det A| = DET_THRESHOLD the ghost takes the Shepard mean f_g = sum V W f / sum V W
//!   (and no gradient); with no fluid at all, rho0 and the wall's own velocity;
//! - the fluid's velocity at r_g by the Shepard mean v_g = sum V W v / sum V W (zeroth order, as
//!   DualSPHysics's mDBC: it enters only the viscous term, and its first-order sums would be a
//!   third of the pass);
//! - the density extrapolated back to the particle, rho = rho_g + (r - r_g) . grad rho, clamped
//!   at rho0 from below as DBC is (a boundary particle under rho0 would pull the fluid onto the
//!   wall at a free surface);
//! - the velocity seen by the viscous term of the fluid's momentum: no-slip, the ghost velocity
//!   mirrored about the wall's own, v = 2 v_w - v_g (zero relative velocity at the surface,
//!   half-way between particle and ghost); free-slip, the tangential part of v_g kept and the
//!   normal part mirrored, v = v_g + 2 ((v_w - v_g) . n) n. The wall's own velocity v_w is the
//!   particle's (zero for walls, the rigid motion for a body): the state keeps it and continuity
//!   uses it; the pair loop gets the mirrored one as an offset from it (`Work::ox`) for the
//!   viscous term only (docs/solver.md, "mDBC": with the mirror in continuity a 3D tank leaked
//!   through its corners).
//!
//! Density is interpolated as rho - rho0, so the f32 sums resolve a hydrostatic gradient of a few
//! kg/m^3 on 1000. Computed before each force evaluation on the working copy (so it is part of
//! the step, not an effect at its boundaries); mDBC walls then compute nothing in the pair loop,
//! and mDBC particles are not integrated in density (their density is this, every evaluation).
//! Boundary particles go in blocks of LANES consecutive ones of one row and class, as in the pair
//! loop, with their ghosts' bounding box searched for fluid-phase candidates.
//!
//! The open boundaries' buffer particles (effects/open_boundary.rs, Tafuni et al. 2018) take
//! their density the same way: the ghost node mirrored across the buffer's inner plane
//! (x_g = 2 x_plane - x), the interpolation over the fluid particles only (a buffer's own
//! particles hold last evaluation's values), the extrapolation back and the clamp at rho0 as for
//! a wall. Their velocity is the effect's (imposed), so they get no viscous offset.

use crate::forces::{self, LANES, Scheme, Work};
use crate::grid::Grid;
use crate::roles::Role;
use crate::solver::tait;
use crate::state::State;
use crate::y_images::Image;
use flume_schema::Case;
use flume_schema::case::{BoundaryMethod, Side, Slip};
use nalgebra::{Matrix3, Matrix4};
use rayon::prelude::*;

/// |det A| under which the first-order system is ill-conditioned and the ghost takes the Shepard
/// mean. A is the identity for a full support; in a uniform lattice cut by a plane through the
/// ghost node det A is about 0.1 (2D), it vanishes as the plane nears the edge of the support.
/// English et al. (2022) use 1e-3 on the same scaled system, as does this solver.
pub const DET_THRESHOLD: f64 = 1e-3;

/// Per-lane sums: 13 moments of A (1 + 3 + 3 + 6), the density's 4 right-hand sides and the
/// velocity's Shepard sums (3).
const NA: usize = 13;
/// sum V W (rho - rho0), then sum V G d (rho - rho0) (3).
const RHO: usize = NA;
/// sum V W v (3).
const VEL: usize = NA + 4;
const NS: usize = VEL + 3;
// The layout of the moments: [sum V W, sum V W d (3), sum V G d (3), sum V G d d (xx, xy, xz,
// yy, yz, zz)].
const W_D: usize = 1;
const G_D: usize = 4;
const G_DD: usize = 7;
/// Index into the G d d block of the pair (a, b).
const fn dd(a: usize, b: usize) -> usize {
    let (a, b) = if a <= b { (a, b) } else { (b, a) };
    G_DD + match (a, b) {
        (0, 0) => 0,
        (0, 1) => 1,
        (0, 2) => 2,
        (1, 1) => 3,
        (1, 2) => 4,
        _ => 5,
    }
}

/// How a boundary particle's ghost node was evaluated at the last force evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum GhostKind {
    /// Not an mDBC particle (or a lane past the block).
    #[default]
    None,
    /// The first-order consistent interpolation.
    Corrected,
    /// The Shepard mean (|det A| under DET_THRESHOLD).
    Shepard,
    /// No fluid within the ghost's support: rho0 and the wall's velocity.
    Dry,
}

#[derive(Debug, Clone, Copy, Default)]
struct Ghost {
    kind: GhostKind,
    rho: f64,
    v: [f32; 3],
    /// The density at the ghost node and its gradient (zero on the Shepard and dry paths).
    field: GhostField,
}

/// The fluid's density field about a body particle's ghost node, as mDBC found it: the node
/// r_g (absolute), the density there and its gradient, so that rho(x) = rho + grad . (x - r_g)
/// near the node (the surface pressure of effects/surface_pressure.rs). The gradient is zero
/// where the ghost took the Shepard mean or found no fluid (then rho is rho0).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GhostField {
    pub at: [f64; 3],
    pub rho: f64,
    pub grad: [f64; 3],
    /// Whether the first-order interpolation was taken (not the Shepard mean, not dry).
    pub corrected: bool,
    /// The fluid's kernel sum at the node, sum V W: about 1 inside the fluid, 1/2 on a flat
    /// free surface or a wall, falling to 0 as the node leaves the water.
    pub fill: f64,
}

#[derive(Debug, Clone, Copy)]
struct Block {
    begin: u32,
    len: u32,
}

/// How many boundary particles took each path at the last evaluation (for the run log).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct GhostCounts {
    pub corrected: usize,
    pub shepard: usize,
    pub dry: usize,
}

/// Which boundary particles use mDBC and with which slip, and the working buffers.
pub struct Mdbc {
    walls: bool,
    /// Free-slip per wall side: [axis][min side, max side].
    wall_free: [[bool; 2]; 3],
    /// Per body: None for DBC, else its slip.
    bodies: Vec<Option<Slip>>,
    /// A quarter of the spacing: a wall particle lies beyond its surface point by at least dp / 2
    /// along each axis whose side it belongs to (its first layer by exactly dp / 2, which a test
    /// against dp / 2 itself decided by rounding: the first layer of a free-slip wall was taken
    /// as no-slip until 2026-12-16), and by nothing along the others.
    side_tol: f64,
    rho0: f64,
    blocks: Vec<Block>,
    ghosts: Vec<[Ghost; LANES]>,
    /// Per mDBC particle (state index): its interaction velocity minus its own, from the last
    /// `apply`, which `reuse` adds to the particle's velocity at the corrector's evaluation.
    offsets: Vec<(u32, [f32; 3])>,
    /// The inner planes x = const of the inlet and the outlet buffer, where the case has them.
    planes: [Option<f64>; 2],
    /// Whether the bodies' pressure load is their surface's (they then keep their ghosts'
    /// fields).
    surface_loads: bool,
    /// Per body particle (state index), its ghost's field at the last fresh evaluation (with
    /// `surface_loads`; empty otherwise).
    fields: Vec<(u32, GhostField)>,
    pub counts: GhostCounts,
}

impl Mdbc {
    /// The case's mDBC boundaries and open-boundary buffers, or None where every boundary is DBC
    /// and there is no buffer (nothing to run).
    pub fn new(case: &Case, dp: f64) -> Option<Mdbc> {
        let planes = crate::effects::open_boundary::planes(case, dp);
        if !case.uses_mdbc() && planes.iter().all(Option::is_none) {
            return None;
        }
        let walls = case
            .walls
            .as_ref()
            .is_some_and(|w| w.method == BoundaryMethod::Mdbc);
        let mut wall_free = [[false; 2]; 3];
        if let Some(w) = &case.walls {
            for s in &w.free_slip {
                let (axis, side) = match s {
                    Side::XMin => (0, 0),
                    Side::XMax => (0, 1),
                    Side::YMin => (1, 0),
                    Side::YMax => (1, 1),
                    Side::Bottom => (2, 0),
                    Side::Top => (2, 1),
                };
                wall_free[axis][side] = true;
            }
        }
        let bodies = (0..case.body.len())
            .map(|i| (case.body_boundary(i) == BoundaryMethod::Mdbc).then_some(case.body[i].slip))
            .collect();
        Some(Mdbc {
            walls,
            wall_free,
            bodies,
            side_tol: 0.25 * dp,
            rho0: case.fluid.rho0,
            blocks: Vec::new(),
            ghosts: Vec::new(),
            offsets: Vec::new(),
            planes,
            surface_loads: case.surface_loads(),
            fields: Vec::new(),
            counts: GhostCounts::default(),
        })
    }

    /// Whether a particle of this role and body takes its density from mDBC (and is then not
    /// integrated in density).
    #[inline]
    pub fn covers(&self, role: Role, body: u16) -> bool {
        match role {
            Role::Wall => self.walls,
            Role::Body => self.bodies.get(body as usize).is_some_and(|b| b.is_some()),
            _ => false,
        }
    }

    /// The inner plane of a buffer role's buffer (None for another role or a buffer the case
    /// lacks).
    #[inline]
    fn plane(&self, role: Role) -> Option<f64> {
        match role {
            Role::InletBuffer => self.planes[0],
            Role::OutletBuffer => self.planes[1],
            _ => None,
        }
    }

    /// Whether a particle of this role takes a ghost node (mDBC particles and buffers).
    #[inline]
    fn mirrored(&self, role: Role, body: u16) -> bool {
        self.plane(role).is_some() || self.covers(role, body)
    }

    /// Whether some particle's velocity is mirrored for the viscous term (mDBC walls or bodies;
    /// buffers impose theirs): without one, the pair loop needs no offsets.
    pub fn mirrors_velocity(&self) -> bool {
        self.walls || self.bodies.iter().any(Option::is_some)
    }

    /// Particle i's ghost node (absolute coordinates): across its surface point for a wall or a
    /// body, across its buffer's inner plane for a buffer particle.
    #[inline]
    fn ghost_of(&self, s: &State, i: usize) -> [f64; 3] {
        let r = [s.x[i], s.y[i], s.z[i]];
        match self.plane(s.role[i]) {
            Some(xp) => [2.0 * xp - r[0], r[1], r[2]],
            None => std::array::from_fn(|a| 2.0 * s.surface[i][a] - r[a]),
        }
    }

    /// Whether the walls use mDBC (their blocks then compute nothing in the pair loop).
    pub fn walls(&self) -> bool {
        self.walls
    }

    /// The slip of particle i (an mDBC particle). A wall particle belongs to the sides it lies
    /// beyond (a corner to two or three); it is free-slip only if every one of them is.
    fn slip(&self, s: &State, i: usize, dim3: bool) -> Slip {
        if s.role[i] == Role::Body {
            return self.bodies[s.body[i] as usize].unwrap_or_default();
        }
        let (p, q) = ([s.x[i], s.y[i], s.z[i]], s.surface[i]);
        let mut any = false;
        for k in 0..3 {
            if k == 1 && !dim3 {
                continue;
            }
            let side = if p[k] < q[k] - self.side_tol {
                0
            } else if p[k] > q[k] + self.side_tol {
                1
            } else {
                continue;
            };
            if !self.wall_free[k][side] {
                return Slip::NoSlip;
            }
            any = true;
        }
        if any { Slip::FreeSlip } else { Slip::NoSlip }
    }

    /// Sets the density and the interaction velocity of every mDBC particle from its ghost node,
    /// in the working copy (density, pressure, 1/rho, and the velocity's offset for the viscous
    /// term, `Work::ox`) and in the state (density).
    /// Run after the gather (work holds the fluid's state in cell order, p and 1/rho included),
    /// before the pair loop.
    pub fn apply(
        &mut self,
        work: &mut Work,
        grid: &Grid,
        state: &mut State,
        sc: &Scheme,
        dim3: bool,
        eos: (f32, f32, f32),
    ) {
        self.cut_blocks(grid, work);
        self.ghosts
            .resize(self.blocks.len(), [Ghost::default(); LANES]);
        {
            let mut ghosts = std::mem::take(&mut self.ghosts);
            let (w, s, me) = (&*work, &*state, &*self);
            ghosts
                .par_iter_mut()
                .zip(me.blocks.par_iter())
                .with_min_len(4)
                .for_each(|(out, b)| {
                    *out = if dim3 {
                        me.block::<true>(b, w, grid, s, sc)
                    } else {
                        me.block::<false>(b, w, grid, s, sc)
                    }
                });
            self.ghosts = ghosts;
        }
        let (rho0, b, gamma) = eos;
        let mut counts = GhostCounts::default();
        self.offsets.clear();
        self.fields.clear();
        for (blk, g) in self.blocks.iter().zip(&self.ghosts) {
            for (l, ghost) in g.iter().enumerate().take(blk.len as usize) {
                match ghost.kind {
                    GhostKind::None => continue,
                    GhostKind::Corrected => counts.corrected += 1,
                    GhostKind::Shepard => counts.shepard += 1,
                    GhostKind::Dry => counts.dry += 1,
                }
                let k = blk.begin as usize + l;
                let i = grid.order[k];
                let rho = ghost.rho as f32;
                work.rho[k] = rho;
                work.p[k] = tait(rho, rho0, b, gamma);
                work.inv_rho[k] = 1.0 / rho;
                state.rho[i as usize] = ghost.rho;
                if work.role[k].fluid_phase() {
                    // A buffer particle: its velocity is imposed, no offset.
                    continue;
                }
                if self.surface_loads && work.role[k] == Role::Body {
                    self.fields.push((i, ghost.field));
                }
                let own = [work.vx[k], work.vy[k], work.vz[k]];
                self.offsets
                    .push((i, std::array::from_fn(|a| ghost.v[a] - own[a])));
                work.ox[k] = ghost.v[0] - own[0];
                work.oy[k] = ghost.v[1] - own[1];
                work.oz[k] = ghost.v[2] - own[2];
            }
        }
        self.counts = counts;
    }

    /// The body particles' ghost fields (state index, field) at the last fresh evaluation, where
    /// the bodies' pressure load is their surface's; empty otherwise. The corrector's
    /// evaluation reuses them with the density (`reuse`).
    pub fn fields(&self) -> &[(u32, GhostField)] {
        &self.fields
    }

    /// The corrector's evaluation reuses the predictor's ghost values (as DualSPHysics does by
    /// default): the density is already in the state (and so in the working copy), and the
    /// viscous offsets (`Work::ox`) are those `apply` found. Half a time step moves the fluid by
    /// under CFL h / 20, so the ghost values change by O(dt) and the pass, as costly as the
    /// wall's part of the pair loop, runs once a step, not twice.
    pub fn reuse(&self, work: &mut Work, grid: &Grid) {
        for &(i, off) in &self.offsets {
            let k = grid.rank[i as usize] as usize;
            work.ox[k] = off[0];
            work.oy[k] = off[1];
            work.oz[k] = off[2];
        }
    }

    /// Blocks of up to LANES consecutive sorted particles of one row and one class that has an
    /// mDBC particle or a buffer with a plane.
    fn cut_blocks(&mut self, g: &Grid, w: &Work) {
        self.blocks.clear();
        let classes = g.classes;
        let last = g.n[0] - 1;
        for row in 0..g.rows() {
            for c in 0..classes.count {
                let role = classes.role[c];
                let wanted = match role {
                    // A level buffer's density is the other level's (levels.rs).
                    Role::Fluid | Role::LevelBuffer => false,
                    Role::InletBuffer | Role::OutletBuffer => self.plane(role).is_some(),
                    Role::Wall => self.walls,
                    Role::Body => self.bodies.iter().any(|b| b.is_some()),
                };
                if !wanted {
                    continue;
                }
                let (lo, hi) = g.span(row, c, 0, last);
                debug_assert!(w.role[lo..hi].iter().all(|&r| r == role));
                self.blocks
                    .extend(forces::cut(lo, hi).map(|(begin, len)| Block { begin, len }));
            }
        }
    }

    /// The ghost nodes of one block.
    fn block<const D3: bool>(
        &self,
        b: &Block,
        w: &Work,
        g: &Grid,
        s: &State,
        sc: &Scheme,
    ) -> [Ghost; LANES] {
        let begin = b.begin as usize;
        let mut active = [false; LANES];
        let mut gx = [[0.0f32; LANES]; 3];
        let mut first = None;
        for l in 0..b.len as usize {
            let k = begin + l;
            let i = g.order[k] as usize;
            if !self.mirrored(s.role[i], s.body[i]) {
                continue;
            }
            active[l] = true;
            let ghost = self.ghost_of(s, i);
            for (a, col) in gx.iter_mut().enumerate() {
                col[l] = (ghost[a] - g.lo[a]) as f32;
            }
            first.get_or_insert(l);
        }
        let Some(f) = first else {
            return [Ghost::default(); LANES];
        };
        // Idle lanes sit on an active one's ghost, so they do not widen the box.
        for l in 0..LANES {
            if !active[l] {
                for col in gx.iter_mut() {
                    col[l] = col[f];
                }
            }
        }
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for (a, col) in gx.iter().enumerate() {
            for &v in col {
                lo[a] = lo[a].min(v);
                hi[a] = hi[a].max(v);
            }
        }
        let mut acc = [[0.0f32; LANES]; NS];
        let rho0 = self.rho0 as f32;
        // A buffer's ghosts see the fluid only (class 0 where there is fluid); a wall's or a
        // body's, the whole fluid phase (the buffers stand for the water beyond the domain).
        let buffer = w.role[begin].fluid_phase();
        let searched = if buffer {
            usize::from(g.classes.role[0] == Role::Fluid)
        } else {
            g.classes.fluid_phase
        };
        forces::candidate_ranges::<D3>(g, sc.support2, lo, hi, searched, |a, e, img| {
            sums::<D3>(sc, w, a..e, img, &gx, rho0, &mut acc)
        });
        std::array::from_fn(|l| {
            if !active[l] {
                return Ghost::default();
            }
            let k = begin + l;
            let i = g.order[k] as usize;
            let sums: [f32; NS] = std::array::from_fn(|m| acc[m][l]);
            let own_v = [w.vx[k], w.vy[k], w.vz[k]];
            let r = [s.x[i], s.y[i], s.z[i]];
            let ghost = self.ghost_of(s, i);
            let back: [f64; 3] = std::array::from_fn(|a| r[a] - ghost[a]);
            let (kind, drho, grad, vg) = solve::<D3>(&sums);
            if kind == GhostKind::Dry {
                return Ghost {
                    kind,
                    rho: self.rho0,
                    v: own_v,
                    field: GhostField {
                        at: ghost,
                        rho: self.rho0,
                        grad: [0.0; 3],
                        corrected: false,
                        fill: 0.0,
                    },
                };
            }
            let ext: f64 = (0..3).map(|a| back[a] * grad[a]).sum();
            let rho = (self.rho0 + drho + ext).max(self.rho0);
            // A buffer keeps its imposed velocity.
            let v = if buffer {
                own_v
            } else {
                let n = s.normal[i];
                let v = match self.slip(s, i, D3) {
                    Slip::NoSlip => std::array::from_fn(|a| 2.0 * own_v[a] - vg[a]),
                    Slip::FreeSlip => {
                        let un: f32 = (0..3).map(|a| (own_v[a] - vg[a]) * n[a]).sum();
                        std::array::from_fn(|a| vg[a] + 2.0 * un * n[a])
                    }
                };
                if D3 { v } else { [v[0], 0.0, v[2]] }
            };
            let field = GhostField {
                at: ghost,
                rho: self.rho0 + drho,
                grad,
                corrected: kind == GhostKind::Corrected,
                fill: sums[0] as f64,
            };
            Ghost {
                kind,
                rho,
                v,
                field,
            }
        })
    }
}

/// Adds the fluid-phase candidates a..e to the lanes' sums at the ghost nodes `gx`.
#[inline(always)]
fn sums<const D3: bool>(
    sc: &Scheme,
    w: &Work,
    range: std::ops::Range<usize>,
    img: Image,
    gx: &[[f32; LANES]; 3],
    rho0: f32,
    acc: &mut [[f32; LANES]; NS],
) {
    let (a, e) = (range.start, range.end);
    let len = e - a;
    let (xs, ys, zs) = (&w.x[a..e], &w.y[a..e], &w.z[a..e]);
    let (vxs, vys, vzs) = (&w.vx[a..e], &w.vy[a..e], &w.vz[a..e]);
    let (rhos, ms, irs) = (&w.rho[a..e], &w.m[a..e], &w.inv_rho[a..e]);
    assert!(xs.len() == len && ys.len() == len && zs.len() == len && vxs.len() == len);
    assert!(vys.len() == len && vzs.len() == len && rhos.len() == len);
    assert!(ms.len() == len && irs.len() == len);
    let g = -sc.fac;
    for j in 0..len {
        let yj = img.sy * ys[j] + img.oy;
        // The candidate ranges follow the lanes' bounding box by whole cells: about half their
        // candidates lie outside every lane's support, and skipping those (contiguous runs along
        // a row, so the branch predicts well) saves their twenty sums.
        let mut r2s = [0.0f32; LANES];
        let mut near = f32::MAX;
        for l in 0..LANES {
            let d = [
                xs[j] - gx[0][l],
                if D3 { yj - gx[1][l] } else { 0.0 },
                zs[j] - gx[2][l],
            ];
            r2s[l] = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            near = near.min(r2s[l]);
        }
        if near >= sc.support2 {
            continue;
        }
        let vol = ms[j] * irs[j];
        let drho = rhos[j] - rho0;
        let v = [vxs[j], img.sy * vys[j], vzs[j]];
        for l in 0..LANES {
            let d = [
                xs[j] - gx[0][l],
                if D3 { yj - gx[1][l] } else { 0.0 },
                zs[j] - gx[2][l],
            ];
            let q = r2s[l].sqrt() * sc.inv_h;
            let t = 1.0 - 0.5 * q;
            let t = if t > 0.0 { t } else { 0.0 };
            let t3 = t * t * t;
            let vw = vol * sc.wfac * t3 * t * (2.0 * q + 1.0);
            let vg = vol * g * t3;
            acc[0][l] += vw;
            for (k, &dk) in d.iter().enumerate() {
                if k == 1 && !D3 {
                    continue;
                }
                acc[W_D + k][l] += vw * dk;
                acc[G_D + k][l] += vg * dk;
                for (m, &dm) in d.iter().enumerate().skip(k) {
                    if m == 1 && !D3 {
                        continue;
                    }
                    acc[dd(k, m)][l] += vg * dk * dm;
                }
            }
            acc[RHO][l] += vw * drho;
            for (k, &dk) in d.iter().enumerate() {
                if k == 1 && !D3 {
                    continue;
                }
                acc[RHO + 1 + k][l] += vg * dk * drho;
                acc[VEL + k][l] += vw * v[k];
            }
        }
    }
}

/// The ghost's values from its sums: (how, rho_g - rho0, grad rho, v_g).
fn solve<const D3: bool>(s: &[f32; NS]) -> (GhostKind, f64, [f64; 3], [f32; 3]) {
    let a0 = s[0] as f64;
    if a0 <= 0.0 {
        return (GhostKind::Dry, 0.0, [0.0; 3], [0.0; 3]);
    }
    let v = |i: usize| s[i] as f64;
    // The velocity by the Shepard mean on both paths (zeroth order, as DualSPHysics's mDBC): it
    // enters only the viscous term, and its first-order sums were a third of the pass.
    let m = |k: usize| (v(VEL + k) / a0) as f32;
    let vg = [m(0), if D3 { m(1) } else { 0.0 }, m(2)];
    let shepard = || (GhostKind::Shepard, v(RHO) / a0, [0.0; 3], vg);
    if D3 {
        let a = Matrix4::new(
            v(0),
            v(W_D),
            v(W_D + 1),
            v(W_D + 2),
            v(G_D),
            v(dd(0, 0)),
            v(dd(0, 1)),
            v(dd(0, 2)),
            v(G_D + 1),
            v(dd(1, 0)),
            v(dd(1, 1)),
            v(dd(1, 2)),
            v(G_D + 2),
            v(dd(2, 0)),
            v(dd(2, 1)),
            v(dd(2, 2)),
        );
        if a.determinant().abs() < DET_THRESHOLD {
            return shepard();
        }
        let rhs = nalgebra::Vector4::from_fn(|row, _| v(RHO + row));
        let Some(x) = a.lu().solve(&rhs) else {
            return shepard();
        };
        (GhostKind::Corrected, x[0], [x[1], x[2], x[3]], vg)
    } else {
        // x and z only: the y rows and columns are empty.
        let a = Matrix3::new(
            v(0),
            v(W_D),
            v(W_D + 2),
            v(G_D),
            v(dd(0, 0)),
            v(dd(0, 2)),
            v(G_D + 2),
            v(dd(2, 0)),
            v(dd(2, 2)),
        );
        if a.determinant().abs() < DET_THRESHOLD {
            return shepard();
        }
        // Right-hand-side rows 1, x, z.
        let rhs = nalgebra::Vector3::new(v(RHO), v(RHO + 1), v(RHO + 3));
        let Some(x) = a.lu().solve(&rhs) else {
            return shepard();
        };
        (GhostKind::Corrected, x[0], [x[1], 0.0, x[2]], vg)
    }
}
