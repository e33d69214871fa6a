//! The cell-list pair loop (blocks of particles against the cells around them, f32, solid
//! particles against the fluid phase only) against a direct f64 sum over every pair of the
//! scene, written from the equations in forces.rs's header: same accelerations, density rates,
//! viscous time-step factor and neighbour counts for every particle, in a scene with every role
//! (fluid, the three buffers, body, wall), each computing only what its role needs.

mod common;

use common::*;
use flume_schema::particles::ParticleKind;
use sph::roles::Role;
use sph::solver::Solver;

/// The scrambled scene's laminar viscosity: large enough that its term is of the pressure term's
/// order there.
const NU: f64 = 0.02;

/// A tank with walls on the sides it names, fluid jittered by up to 0.3 dp and given random
/// velocities and densities, so that every term of the scheme is non-zero.
fn scrambled(dim: u8, diffusion: &str) -> Solver {
    let (y, sides) = if dim == 3 {
        (
            "y = [0.0, 0.08]\n",
            "\"bottom\", \"x_min\", \"x_max\", \"y_min\", \"y_max\"",
        )
    } else {
        ("", "\"bottom\", \"x_min\", \"x_max\"")
    };
    let text = format!(
        "version = 1\nname = \"scrambled\"\ndimension = {dim}\n[resolution]\ndp = 0.01\ncoefh = 1.0\n\
         [fluid]\nc0 = 20.0\nalpha = 0.1\nnu = {NU}\ndensity_diffusion = \"{diffusion}\"\n[domain]\n\
         x = [0.0, 0.12]\n{y}z = [-0.08, 0.04]\n[time]\nend = 1.0\n[walls]\nsides = [{sides}]\n"
    );
    let case = case(&text);
    let mut p = particles(&case);
    // Every fifth wall particle becomes a body particle, the fluid nearest the x_max wall an
    // outlet buffer, the fluid nearest the x_min wall an inlet buffer and the fluid's top layer
    // a level buffer: each role sorts into its own class and computes its own terms.
    for i in 0..p.len() {
        let x = p.position[i][0];
        match p.kind[i] {
            ParticleKind::Wall if i % 5 == 0 => p.kind[i] = ParticleKind::Body,
            ParticleKind::Fluid if x > 0.1 => p.kind[i] = ParticleKind::OutletBuffer,
            ParticleKind::Fluid if x < 0.02 => p.kind[i] = ParticleKind::InletBuffer,
            ParticleKind::Fluid if p.position[i][2] > -0.015 => {
                p.kind[i] = ParticleKind::LevelBuffer
            }
            _ => {}
        }
    }
    let mut s = Solver::new(&case, &p).unwrap();
    for r in Role::ALL {
        assert!(s.state.count(r) > 0, "{r:?} is in the scene");
    }
    // A small linear congruential generator: the same scene on every run.
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = move || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let dp = 0.01;
    for i in 0..s.state.len() {
        // Densities an f32 holds exactly: the pair loop works on an f32 copy.
        s.state.rho[i] = (1000.0 + 8.0 * rnd().abs() as f32) as f64;
        // Bodies move as a whole: their particles keep their places but get a velocity.
        if s.state.role[i] == Role::Body {
            s.state.vx[i] = 0.3 * rnd() as f32;
            s.state.vz[i] = 0.3 * rnd() as f32;
        }
        if !s.state.role[i].fluid_phase() {
            continue;
        }
        s.state.x[i] += 0.3 * dp * rnd();
        if dim == 3 {
            s.state.y[i] += 0.3 * dp * rnd();
        }
        s.state.z[i] += 0.3 * dp * rnd();
        s.state.vx[i] = 0.5 * rnd() as f32;
        if dim == 3 {
            s.state.vy[i] = 0.5 * rnd() as f32;
        }
        s.state.vz[i] = 0.5 * rnd() as f32;
    }
    s
}

