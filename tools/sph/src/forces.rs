//! The pair loop: momentum (symmetric pressure term, Monaghan artificial viscosity, laminar
//! viscosity, gravity) and continuity (with density diffusion), evaluated for each particle from
//! its own side, on f32 copies of the state in cell order. Particles go in blocks of LANES
//! consecutive ones of one row of cells; a block meets the candidates of the cells within the
//! support of its bounding box one at a time, each lane accumulating its own sums.
//!
//!   dv_a/dt = - sum_b m_b ((p_a + p_b) / (rho_a rho_b) + Pi_ab) grad_a W_ab
//!             + sum_b m_b 4 nu r_ab . grad_a W_ab / ((rho_a + rho_b) (r_ab^2 + eta^2)) v_ab + g
//!   drho_a/dt = sum_b m_b v_ab . grad_a W_ab + delta h c0 sum_b 2 (rho_ab - rho^H_ab) F_ab
//!               r_ab^2 / (r_ab^2 + eta^2) m_b / rho_b
//!
//! (the laminar term, Lo and Shao 2002, with the case's nu; 0 by default) with
//! Pi_ab = -alpha c0 mu_ab / rho_mean_ab when v_ab . r_ab < 0, mu_ab = h v_ab . r_ab /
//! (r^2 + eta^2), eta^2 = 0.01 h^2; grad_a W_ab = F_ab r_ab (kernel.rs). The diffusion is the
//! SPH Laplacian of the density (Molteni and Colagrossi 2009); Fourtakas et al. (2019) subtract
//! its hydrostatic part, rho^H_a - rho^H_b = rho0 g (z_b - z_a) / c0^2 (the Tait hydrostatic
//! density to first order in rho0 g dz / B, off by under 1e-6 relative at these depths), so a
//! fluid at rest feels none. Diffusion acts between fluid-phase particles only; solid particles
//! (DBC walls and bodies) gain density from the fluid around them and push it back through their
//! pressure.
//!
//! What a block computes depends on its particles' role (roles.rs): fluid blocks everything
//! against every candidate; body blocks continuity and the fluid's force per unit mass against
//! the fluid phase (the rigid-body effect sums m a over each body); wall blocks continuity against
//! the fluid phase; buffer blocks nothing (the open boundary sets their fields).
//!
//! A particle's own pressure p_a in the pressure term is `Work::p`, or `Work::p_own` where that is
//! filled: a two-level run's fine fluid beside the interface with `[refine] pressure_difference`
//! (solver.rs, `Strip`), where part of it leaves the symmetric form for the difference form.

use crate::disjoint::Disjoint;
use crate::grid::Grid;
use crate::roles::{BlockWork, Role};
use crate::y_images::Image;
use flume_schema::case::DiffusionKind;
use rayon::prelude::*;

/// Constants of the scheme, in the f32 the loops use.
#[derive(Debug, Clone, Copy)]
pub struct Scheme {
    pub h: f32,
    pub support2: f32,
    /// F(q) = fac (1 - q/2)^3.
    pub fac: f32,
    /// W(q) = wfac (1 - q/2)^4 (2q + 1) (mDBC's interpolation needs the kernel itself).
    pub wfac: f32,
    pub inv_h: f32,
    pub eta2: f32,
    pub c0: f32,
    pub alpha: f32,
    /// Kinematic viscosity of the laminar term (0: none).
    pub nu: f32,
    /// 2 delta h c0.
    pub diff: f32,
    /// rho0 g / c0^2, for the hydrostatic correction.
    pub rho_h: f32,
    pub gravity: [f32; 3],
    pub diffusion: DiffusionKind,
    /// What each role's blocks compute (`Role::block_work`, except mDBC walls: nothing, their
    /// density comes from their ghost node).
    pub work: [BlockWork; Role::COUNT],
}

