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
    let x0 = cx.saturating_sub(1);
    let x1 = (cx + 1).min(nx - 1);
    let (y0, y1) = if D3 {
        (cy.saturating_sub(1), (cy + 1).min(ny - 1))
    } else {
        (0, 0)
    };
    let (z0, z1) = (cz.saturating_sub(1), (cz + 1).min(nz - 1));
    for cz2 in z0..=z1 {
        for cy2 in y0..=y1 {
            let row = (cz2 * ny + cy2) * nx;
            let a = g.start[row + x0] as usize;
            let b = g.start[row + x1 + 1] as usize;
            // Slices of one length: the compiler drops the bounds checks in the loop.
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
            // The particle itself has r = 0 and v_ab = 0, which zero its terms: no test needed.
            for k in 0..len {
                let dx = xi - xs[k];
                let dz = zi - zs[k];
                let dy = if D3 { yi - ys[k] } else { 0.0 };
                let r2 = dx * dx + dy * dy + dz * dz;
                if r2 >= sc.support2 {
                    continue;
                }
                count += 1;
                let r = r2.sqrt();
                let q = 1.0 - 0.5 * r * sc.inv_h;
                let f = sc.fac * q * q * q;
                let dvx = vxi - vxs[k];
                let dvz = vzi - vzs[k];
                let dvy = if D3 { vyi - vys[k] } else { 0.0 };
                let vr = dvx * dx + dvy * dy + dvz * dz;
                let mj = ms[k];
                // Continuity: boundary particles gain density from the fluid moving at them.
                drho += mj * vr * f;
                if !FLUID {
                    continue;
                }
                let rhoj = rhos[k];
                let inv_rhoj = irs[k];
                let inv_r2e = 1.0 / (r2 + sc.eta2);
                // Artificial viscosity only for approaching pairs (v_ab . r_ab < 0).
                let mu = sc.h * vr.min(0.0) * inv_r2e;
                mu_max = mu_max.max(-mu);
                let pv = (pi + ps[k]) * inv_rhoi * inv_rhoj
                    - 2.0 * sc.alpha * sc.c0 * mu / (rhoi + rhoj);
                let kf = -mj * pv * f;
                ax += kf * dx;
                ay += kf * dy;
                az += kf * dz;
                if DIFF != DIFF_NONE {
                    let mut drho_ab = rhoi - rhoj;
                    if DIFF == DIFF_FOURTAKAS {
                        // rho^H_a - rho^H_b = rho0 g (z_b - z_a) / c0^2 = -rho_h dz.
                        drho_ab += sc.rho_h * dz;
                    }
                    // Between fluid particles only.
                    drho += fl[k] * sc.diff * drho_ab * f * r2 * inv_r2e * mj * inv_rhoj;
                }
            }
        }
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