/// Per particle: (ax, ay, az, drho/dt, max mu) and the sums of the terms' absolute values (the
/// scale of the f32 rounding), and the neighbour count.
fn direct(s: &Solver, diffusion: &str) -> Vec<([f64; 5], [f64; 4], u32)> {
    let st = &s.state;
    let h = s.kernel.h;
    let (c0, alpha, delta, g, rho0) = (s.c0 as f64, 0.1, 0.1, 9.81, 1000.0);
    let nu = NU;
    let eta2 = 0.01 * h * h;
    let n = st.len();
    // The positions as the pair loop sees them: f32 relative to the grid's corner (their
    // rounding, 1e-8 m here, is the state's design and tested in state.rs; near the edge of the
    // support it moves F by up to 1e-5 relative, more than the loop's own rounding).
    let lo = s.grid.lo;
    let pos = |i: usize| -> [f64; 3] {
        [
            (st.x[i] - lo[0]) as f32 as f64,
            (st.y[i] - lo[1]) as f32 as f64,
            (st.z[i] - lo[2]) as f32 as f64,
        ]
    };
    (0..n)
        .map(|a| {
            let mut sum = [0.0; 5];
            let mut abs = [0.0; 4];
            let mut count = 0;
            let role = st.role[a];
            // Buffers: the open boundary sets their fields; the pair loop computes nothing.
            if role.fluid_phase() && !role.is_fluid() {
                return (sum, abs, count);
            }
            let pa = s.pressure(st.rho[a]) as f64;
            let rho_a = st.rho[a];
            for b in 0..n {
                if b == a {
                    continue;
                }
                let (ra, rb) = (pos(a), pos(b));
                let d = [ra[0] - rb[0], ra[1] - rb[1], ra[2] - rb[2]];
                let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                if r2 >= 4.0 * h * h {
                    continue;
                }
                let fluid_b = st.role[b].fluid_phase();
                if role.is_solid() && !fluid_b {
                    // Solid particles only meet the fluid phase.
                    continue;
                }
                count += 1;
                let dv = [
                    (st.vx[a] - st.vx[b]) as f64,
                    (st.vy[a] - st.vy[b]) as f64,
                    (st.vz[a] - st.vz[b]) as f64,
                ];
                let f = s.kernel.f(r2.sqrt());
                let (mb, rho_b) = (st.mass[b] as f64, st.rho[b]);
                let pb = s.pressure(st.rho[b]) as f64;
                let vr = dv[0] * d[0] + dv[1] * d[1] + dv[2] * d[2];
                let cont = mb * vr * f;
                sum[3] += cont;
                abs[3] += cont.abs();
                if role == Role::Wall {
                    continue;
                }
                let mu = if vr < 0.0 { h * vr / (r2 + eta2) } else { 0.0 };
                let pi_ab = -alpha * c0 * mu / (0.5 * (rho_a + rho_b));
                let k = -mb * ((pa + pb) / (rho_a * rho_b) + pi_ab) * f;
                // Lo and Shao (2002): 4 nu m_b r . grad W / ((rho_a + rho_b) (r^2 + eta^2)) v_ab.
                let lam = 4.0 * nu * mb * f * r2 / ((rho_a + rho_b) * (r2 + eta2));
                for c in 0..3 {
                    sum[c] += k * d[c] + lam * dv[c];
                    abs[c] += (k * d[c]).abs() + (lam * dv[c]).abs();
                }
                sum[4] = f64::max(sum[4], -mu);
                // Diffusion between fluid-phase particles; no gravity on a body particle's sum
                // (its body's weight is the body's business).
                if role.is_fluid() && fluid_b && diffusion != "none" {
                    let mut drho = rho_a - rho_b;
                    if diffusion == "fourtakas" {
                        // rho^H_a - rho^H_b = rho0 g (z_b - z_a) / c0^2.
                        drho -= rho0 * g * (-d[2]) / (c0 * c0);
                    }
                    let t = 2.0 * delta * h * c0 * drho * f * r2 / (r2 + eta2) * mb / rho_b;
                    sum[3] += t;
                    abs[3] += t.abs();
                }
            }
            if st.is_fluid(a) {
                sum[2] -= g;
            }
            (sum, abs, count)
        })
        .collect()
}

fn compare(dim: u8, diffusion: &str) {
    let mut s = scrambled(dim, diffusion);
    s.evaluate();
    let want = direct(&s, diffusion);
    // Largest absolute term sum of each component over the scene.
    let top: [f64; 4] = std::array::from_fn(|c| want.iter().map(|w| w.1[c]).fold(0.0, f64::max));
    let mut worst = 0.0f64;
    for (i, (sum, abs, count)) in want.iter().enumerate() {
        let k = s.grid.rank[i] as usize;
        let got = s.work.out[k];
        assert_eq!(
            s.work.neighbours[k] as u32, *count,
            "{dim}D particle {i}: neighbours"
        );
        // f32 sums of ~100 terms: rounding of a few 1e-7 of the terms' absolute sum; 1e-5 of it
        // leaves room for the pair loop's mean inverse density in the viscosity (1e-6 relative
        // of that term). Near the edge of the support F ~ (1 - q/2)^3 loses digits to the
        // difference 1 - q/2 (f32: 6e-8 absolute), which bounds its error by 1e-7 of the
        // largest terms, not by the particle's own (small) ones: the second part.
        for c in 0..4 {
            let tol = 1e-5 * abs[c] + 1e-7 * top[c];
            let err = (got[c] as f64 - sum[c]).abs();
            worst = worst.max(err / tol);
            assert!(
                err <= tol,
                "{dim}D {diffusion} particle {i} component {c}: {} vs {} (terms {})",
                got[c],
                sum[c],
                abs[c]
            );
        }
        assert!(
            (got[4] as f64 - sum[4]).abs() <= 1e-5 * sum[4].max(1.0),
            "{dim}D particle {i}: max mu {} vs {}",
            got[4],
            sum[4]
        );
    }
    eprintln!("{dim}D {diffusion}: worst error {worst:.2} of the tolerance");
}