/// Working copy of the state in cell order.
#[derive(Default)]
pub struct Work {
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub z: Vec<f32>,
    pub vx: Vec<f32>,
    pub vy: Vec<f32>,
    pub vz: Vec<f32>,
    /// mDBC particles: the velocity the viscous term sees (the no-slip or free-slip mirror of
    /// the ghost node's) minus their own; 0 for the others; empty without mDBC. Continuity uses
    /// the own velocity, as DualSPHysics's mDBC with no-slip does: with the mirror there too,
    /// the fluid's compression against a wall counted twice its approach and, in 3D, the
    /// fluid at a vertical corner sank and left through the corner (docs/solver.md, "mDBC").
    pub ox: Vec<f32>,
    pub oy: Vec<f32>,
    pub oz: Vec<f32>,
    pub rho: Vec<f32>,
    pub p: Vec<f32>,
    /// The pressure a particle's own side of the pressure term takes, p_a in (p_a + p_b), where
    /// it is not p (a level's strip beside the interface, `Solver::strip`); empty otherwise, and
    /// the pair loop takes p.
    pub p_own: Vec<f32>,
    /// 1 / rho.
    pub inv_rho: Vec<f32>,
    pub m: Vec<f32>,
    pub role: Vec<Role>,
    /// 1 for the fluid phase, 0 for solid particles, as a factor in the branch-free loop.
    pub fluid_f: Vec<f32>,
    /// Results per sorted particle: ax, ay, az, drho/dt, max |mu| (for the viscous time step);
    /// zero for the particles whose role computes nothing and for those outside the grid.
    pub out: Vec<[f32; 5]>,
    /// Neighbours within the support, per sorted particle (for the run log): every neighbour of
    /// a fluid particle, the fluid-phase neighbours of a solid particle.
    pub neighbours: Vec<u16>,
    /// The blocks of the pair loop, rebuilt at each evaluation.
    pub blocks: Vec<Block>,
}

/// Cells per kernel support (2h): cells of h. A block searches the cells within the support of
/// its bounding box, so finer cells follow the support closer, but a block of LANES consecutive
/// particles of a row then stretches along the row, which widens its box. Measured
/// (docs/performance.md): 3D benchmark at coefh 1.0, 9.0e5 particle-steps/s with cells of h
/// against 6.3e5 with 2h and 6.2e5 with 2h/3; 2D dam break (first 0.1 s), 8.0 s with h against
/// 8.6 s with 2h and 12.9 s with 2h/3.
pub const CELLS_PER_SUPPORT: usize = 2;

/// Particles per block: the lanes of the vectorised pair loop (8 f32 = one 256-bit vector;
/// 16 lanes in 512-bit vectors measured the same).
pub(crate) const LANES: usize = 8;

const DIFF_NONE: u8 = 0;
const DIFF_MOLTENI: u8 = 1;
const DIFF_FOURTAKAS: u8 = 2;

/// What a block computes (BlockWork as a const parameter).
const MODE_FULL: u8 = 0;
const MODE_FORCE: u8 = 1;
const MODE_CONTINUITY: u8 = 2;
/// MODE_FORCE without the pressure term (a body whose pressure load is its surface's).
const MODE_VISCOUS: u8 = 3;

