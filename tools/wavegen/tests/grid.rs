//! The inlet grid of every shipped wave case satisfies, on the grid itself (finite differences of
//! the stored samples), the linearised kinematic and dynamic free-surface conditions, continuity
//! and periodicity in t; and the encounter frequencies are those of the paper.

use flume_schema::inlet::InletGrid;
use flume_schema::{Case, reference};
use std::path::Path;
use wavegen::theory::LinearWave;

fn case(name: &str) -> Case {
    Case::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../cases")
            .join(name),
    )
    .unwrap()
}

const WAVE_CASES: [&str; 8] = [
    "case1.toml",
    "case2.toml",
    "case3.toml",
    "case4.toml",
    "case5.toml",
    "flume2d_case2.toml",
    "flume2d_case3.toml",
    "flume2d_case4.toml",
];

/// Central differences on the grid have a relative truncation error (k delta)^2 / 6 for a
/// sinusoid of wavenumber k sampled at spacing delta: with 128 samples per period that is
/// (2 pi / 128)^2 / 6 = 4e-4 in time, and (kappa dx)^2 / 6 <= 1.1e-3 in x for the shipped cases
/// (kappa <= 4.02 1/m, dx <= 0.02 m). The table's omega and kappa also disagree with the
/// dispersion relation by up to 0.03 %, which enters the dynamic condition. 5e-3 bounds these
/// with margin and is still 20 times smaller than any sign or factor-of-omega mistake.
const TOL: f64 = 5e-3;

struct Fd<'a> {
    g: &'a InletGrid,
    j0: usize,
}

impl Fd<'_> {
    fn new(g: &InletGrid) -> Fd<'_> {
        let j0 =
            g.z.iter()
                .position(|&z| z == 0.0)
                .expect("z = 0 is a grid node");
        Fd { g, j0 }
    }
    fn dt_eta(&self, k: usize, i: usize) -> f64 {
        let (n, g) = (self.g.nt, self.g);
        (g.eta[g.idx_eta((k + 1) % n, i)] - g.eta[g.idx_eta((k + n - 1) % n, i)]) / (2.0 * g.dt())
    }
    fn dx_eta(&self, k: usize, i: usize) -> f64 {
        let g = self.g;
        (g.eta[g.idx_eta(k, i + 1)] - g.eta[g.idx_eta(k, i - 1)]) / (g.x[i + 1] - g.x[i - 1])
    }
    fn dt(&self, f: &[f64], k: usize, i: usize, j: usize) -> f64 {
        let (n, g) = (self.g.nt, self.g);
        (f[g.idx((k + 1) % n, i, j)] - f[g.idx((k + n - 1) % n, i, j)]) / (2.0 * g.dt())
    }
    fn dx(&self, f: &[f64], k: usize, i: usize, j: usize) -> f64 {
        let g = self.g;
        (f[g.idx(k, i + 1, j)] - f[g.idx(k, i - 1, j)]) / (g.x[i + 1] - g.x[i - 1])
    }
    fn dz(&self, f: &[f64], k: usize, i: usize, j: usize) -> f64 {
        let g = self.g;
        (f[g.idx(k, i, j + 1)] - f[g.idx(k, i, j - 1)]) / (g.z[j + 1] - g.z[j - 1])
    }
}

fn wave_and_grid(c: &Case) -> (LinearWave, InletGrid) {
    let out = wavegen::generate(c).unwrap();
    (out.wave.unwrap(), out.grid.unwrap())
}

#[test]
fn grid_satisfies_free_surface_conditions_and_continuity() {
    for name in WAVE_CASES {
        let c = case(name);
        let (wv, g) = wave_and_grid(&c);
        let fd = Fd::new(&g);
        let u0 = c.current_u0();
        let grav = c.fluid.gravity;
        let vel = wv.amplitude * wv.omega; // orbital velocity scale
        let (mut kin, mut dynm, mut cont) = (0.0f64, 0.0f64, 0.0f64);
        for k in 0..g.nt {
            for i in 1..g.nx() - 1 {
                let j = fd.j0;
                // Kinematic: eta_t + U0 eta_x = w at z = 0. Scale: a omega.
                let r = fd.dt_eta(k, i) + u0 * fd.dx_eta(k, i) - g.w[g.idx(k, i, j)];
                kin = kin.max(r.abs() / vel);
                // Dynamic, x-derivative of phi'_t + U0 phi'_x + g eta = 0 (the grid has velocities,
                // not the potential): u'_t + U0 u'_x + g eta_x = 0 at z = 0. Scale: g kappa a.
                let r = fd.dt(&g.u, k, i, j) + u0 * fd.dx(&g.u, k, i, j) + grav * fd.dx_eta(k, i);
                dynm = dynm.max(r.abs() / (grav * wv.kappa * wv.amplitude));
                // Continuity u_x + w_z = 0 through the water column. Scale: kappa a omega.
                for j in 1..g.nz() - 1 {
                    let r = fd.dx(&g.u, k, i, j) + fd.dz(&g.w, k, i, j);
                    cont = cont.max(r.abs() / (wv.kappa * vel));
                }
            }
        }
        assert!(kin < TOL, "{name}: kinematic residual {kin:.2e}");
        assert!(dynm < TOL, "{name}: dynamic residual {dynm:.2e}");
        assert!(cont < TOL, "{name}: continuity residual {cont:.2e}");
    }
}