#[test]
fn pair_loop_equals_direct_sum_3d() {
    compare(3, "fourtakas");
}

#[test]
fn pair_loop_equals_direct_sum_2d() {
    compare(2, "fourtakas");
    compare(2, "molteni_colagrossi");
    compare(2, "none");
}

/// The laminar term is nu times the SPH Laplacian of the velocity (Morris et al. 1997; Lo and
/// Shao 2002): in a 2D block of still water (uniform density, so no pressure term; alpha 0, no
/// gravity) given vx = a (z - zc)^2 and vz = b (x - xc)^2, every particle two supports inside
/// the block accelerates by 2 nu (a, b), the Laplacian of that field, times the kernel's own
/// factor for eta: the continuum sum of the operator, -pi int_0^2h F r^5 / (r^2 + eta^2) dr,
/// which is 1 without eta (int F z^2 dA = -int W dA = -1) and here is found by quadrature.
/// The lattice is the only other error: its sums match the continuum's to well under 1 % at h /
/// dp = 2.1 (measured: within 0.1 %).
#[test]
fn laminar_term_is_nu_times_the_laplacian() {
    let nu = 0.001;
    let text = format!(
        "version = 1\nname = \"laplacian\"\ndimension = 2\n[resolution]\ndp = 0.01\n\
                coefh = 1.5\n[fluid]\nc0 = 20.0\nalpha = 0.0\nnu = {nu}\ngravity = 0.0\n\
                density_diffusion = \"none\"\n[domain]\nx = [0.0, 0.3]\nz = [-0.3, 0.05]\n\
                [time]\nend = 1.0\n"
    );
    let case = case(&text);
    let mut s = Solver::new(&case, &particles(&case)).unwrap();
    let (xc, zc, a, b) = (0.15, -0.15, 3.0, -2.0);
    for i in 0..s.state.len() {
        s.state.rho[i] = 1000.0;
        s.state.vx[i] = (a * (s.state.z[i] - zc).powi(2)) as f32;
        s.state.vz[i] = (b * (s.state.x[i] - xc).powi(2)) as f32;
    }
    s.evaluate();
    let h = s.kernel.h;
    let eta2 = 0.01 * h * h;
    // Midpoint rule over [0, 2h]: F is smooth there, 20 000 points are exact to 1e-8.
    let steps = 20_000;
    let dr = 2.0 * h / steps as f64;
    let factor = -std::f64::consts::PI
        * (0..steps)
            .map(|k| {
                let r = (k as f64 + 0.5) * dr;
                s.kernel.f(r) * r.powi(5) / (r * r + eta2) * dr
            })
            .sum::<f64>();
    assert!(factor > 0.9 && factor < 1.0, "eta's factor {factor}");
    let want = [2.0 * nu * a * factor, 2.0 * nu * b * factor];
    let mut checked = 0;
    let mut worst = 0.0f64;
    for i in 0..s.state.len() {
        let (x, z) = (s.state.x[i], s.state.z[i]);
        if x < 4.0 * h || x > 0.3 - 4.0 * h || z < -0.3 + 4.0 * h || z > -4.0 * h {
            continue;
        }
        let o = s.work.out[s.grid.rank[i] as usize];
        for (got, want) in [(o[0] as f64, want[0]), (o[2] as f64, want[1])] {
            let err = (got - want).abs() / want.abs();
            worst = worst.max(err);
            assert!(
                err < 0.01,
                "particle {i} at ({x}, {z}): {got} against {want}"
            );
        }
        checked += 1;
    }
    assert!(checked > 100, "{checked} particles inside");
    eprintln!(
        "eta's factor {factor:.4}; worst relative error {worst:.2e} over {checked} particles"
    );
}