/// Runs the pair loop for every particle (results in `work.out`, cell order).
pub fn evaluate(work: &mut Work, grid: &Grid, sc: &Scheme, dim3: bool) {
    let d = match sc.diffusion {
        DiffusionKind::None => DIFF_NONE,
        DiffusionKind::MolteniColagrossi => DIFF_MOLTENI,
        DiffusionKind::Fourtakas => DIFF_FOURTAKAS,
    };
    // One monomorphised loop per dimension, diffusion and viscous offsets: no branch on them
    // inside.
    let off = !work.ox.is_empty();
    match (dim3, d, off) {
        (false, DIFF_NONE, false) => run::<false, DIFF_NONE, false>(work, grid, sc),
        (false, DIFF_MOLTENI, false) => run::<false, DIFF_MOLTENI, false>(work, grid, sc),
        (false, _, false) => run::<false, DIFF_FOURTAKAS, false>(work, grid, sc),
        (true, DIFF_NONE, false) => run::<true, DIFF_NONE, false>(work, grid, sc),
        (true, DIFF_MOLTENI, false) => run::<true, DIFF_MOLTENI, false>(work, grid, sc),
        (true, _, false) => run::<true, DIFF_FOURTAKAS, false>(work, grid, sc),
        (false, DIFF_NONE, true) => run::<false, DIFF_NONE, true>(work, grid, sc),
        (false, DIFF_MOLTENI, true) => run::<false, DIFF_MOLTENI, true>(work, grid, sc),
        (false, _, true) => run::<false, DIFF_FOURTAKAS, true>(work, grid, sc),
        (true, DIFF_NONE, true) => run::<true, DIFF_NONE, true>(work, grid, sc),
        (true, DIFF_MOLTENI, true) => run::<true, DIFF_MOLTENI, true>(work, grid, sc),
        (true, _, true) => run::<true, DIFF_FOURTAKAS, true>(work, grid, sc),
    }
}

fn run<const D3: bool, const DIFF: u8, const OFF: bool>(work: &mut Work, grid: &Grid, sc: &Scheme) {
    let n = work.x.len();
    let mut out = std::mem::take(&mut work.out);
    let mut nb = std::mem::take(&mut work.neighbours);
    out.resize(n, [0.0; 5]);
    nb.resize(n, 0);
    build_blocks(&mut work.blocks, grid, &sc.work);
    // Particles outside the grid (sorted last) take part in nothing until they are removed
    // between steps.
    out[grid.inside()..].fill([0.0; 5]);
    nb[grid.inside()..].fill(0);
    let w = &*work;
    let out_at = Disjoint::new(&mut out);
    let nb_at = Disjoint::new(&mut nb);
    w.blocks.par_iter().with_min_len(8).for_each(|b| {
        let (res, count) = match b.work {
            BlockWork::Full => block::<D3, DIFF, MODE_FULL, OFF>(b, w, grid, sc),
            BlockWork::ContinuityAndForce => block::<D3, DIFF, MODE_FORCE, OFF>(b, w, grid, sc),
            BlockWork::ContinuityAndViscousForce => {
                block::<D3, DIFF, MODE_VISCOUS, OFF>(b, w, grid, sc)
            }
            BlockWork::Continuity => block::<D3, DIFF, MODE_CONTINUITY, OFF>(b, w, grid, sc),
            BlockWork::Nothing => ([[0.0; 5]; LANES], [0; LANES]),
        };
        let s = b.begin as usize;
        for l in 0..b.len as usize {
            // SAFETY: the blocks tile 0..inside with disjoint ranges (checked in build_blocks),
            // so each sorted index is written by exactly one block, and `out`, `nb` hold n
            // entries.
            unsafe {
                out_at.write(s + l, res[l]);
                nb_at.write(s + l, count[l]);
            }
        }
    });
    work.out = out;
    work.neighbours = nb;
}

/// Up to LANES consecutive sorted particles of one row of cells and one role: the unit of the
/// pair loop.
#[derive(Debug, Clone, Copy)]
pub struct Block {
    pub begin: u32,
    pub len: u32,
    pub work: BlockWork,
}

/// The blocks of at most LANES consecutive sorted particles that cut lo..hi: (begin, len).
pub(crate) fn cut(lo: usize, hi: usize) -> impl Iterator<Item = (u32, u32)> {
    (lo..hi)
        .step_by(LANES)
        .map(move |s| (s as u32, LANES.min(hi - s) as u32))
}