#[test]
fn grid_is_one_encounter_period_and_periodic() {
    for name in WAVE_CASES {
        let c = case(name);
        let (wv, g) = wave_and_grid(&c);
        assert!((g.period - wv.period_enc()).abs() < 1e-12);
        // Sample nt (t = T) would equal sample 0: check against the theory at t = T.
        for i in 0..g.nx() {
            let x = g.x[i];
            assert!((wv.eta(x, g.period) - g.eta[g.idx_eta(0, i)]).abs() < 1e-12);
            for j in 0..g.nz() {
                let n = g.idx(0, i, j);
                assert!((wv.u(x, g.z[j], g.period) - g.u[n]).abs() < 1e-12);
                assert!((wv.w(x, g.z[j], g.period) - g.w[n]).abs() < 1e-12);
            }
        }
        // Interpolation is periodic and close to the theory between samples.
        let (x, z) = (g.x[g.nx() / 2], -0.05);
        for s in 0..50 {
            let t = s as f64 * 0.0371;
            let (u, w) = g.velocity_at(x, z, t).unwrap();
            let (u2, w2) = g.velocity_at(x, z, t + 3.0 * g.period).unwrap();
            assert!((u - u2).abs() < 1e-9 && (w - w2).abs() < 1e-9);
            // Linear interpolation error <= (pi / nt)^2 / 2 of the amplitude, plus the z step.
            let amp = wv.amplitude * wv.omega;
            assert!(
                (u - wv.u(x, z, t)).abs() < 2e-3 * amp + 1e-12,
                "{name}: u interp"
            );
            assert!(
                (w - wv.w(x, z, t)).abs() < 2e-3 * amp + 1e-12,
                "{name}: w interp"
            );
            assert!((g.eta_at(x, t).unwrap() - wv.eta(x, t)).abs() < 2e-3 * wv.amplitude);
        }
        // The grid covers the inlet buffer and the water column.
        let inlet = c.inlet.as_ref().unwrap();
        assert!(g.x[0] <= c.domain.x[0] && g.x[g.nx() - 1] >= c.domain.x[0] + inlet.length);
        assert_eq!(g.z[0], c.domain.z[0]);
        assert!(g.z[g.nz() - 1] >= wv.amplitude);
    }
}

#[test]
fn encounter_frequencies_are_those_of_the_paper() {
    // f_ENC = f_GEN + U0 / lambda from Table 2, and as rounded in the issue (1.228 ... 3.242 Hz).
    let expected = [1.228, 1.407, 1.597, 2.234, 3.242];
    for row in reference::wave_cases().unwrap() {
        let c = case(&format!("case{}.toml", row.case));
        let wv = wave_and_grid(&c).0;
        let f_enc = wv.omega_enc / (2.0 * std::f64::consts::PI);
        let lambda = 2.0 * std::f64::consts::PI / row.kappa;
        let f_table = row.omega_gen / (2.0 * std::f64::consts::PI) + row.towing_speed / lambda;
        assert!((f_enc - f_table).abs() < 1e-12, "case {}", row.case);
        assert!(
            (f_enc - expected[row.case as usize - 1]).abs() < 6e-4,
            "case {}: {f_enc}",
            row.case
        );
    }
}

#[test]
fn finite_depth_grid_meets_the_bottom_condition() {
    // flume2d_case4 with the finite-depth theory at the flume's own depth: w(-d) = 0 exactly.
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../cases/flume2d_case4.toml"),
    )
    .unwrap()
    .replace(
        "depth = 4.25\ndispersion = \"deep\"",
        "dispersion = \"finite\"",
    )
    .replace("omega_gen = 5.026\n", "");
    let c = Case::from_str_at(&text, Path::new("finite.toml")).unwrap();
    let (wv, g) = wave_and_grid(&c);
    assert_eq!(wv.depth, -c.domain.z[0]);
    for k in 0..g.nt {
        for i in 0..g.nx() {
            assert!(g.w[g.idx(k, i, 0)].abs() < 1e-12);
        }
    }
    let fd = Fd::new(&g);
    let r = fd.dt_eta(5, 3) + c.current_u0() * fd.dx_eta(5, 3) - g.w[g.idx(5, 3, fd.j0)];
    assert!(r.abs() < TOL * wv.amplitude * wv.omega);
}
