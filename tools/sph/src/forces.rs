//! The pair loop: momentum (symmetric pressure term, Monaghan artificial viscosity, gravity) and
//! continuity (with density diffusion), evaluated for each particle from its own side over the
//! 3^D cells around it, on f32 copies of the state in cell order.
//!
//!   dv_a/dt = - sum_b m_b ((p_a + p_b) / (rho_a rho_b) + Pi_ab) grad_a W_ab + g
//!   drho_a/dt = sum_b m_b v_ab . grad_a W_ab + delta h c0 sum_b 2 (rho_ab - rho^H_ab) F_ab
//!               r_ab^2 / (r_ab^2 + eta^2) m_b / rho_b
//!
//! with Pi_ab = -alpha c0 mu_ab / rho_mean_ab when v_ab . r_ab < 0, mu_ab = h v_ab . r_ab /
//! (r^2 + eta^2), eta^2 = 0.01 h^2; grad_a W_ab = F_ab r_ab (kernel.rs). The diffusion is the
//! SPH Laplacian of the density (Molteni and Colagrossi 2009); Fourtakas et al. (2019) subtract
//! its hydrostatic part, rho^H_a - rho^H_b = rho0 g (z_b - z_a) / c0^2 (the Tait hydrostatic
//! density to first order in rho0 g dz / B, off by under 1e-6 relative at these depths), so a
//! fluid at rest feels none. Diffusion acts between fluid particles only; boundary particles
//! (DBC walls) gain density from the fluid around them and push it back through their pressure.

use crate::grid::Grid;
use flume_schema::case::DiffusionKind;
use rayon::prelude::*;

/// Constants of the scheme, in the f32 the loops use.
#[derive(Debug, Clone, Copy)]
pub struct Scheme {
    pub h: f32,
    pub support2: f32,
    /// F(q) = fac (1 - q/2)^3.
    pub fac: f32,
    pub inv_h: f32,
    pub eta2: f32,
    pub c0: f32,
    pub alpha: f32,
    /// 2 delta h c0.
    pub diff: f32,
    /// rho0 g / c0^2, for the hydrostatic correction.
    pub rho_h: f32,
    pub gravity: [f32; 3],
    pub diffusion: DiffusionKind,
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
    pub rho: Vec<f32>,
    pub p: Vec<f32>,
    /// 1 / rho.
    pub inv_rho: Vec<f32>,
    pub m: Vec<f32>,
    pub fluid: Vec<bool>,
    /// 1 for fluid, 0 for boundary particles, as a factor in the branch-free loop.
    pub fluid_f: Vec<f32>,
    /// Results per sorted particle: ax, ay, az, drho/dt, max |mu| (for the viscous time step).
    pub out: Vec<[f32; 5]>,
    /// Neighbours within the support, per sorted particle (for the run log).
    pub neighbours: Vec<u16>,
}

/// Cells per kernel support (cell size 2h / CELLS_PER_SUPPORT) and the cells searched each way.
pub const CELLS_PER_SUPPORT: usize = 1;
const REACH: usize = CELLS_PER_SUPPORT;

/// Candidates per block of the vectorised pair loop.
const LANES: usize = 8;

const DIFF_NONE: u8 = 0;
const DIFF_MOLTENI: u8 = 1;
const DIFF_FOURTAKAS: u8 = 2;

/// Runs the pair loop for every particle (results in `work.out`, cell order).
pub fn evaluate(work: &mut Work, grid: &Grid, sc: &Scheme, dim3: bool) {
    let d = match sc.diffusion {
        DiffusionKind::None => DIFF_NONE,
        DiffusionKind::MolteniColagrossi => DIFF_MOLTENI,
        DiffusionKind::Fourtakas => DIFF_FOURTAKAS,
    };
    // One monomorphised loop per dimension and diffusion: no branch on them inside.
    match (dim3, d) {
        (false, DIFF_NONE) => run::<false, DIFF_NONE>(work, grid, sc),
        (false, DIFF_MOLTENI) => run::<false, DIFF_MOLTENI>(work, grid, sc),
        (false, _) => run::<false, DIFF_FOURTAKAS>(work, grid, sc),
        (true, DIFF_NONE) => run::<true, DIFF_NONE>(work, grid, sc),
        (true, DIFF_MOLTENI) => run::<true, DIFF_MOLTENI>(work, grid, sc),
        (true, _) => run::<true, DIFF_FOURTAKAS>(work, grid, sc),
    }
}

fn run<const D3: bool, const DIFF: u8>(work: &mut Work, grid: &Grid, sc: &Scheme) {
    let n = work.x.len();
    let mut out = std::mem::take(&mut work.out);
    let mut nb = std::mem::take(&mut work.neighbours);
    out.resize(n, [0.0; 5]);
    nb.resize(n, 0);
    let w = &*work;
    out.par_iter_mut()
        .zip(nb.par_iter_mut())
        .enumerate()
        .with_min_len(256)
        .for_each(|(s, (o, k))| {
            let (r, count) = particle::<D3, DIFF>(s, w, grid, sc);
            *o = r;
            *k = count;
        });
    work.out = out;
    work.neighbours = nb;
}