/// Cuts every row's range of each class into blocks of at most LANES particles (along x, so a
/// block spans about 1.5 h x h x h), and checks that they tile the particles inside the grid:
/// the pair loop's unsafe writes rely on it.
fn build_blocks(blocks: &mut Vec<Block>, g: &Grid, work_of: &[BlockWork; Role::COUNT]) {
    blocks.clear();
    // At most one partly filled block per range: reserving that bound once keeps the vector
    // from growing when the particles spread over more rows.
    let n = g.order.len();
    let classes = g.classes;
    blocks.reserve(n / LANES + classes.count * g.rows());
    let last = g.n[0] - 1;
    let mut end = 0;
    for row in 0..g.rows() {
        for c in 0..classes.count {
            let (lo, hi) = g.span(row, c, 0, last);
            assert_eq!(lo, end, "blocks tile the sorted particles");
            let work = work_of[classes.role[c] as usize];
            blocks.extend(cut(lo, hi).map(|(begin, len)| Block { begin, len, work }));
            end = hi;
        }
    }
    assert_eq!(
        end,
        g.inside(),
        "blocks cover every particle inside the grid"
    );
}

/// The sums of one block of particles (the lanes), over the candidates of the cells around it
/// taken one at a time: each lane has its own accumulators and the candidate's data is the same
/// for all lanes, so the compiler vectorises across the lanes (sqrt, division and all) with no
/// scalar tail. Branch-free: outside the support q clamps to 0 and so does every term; a
/// particle meets itself with r = 0 and v_ab = 0, which zero its terms too.
///
/// MODE: MODE_FULL (fluid: momentum and diffusion against every candidate), MODE_FORCE (body:
/// continuity and the pressure and viscous force against the fluid phase; MODE_VISCOUS the same
/// without the pressure), MODE_CONTINUITY
/// (wall: the continuity sum over the fluid phase; between two walls both velocities are zero).
/// OFF: the viscous term adds the mDBC particles' offsets (`Work::ox`).
#[inline(always)]
fn block<const D3: bool, const DIFF: u8, const MODE: u8, const OFF: bool>(
    b: &Block,
    w: &Work,
    g: &Grid,
    sc: &Scheme,
) -> ([[f32; 5]; LANES], [u16; LANES]) {
    let s = b.begin as usize;
    let len = b.len as usize;
    let n = w.x.len();
    // Lanes past the block read the particles after it (or repeat the last one at the end of
    // the arrays); their sums are computed and dropped.
    let lanes = |v: &[f32]| -> [f32; LANES] {
        if s + LANES <= n {
            v[s..s + LANES].try_into().unwrap()
        } else {
            std::array::from_fn(|l| v[(s + l).min(n - 1)])
        }
    };
    let (xi, yi, zi) = (lanes(&w.x), lanes(&w.y), lanes(&w.z));
    let (vxi, vyi, vzi) = (lanes(&w.vx), lanes(&w.vy), lanes(&w.vz));
    let oi = if OFF {
        (lanes(&w.ox), lanes(&w.oy), lanes(&w.oz))
    } else {
        ([0.0; LANES], [0.0; LANES], [0.0; LANES])
    };
    let own = if w.p_own.is_empty() { &w.p } else { &w.p_own };
    let (rhoi, pi, iri) = (lanes(&w.rho), lanes(own), lanes(&w.inv_rho));
    // The block's bounding box, from which the cells searched follow.
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for l in 0..len {
        for (k, v) in [xi[l], yi[l], zi[l]].into_iter().enumerate() {
            lo[k] = lo[k].min(v);
            hi[k] = hi[k].max(v);
        }
    }
    // Solid particles only need fluid-phase candidates, the first classes of each row.
    let searched = if MODE == MODE_FULL {
        g.classes.count
    } else {
        g.classes.fluid_phase
    };
    let mut acc = [[0.0f32; LANES]; 6];
    candidate_ranges::<D3>(g, sc.support2, lo, hi, searched, |a, e, img| {
        candidates::<D3, DIFF, MODE, OFF>(
            sc,
            w,
            a,
            e,
            img,
            (xi, yi, zi),
            (vxi, vyi, vzi),
            oi,
            (rhoi, pi, iri),
            &mut acc,
        )
    });
    let gravity = if MODE == MODE_FULL {
        sc.gravity
    } else {
        [0.0; 3]
    };
    let res = std::array::from_fn(|l| {
        [
            acc[0][l] + gravity[0],
            acc[1][l] + gravity[1],
            acc[2][l] + gravity[2],
            acc[3][l],
            acc[4][l],
        ]
    });
    // A fluid particle counted itself (solid blocks only see fluid-phase candidates).
    let own = if MODE == MODE_FULL { 1 } else { 0 };
    let count =
        std::array::from_fn(|l| (acc[5][l] as u32).saturating_sub(own).min(u16::MAX as u32) as u16);
    (res, count)
}

/// Calls `f(a, e, image)` for each sorted range a..e of the candidates of classes 0..classes
/// that may lie within the support (squared: `support2`) of the box [lo, hi] (positions
/// relative to the grid corner), each seen through `image` (the identity, or a periodic or
/// mirror image across a y side: y_images.rs): the cells within the support along y and z, rows
/// whose (y, z) distance alone exceeds it skipped, and each row cut to the cells the support's
/// chord reaches.
#[inline(always)]
pub(crate) fn candidate_ranges<const D3: bool>(
    g: &Grid,
    support2: f32,
    lo: [f32; 3],
    hi: [f32; 3],
    classes: usize,
    mut f: impl FnMut(usize, usize, Image),
) {
    if !D3 {
        return ranges_of_box::<D3>(g, support2, lo, hi, classes, |a, e| {
            f(a, e, Image::IDENTITY)
        });
    }
    let (boxes, n) = g.y_images.boxes(lo, hi, support2.sqrt());
    for &(lo, hi, img) in &boxes[..n] {
        ranges_of_box::<D3>(g, support2, lo, hi, classes, |a, e| f(a, e, img));
    }
}

/// `candidate_ranges` for one box, without images.
#[inline(always)]
fn ranges_of_box<const D3: bool>(
    g: &Grid,
    support2: f32,
    lo: [f32; 3],
    hi: [f32; 3],
    classes: usize,
    mut f: impl FnMut(usize, usize),
) {
    let (nx, ny, nz) = (g.n[0], g.n[1], g.n[2]);
    let cell = g.cell as f32;
    let inv_cell = 1.0 / cell;
    let support = support2.sqrt();
    // The cells within the support of the box along one axis, clamped to the grid.
    let reach = |k: usize, n: usize| -> (usize, usize) {
        let a = ((lo[k] - support) * inv_cell).floor().max(0.0) as usize;
        let b = ((hi[k] + support) * inv_cell).floor().max(0.0) as usize;
        (a.min(n - 1), b.min(n - 1))
    };
    let (y0, y1) = if D3 { reach(1, ny) } else { (0, 0) };
    let (z0, z1) = reach(2, nz);
    for cz2 in z0..=z1 {
        let dzc = gap(lo[2], hi[2], cz2 as f32 * cell, cell);
        for cy2 in y0..=y1 {
            let dyc = if D3 {
                gap(lo[1], hi[1], cy2 as f32 * cell, cell)
            } else {
                0.0
            };
            let rest = support2 - dzc * dzc - dyc * dyc;
            if rest <= 0.0 {
                continue;
            }
            let rx = rest.sqrt();
            let x0 = (((lo[0] - rx) * inv_cell).floor().max(0.0) as usize).min(nx - 1);
            let x1 = (((hi[0] + rx) * inv_cell).floor().max(0.0) as usize).min(nx - 1);
            let row = cz2 * ny + cy2;
            for c in 0..classes {
                let (a, e) = g.span(row, c, x0, x1);
                f(a, e);
            }
        }
    }
}