#[inline(always)]
fn particle<const D3: bool, const DIFF: u8>(
    s: usize,
    w: &Work,
    g: &Grid,
    sc: &Scheme,
) -> ([f32; 5], u16) {
    if w.fluid[s] {
        particle_side::<D3, DIFF, true>(s, w, g, sc)
    } else {
        particle_side::<D3, DIFF, false>(s, w, g, sc)
    }
}

/// One particle's sums; FLUID: the particle is fluid (momentum and diffusion), else a boundary
/// particle (continuity only).
#[inline(always)]
fn particle_side<const D3: bool, const DIFF: u8, const FLUID: bool>(
    s: usize,
    w: &Work,
    g: &Grid,
    sc: &Scheme,
) -> ([f32; 5], u16) {
    let i = g.order[s] as usize;
    let c = g.cell_of[i] as usize;
    let (nx, ny, nz) = (g.n[0], g.n[1], g.n[2]);
    let cx = c % nx;
    let cy = (c / nx) % ny;
    let cz = c / (nx * ny);
    let (xi, yi, zi) = (w.x[s], w.y[s], w.z[s]);
    let (vxi, vyi, vzi) = (w.vx[s], w.vy[s], w.vz[s]);
    let (rhoi, pi, inv_rhoi) = (w.rho[s], w.p[s], w.inv_rho[s]);
    let (mut ax, mut ay, mut az, mut drho, mut mu_max) = (0.0f32, 0.0f32, 0.0f32, 0.0f32, 0.0f32);
    let mut count = 0u32;
    let (mut lane_ax, mut lane_ay, mut lane_az) =
        ([0.0f32; LANES], [0.0f32; LANES], [0.0f32; LANES]);
    let (mut lane_drho, mut lane_mu, mut lane_count) =
        ([0.0f32; LANES], [0.0f32; LANES], [0.0f32; LANES]);
    // Cells are the support wide: search one cell each way, skip the rows of cells whose (y, z)
    // distance alone exceeds the support, and within a row take only the cells the support's
    // chord reaches.
    let cell = g.cell as f32;
    let inv_cell = 1.0 / cell;
    let (y0, y1) = if D3 {
        (cy.saturating_sub(REACH), (cy + REACH).min(ny - 1))
    } else {
        (0, 0)
    };
    let (z0, z1) = (cz.saturating_sub(REACH), (cz + REACH).min(nz - 1));
    for cz2 in z0..=z1 {
        let dzc = gap(zi, cz2 as f32 * cell, cell);
        for cy2 in y0..=y1 {
            let dyc = if D3 {
                gap(yi, cy2 as f32 * cell, cell)
            } else {
                0.0
            };
            let rest = sc.support2 - dzc * dzc - dyc * dyc;
            if rest <= 0.0 {
                continue;
            }
            let rx = rest.sqrt();
            let x0 = (((xi - rx) * inv_cell).floor().max(0.0) as usize)
                .min(nx - 1)
                .max(cx.saturating_sub(REACH));
            let x1 = (((xi + rx) * inv_cell).floor().max(0.0) as usize)
                .min(nx - 1)
                .min(cx + REACH);
            if x1 < x0 {
                continue;
            }
            let row = (cz2 * ny + cy2) * nx;
            let a = g.start[row + x0] as usize;
            let b = g.start[row + x1 + 1] as usize;
            let len = b - a;
            let (xs, ys, zs) = (&w.x[a..b], &w.y[a..b], &w.z[a..b]);
            let (vxs, vys, vzs) = (&w.vx[a..b], &w.vy[a..b], &w.vz[a..b]);
            let (rhos, ps, ms, fl, irs) = (
                &w.rho[a..b],
                &w.p[a..b],
                &w.m[a..b],
                &w.fluid_f[a..b],
                &w.inv_rho[a..b],
            );
            assert!(xs.len() == len && ys.len() == len && zs.len() == len && vxs.len() == len);
            assert!(vys.len() == len && vzs.len() == len && rhos.len() == len && ps.len() == len);
            assert!(ms.len() == len && fl.len() == len && irs.len() == len);
            // Candidates in blocks of LANES, each lane with its own accumulators: no lane
            // depends on another, so the compiler vectorises the block (sqrt, division and
            // all). Branch-free: outside the support q clamps to 0 and so does every term; the
            // particle itself has r = 0 and v_ab = 0, which zero its terms too.
            let mut k = 0;
            while k + LANES <= len {
                // Fixed-size blocks: no bounds checks inside, so the lanes vectorise.
                let blk = |v: &[f32]| -> [f32; LANES] { v[k..k + LANES].try_into().unwrap() };
                let (bx, by, bz) = (blk(xs), blk(ys), blk(zs));
                let (bvx, bvy, bvz) = (blk(vxs), blk(vys), blk(vzs));
                let (brho, bp, bir, bm, bfl) = (blk(rhos), blk(ps), blk(irs), blk(ms), blk(fl));
                for l in 0..LANES {
                    let t = pair::<D3, DIFF, FLUID>(
                        sc,
                        [xi - bx[l], if D3 { yi - by[l] } else { 0.0 }, zi - bz[l]],
                        [
                            vxi - bvx[l],
                            if D3 { vyi - bvy[l] } else { 0.0 },
                            vzi - bvz[l],
                        ],
                        (rhoi, pi, inv_rhoi),
                        (brho[l], bp[l], bir[l], bm[l], bfl[l]),
                    );
                    lane_ax[l] += t[0];
                    lane_ay[l] += t[1];
                    lane_az[l] += t[2];
                    lane_drho[l] += t[3];
                    lane_mu[l] = if t[4] > lane_mu[l] { t[4] } else { lane_mu[l] };
                    lane_count[l] += t[5];
                }
                k += LANES;
            }
            for j in k..len {
                let t = pair::<D3, DIFF, FLUID>(
                    sc,
                    [xi - xs[j], if D3 { yi - ys[j] } else { 0.0 }, zi - zs[j]],
                    [
                        vxi - vxs[j],
                        if D3 { vyi - vys[j] } else { 0.0 },
                        vzi - vzs[j],
                    ],
                    (rhoi, pi, inv_rhoi),
                    (rhos[j], ps[j], irs[j], ms[j], fl[j]),
                );
                ax += t[0];
                ay += t[1];
                az += t[2];
                drho += t[3];
                mu_max = mu_max.max(t[4]);
                count += t[5] as u32;
            }
        }
    }
    for l in 0..LANES {
        ax += lane_ax[l];
        ay += lane_ay[l];
        az += lane_az[l];
        drho += lane_drho[l];
        mu_max = mu_max.max(lane_mu[l]);
        count += lane_count[l] as u32;
    }
    if FLUID {
        ax += sc.gravity[0];
        ay += sc.gravity[1];
        az += sc.gravity[2];
    }
    // The count included the particle itself.
    (
        [ax, ay, az, drho, mu_max],
        count.saturating_sub(1).min(u16::MAX as u32) as u16,
    )
}