/// Adds the candidates a..e (sorted indices) to the lanes' sums: ax, ay, az, drho/dt, max |mu|,
/// neighbour count.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn candidates<const D3: bool, const DIFF: u8, const MODE: u8, const OFF: bool>(
    sc: &Scheme,
    w: &Work,
    a: usize,
    e: usize,
    img: Image,
    pos: ([f32; LANES], [f32; LANES], [f32; LANES]),
    vel: ([f32; LANES], [f32; LANES], [f32; LANES]),
    off: ([f32; LANES], [f32; LANES], [f32; LANES]),
    thermo: ([f32; LANES], [f32; LANES], [f32; LANES]),
    acc: &mut [[f32; LANES]; 6],
) {
    let len = e - a;
    let (xs, ys, zs) = (&w.x[a..e], &w.y[a..e], &w.z[a..e]);
    let (vxs, vys, vzs) = (&w.vx[a..e], &w.vy[a..e], &w.vz[a..e]);
    let (rhos, ps, ms, fl, irs) = (
        &w.rho[a..e],
        &w.p[a..e],
        &w.m[a..e],
        &w.fluid_f[a..e],
        &w.inv_rho[a..e],
    );
    // Equal lengths, stated once, so that the loop below has no bounds checks.
    assert!(xs.len() == len && ys.len() == len && zs.len() == len && vxs.len() == len);
    assert!(vys.len() == len && vzs.len() == len && rhos.len() == len && ps.len() == len);
    assert!(ms.len() == len && fl.len() == len && irs.len() == len);
    let (xi, yi, zi) = pos;
    let (vxi, vyi, vzi) = vel;
    let (oxi, oyi, ozi) = off;
    let (rhoi, pi, iri) = thermo;
    // Without offsets these are empty and never read.
    let (oxs, oys, ozs) = if OFF {
        (&w.ox[a..e], &w.oy[a..e], &w.oz[a..e])
    } else {
        (&[][..], &[][..], &[][..])
    };
    assert!(!OFF || (oxs.len() == len && oys.len() == len && ozs.len() == len));
    let [ax, ay, az, drho, mu, count] = acc;
    for j in 0..len {
        let (xj, yj, zj) = (xs[j], img.sy * ys[j] + img.oy, zs[j]);
        // The candidate ranges follow the block's bounding box by whole cells, so many
        // candidates lie outside every lane's support; they come in runs along a row, so this
        // branch predicts well and skips their pair terms (which would all be zero).
        let mut near = f32::MAX;
        for l in 0..LANES {
            let d = [xi[l] - xj, if D3 { yi[l] - yj } else { 0.0 }, zi[l] - zj];
            near = near.min(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        }
        if near >= sc.support2 {
            continue;
        }
        let (vxj, vyj, vzj) = (vxs[j], img.sy * vys[j], vzs[j]);
        let oj = if OFF {
            [oxs[j], img.sy * oys[j], ozs[j]]
        } else {
            [0.0; 3]
        };
        let bj = (rhos[j], ps[j], irs[j], ms[j], fl[j]);
        for l in 0..LANES {
            let dv = [
                vxi[l] - vxj,
                if D3 { vyi[l] - vyj } else { 0.0 },
                vzi[l] - vzj,
            ];
            let dvv = if OFF {
                [
                    dv[0] + oxi[l] - oj[0],
                    if D3 { dv[1] + oyi[l] - oj[1] } else { 0.0 },
                    dv[2] + ozi[l] - oj[2],
                ]
            } else {
                dv
            };
            let t = pair::<D3, DIFF, MODE>(
                sc,
                [xi[l] - xj, if D3 { yi[l] - yj } else { 0.0 }, zi[l] - zj],
                dv,
                dvv,
                (rhoi[l], pi[l], iri[l]),
                bj,
            );
            ax[l] += t[0];
            ay[l] += t[1];
            az[l] += t[2];
            drho[l] += t[3];
            mu[l] = if t[4] > mu[l] { t[4] } else { mu[l] };
            count[l] += t[5];
        }
    }
}

/// One pair's contributions to particle a: (ax, ay, az, drho/dt, -mu for the viscous time step,
/// 1 if b is within the support). `d` = r_a - r_b, `dv` = v_a - v_b (continuity), `dvv` the same
/// for the viscous term (with the mDBC particles' mirrored velocities); `a` = (rho, p, 1/rho) of a,
/// `b` = (rho, p, 1/rho, m, fluid 0/1) of b. Zero outside the support.
#[inline(always)]
fn pair<const D3: bool, const DIFF: u8, const MODE: u8>(
    sc: &Scheme,
    d: [f32; 3],
    dv: [f32; 3],
    dvv: [f32; 3],
    a: (f32, f32, f32),
    b: (f32, f32, f32, f32, f32),
) -> [f32; 6] {
    let (rhoi, pi, inv_rhoi) = a;
    let (rhoj, pj, inv_rhoj, mj, fluid_j) = b;
    let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    let inside = if r2 < sc.support2 { 1.0f32 } else { 0.0 };
    let r = r2.sqrt();
    let q = 1.0 - 0.5 * r * sc.inv_h;
    let q = if q > 0.0 { q } else { 0.0 };
    let f = sc.fac * q * q * q;
    let vr = dv[0] * d[0] + dv[1] * d[1] + dv[2] * d[2];
    // Continuity: solid particles gain density from the fluid moving at them.
    let mut drho = mj * vr * f;
    if MODE == MODE_CONTINUITY {
        return [0.0, 0.0, 0.0, drho, 0.0, inside];
    }
    let inv_r2e = 1.0 / (r2 + sc.eta2);
    // Artificial viscosity only for approaching pairs (v_ab . r_ab < 0).
    let vrv = dvv[0] * d[0] + dvv[1] * d[1] + dvv[2] * d[2];
    let mu = sc.h * (if vrv < 0.0 { vrv } else { 0.0 }) * inv_r2e;
    // 1 / rho_mean = 2 / (rho_a + rho_b), taken as the mean of 1/rho_a and 1/rho_b: the two differ
    // by ((rho_a - rho_b) / (rho_a + rho_b))^2, under 1e-6 in a weakly compressible flow, and it
    // saves a division per pair.
    let pressure = if MODE == MODE_VISCOUS {
        0.0
    } else {
        (pi + pj) * inv_rhoi * inv_rhoj
    };
    let pv = pressure - sc.alpha * sc.c0 * mu * 0.5 * (inv_rhoi + inv_rhoj);
    let kf = -mj * pv * f;
    // Laminar viscosity (Lo and Shao 2002): 4 nu m_b (r_ab . grad_a W_ab) v_ab / ((rho_a + rho_b)
    // (r^2 + eta^2)), with 4 / (rho_a + rho_b) taken as 1/rho_a + 1/rho_b as above; F < 0, so it
    // pulls v_a towards v_b. It sees the mDBC particles' mirrored velocities (no-slip or
    // free-slip), as the artificial viscosity does.
    let lam = sc.nu * mj * (inv_rhoi + inv_rhoj) * f * r2 * inv_r2e;
    if MODE == MODE_FULL && DIFF != DIFF_NONE {
        let mut drho_ab = rhoi - rhoj;
        if DIFF == DIFF_FOURTAKAS {
            // rho^H_a - rho^H_b = rho0 g (z_b - z_a) / c0^2 = -rho_h dz.
            drho_ab += sc.rho_h * d[2];
        }
        // Between fluid particles only.
        drho += fluid_j * sc.diff * drho_ab * f * r2 * inv_r2e * mj * inv_rhoj;
    }
    [
        kf * d[0] + lam * dvv[0],
        kf * d[1] + lam * dvv[1],
        kf * d[2] + lam * dvv[2],
        drho,
        -mu * inside,
        inside,
    ]
}

/// Distance between the intervals [lo, hi] and [c, c + width] (0 where they overlap).
#[inline(always)]
fn gap(lo: f32, hi: f32, c: f32, width: f32) -> f32 {
    if hi < c {
        c - hi
    } else if lo > c + width {
        lo - c - width
    } else {
        0.0
    }
}