/// One pair's contributions to particle a: (ax, ay, az, drho/dt, -mu for the viscous time step,
/// 1 if b is within the support). `d` = r_a - r_b, `dv` = v_a - v_b; `a` = (rho, p, 1/rho) of a,
/// `b` = (rho, p, 1/rho, m, fluid 0/1) of b. Zero outside the support.
#[inline(always)]
fn pair<const D3: bool, const DIFF: u8, const FLUID: bool>(
    sc: &Scheme,
    d: [f32; 3],
    dv: [f32; 3],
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
    // Continuity: boundary particles gain density from the fluid moving at them.
    let mut drho = mj * vr * f;
    if !FLUID {
        return [0.0, 0.0, 0.0, drho, 0.0, inside];
    }
    let inv_r2e = 1.0 / (r2 + sc.eta2);
    // Artificial viscosity only for approaching pairs (v_ab . r_ab < 0).
    let mu = sc.h * (if vr < 0.0 { vr } else { 0.0 }) * inv_r2e;
    // 1 / rho_mean = 2 / (rho_a + rho_b), taken as the mean of 1/rho_a and 1/rho_b: the two differ
    // by ((rho_a - rho_b) / (rho_a + rho_b))^2, under 1e-6 in a weakly compressible flow, and it
    // saves a division per pair.
    let pv = (pi + pj) * inv_rhoi * inv_rhoj - sc.alpha * sc.c0 * mu * 0.5 * (inv_rhoi + inv_rhoj);
    let kf = -mj * pv * f;
    if DIFF != DIFF_NONE {
        let mut drho_ab = rhoi - rhoj;
        if DIFF == DIFF_FOURTAKAS {
            // rho^H_a - rho^H_b = rho0 g (z_b - z_a) / c0^2 = -rho_h dz.
            drho_ab += sc.rho_h * d[2];
        }
        // Between fluid particles only.
        drho += fluid_j * sc.diff * drho_ab * f * r2 * inv_r2e * mj * inv_rhoj;
    }
    [kf * d[0], kf * d[1], kf * d[2], drho, -mu * inside, inside]
}

/// Distance from coordinate v to the interval [lo, lo + width] (0 inside).
#[inline(always)]
fn gap(v: f32, lo: f32, width: f32) -> f32 {
    if v < lo {
        lo - v
    } else if v > lo + width {
        v - lo - width
    } else {
        0.0
    }
}
