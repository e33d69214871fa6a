//! Open boundaries (effects/open_boundary.rs): a uniform current through an open 2D flume.

mod common;

use common::{case, current_text};
use flume_schema::Case;
use sph::effects;
use sph::roles::Role;
use sph::solver::Solver;

fn count(s: &Solver, r: Role) -> usize {
    s.state.role.iter().filter(|&&x| x == r).count()
}

#[test]
fn a_uniform_current_flows_through_the_open_flume_and_the_mass_balances() {
    // 4 s: the water crosses the flume 2.7 times, and a surface disturbance from either end
    // (sqrt(g d) = 1.7 m/s against and with the current) crosses it at least twice.
    let (u0, end, dp) = (1.0, 4.0, 0.02);
    let c = case(&current_text(1.5, dp, u0, end));
    let p = common::particles(&c);
    let dir = std::env::temp_dir();
    let mut s = Solver::new(&c, &p).unwrap();
    let mut fx = effects::assemble(&c, &s, &dir).unwrap();
    let fluid0 = count(&s, Role::Fluid);
    let (inlet0, outlet0) = (count(&s, Role::InletBuffer), count(&s, Role::OutletBuffer));
    let h = c.h();
    // The count's mean over each 0.1 s: the inlet's columns (15 particles, 1.5 % of the fluid)
    // turn fluid all at once every dp / U0 = 0.02 s, the outlet takes particles one by one as
    // they arrive, so the count at one step jumps by up to a column.
    let (mut worst_count, mut window, mut sum, mut spent) = (0.0f64, 0.1, 0.0, 0.0);
    sph::on_pool(|| {
        while s.time < end {
            let dt = s.advance(&mut fx).unwrap_or_else(|b| panic!("{b}"));
            sum += count(&s, Role::Fluid) as f64 * dt;
            spent += dt;
            if s.time >= window {
                worst_count = worst_count.max((sum / spent / fluid0 as f64 - 1.0).abs());
                (window, sum, spent) = (window + 0.1, 0.0, 0.0);
            }
        }
    });
    assert!(worst_count < 0.01, "fluid count off by {worst_count}");
    // The inlet's column is renewed one for one, and the outlet's keeps its size within a
    // column of 15.
    assert_eq!(count(&s, Role::InletBuffer), inlet0);
    let outlet1 = count(&s, Role::OutletBuffer) as f64;
    assert!(
        (outlet1 - outlet0 as f64).abs() <= 15.0,
        "{outlet0} -> {outlet1}"
    );
    // Velocity within 2 % of U0 over the flume between the buffers, outside the bottom's
    // kernel (a free-slip wall: no boundary layer) and the surface's.
    let st = &s.state;
    let (x_in, x_out) = (0.1, 1.4);
    let (mut worst_u, mut worst_w, mut n) = (0.0f64, 0.0f64, 0);
    for i in 0..st.len() {
        let (x, z) = (st.x[i], st.z[i]);
        if st.role[i] != Role::Fluid || x < x_in || x > x_out || z < -0.3 + 2.0 * h || z > -dp {
            continue;
        }
        worst_u = worst_u.max((st.vx[i] as f64 - u0).abs() / u0);
        worst_w = worst_w.max((st.vz[i] as f64).abs() / u0);
        n += 1;
    }
    eprintln!(
        "uniform current: count off by {worst_count:.4} (0.1 s means), |u - U0| / U0 up to {worst_u:.4}, |w| / U0 up to {worst_w:.4} over {n} particles"
    );
    assert!(n > 200, "{n} particles measured");
    assert!(worst_u < 0.02, "|u - U0| / U0 up to {worst_u}");
    assert!(worst_w < 0.02, "|w| / U0 up to {worst_w}");
    // The mass balance: every row of mass.csv, exactly (equal masses summed in f64).
    let tables = fx[0].tables();
    let t = &tables[0];
    assert_eq!(t.file, "mass.csv");
    let col = |name: &str| t.header.iter().position(|h| h == name).unwrap();
    let (imb, fm, min) = (col("imbalance_kg"), col("fluid_mass_kg"), col("mass_in_kg"));
    assert!(t.rows.len() >= 80, "{} rows", t.rows.len());
    for r in t.rows {
        assert_eq!(
            r[imb], 0.0,
            "imbalance at t = {}: {} of {}",
            r[0], r[imb], r[fm]
        );
    }
    // What came in: 2.7 flume lengths of water, U0 rho depth per second.
    let last = t.rows.last().unwrap();
    let expected = u0 * c.fluid.rho0 * 0.3 * last[0];
    assert!(
        (last[min] / expected - 1.0).abs() < 0.02,
        "{} kg in against {expected}",
        last[min]
    );
    let totals = fx[0].totals();
    let total = |k: &str| totals.iter().find(|(n, _)| n == k).unwrap().1.clone();
    assert_eq!(total("open_lost"), "0");
    assert_eq!(total("open_created"), total("open_entered"));
}

#[test]
fn open_boundaries_with_dbc_walls_or_a_short_buffer_are_refused() {
    let ok = current_text(1.5, 0.02, 1.0, 1.0);
    let refuse = |text: String, what: &str| {
        let e = Case::from_str_at(&text, std::path::Path::new("c.toml"))
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains(what), "{e}");
    };
    refuse(
        ok.replace("method = \"mdbc\"\nfree_slip = [\"bottom\"]\n", ""),
        "walls.method",
    );
    refuse(
        ok.replace("[inlet]\nlength = 0.1", "[inlet]\nlength = 0.05"),
        "inlet.length",
    );
    refuse(
        ok.replace("[outlet]\nlength = 0.1", "[outlet]\nlength = 0.05"),
        "outlet.length",
    );
}

/// A 2D wave-current flume: depth 0.5 m, a wave of 0.8 s (intrinsic; lambda 1 m, kd = 3.1) and
/// height `height` on the current u0, inlet and outlet 0.05 m, free-slip bottom, an elevation
/// gauge at `gauge_x` and the outlet 0.5 m beyond it (FLUME_BEYOND). No relaxation zone: with U0
/// above the wave's group velocity nothing the outlet reflects can travel back upstream, but the
/// outlet's buffer, which lets the water out at U0, reaches upstream of itself as the outlet zone
/// of the shipped flumes does (docs/validation.md, "What the outlet zone does to the wave"): the
/// gauge one wavelength from the inlet read 0.912, 0.973 and 0.984 H/2 with the outlet 0.3, 0.5
/// and 0.8 m beyond it at dp 0.0133 m, and 0.897, 0.947, 0.962 at dp 0.01 m (2026-12-24). The
/// finer dp's lower reading is coefh 1.0's: out of the outlet's reach (half a wavelength, the
/// outlet 1 m beyond) dp 0.0133 and 0.01 m read 0.992 and 0.973 at coefh 1.0, dp 0.01 and 0.0075
/// m at coefh 1.33 0.999 and 1.006, and halving the CFL number (FLUME_CFL, default 0.2) does
/// not change it (docs/solver.md, "Waves").
fn wave_text(dp: f64, coefh: f64, height: f64, u0: f64, end: f64, gauge_x: f64) -> String {
    let length = gauge_x + env_or("FLUME_BEYOND", 0.5) + 0.05;
    let cfl = env_or("FLUME_CFL", 0.2);
    format!(
        "version = 1\nname = \"wave2d\"\ndimension = 2\n[resolution]\ndp = {dp}\ncoefh = {coefh}\n\
         [fluid]\nc0 = 25.0\nalpha = 0.01\n[domain]\nx = [0.0, {length}]\nz = [-0.5, 0.15]\n\
         [time]\nend = {end}\ncfl = {cfl}\n[output]\ngauge_interval = 0.005\n\
         [walls]\nsides = [\"bottom\"]\nmethod = \"mdbc\"\nfree_slip = [\"bottom\"]\n\
         [wave]\nperiod = 0.8\nheight = {height}\ndispersion = \"finite\"\n\
         [current]\nu0 = {u0}\n[inlet]\nlength = 0.05\n[outlet]\nlength = 0.05\n\
         [[gauge]]\nname = \"one\"\nkind = \"elevation\"\nx = {gauge_x}\n"
    )
}

/// The first harmonic of the elevation at `fraction` of a wavelength from the inlet's plane, over
/// `periods` encounter periods after the front has passed it, against H/2; and the mean level.
fn wave_at(dp: f64, coefh: f64, fraction: f64, periods: f64) -> (f64, f64, (f64, f64)) {
    let (height, u0) = (0.04, 1.0);
    let probe = case(&wave_text(dp, coefh, height, u0, 1.0, 1.0));
    let wave = wavegen::generate(&probe).unwrap().wave.unwrap();
    let lambda = 2.0 * std::f64::consts::PI / wave.kappa;
    let x_in = effects::open_boundary::planes(&probe, dp)[0].unwrap();
    let f_enc = 1.0 / wave.period_enc();
    // The front reaches the gauge at U0 + c_g (deep water: c / 2) and the amplitude there
    // builds up over the next periods (the wave starts at full height in the buffer at t = 0):
    // the window starts three periods after it. A reflection from the outlet cannot come back:
    // U0 is above c_g.
    let c_g = 0.5 * wave.omega / wave.kappa;
    assert!(u0 > c_g);
    let start = fraction * lambda / (u0 + c_g) + 3.0 / f_enc;
    let end = start + periods / f_enc;
    let c = case(&wave_text(
        dp,
        coefh,
        height,
        u0,
        end,
        x_in + fraction * lambda,
    ));
    let dir = tempfile::tempdir().unwrap();
    common::write_inlet_grid(&c, dir.path());
    let fx = common::run_scene(&c, &common::particles(&c), dir.path(), end);
    let (_, rows) = common::table_of(&fx, "gauges.csv");
    let (t, eta): (Vec<f64>, Vec<f64>) = rows.iter().map(|r| (r[0], r[1])).unzip();
    if std::env::var("FLUME_DUMP").is_ok() {
        for r in rows.iter().step_by(4) {
            eprintln!(
                "{:.4} {:.5} {:.5}",
                r[0],
                r[1],
                wave.eta(x_in + fraction * lambda, r[0])
            );
        }
    }
    let zeros = vec![0.0; t.len()];
    let transient = motion::analysis::Transient::Time(start);
    let a = motion::analysis::analyse("gauge", &t, &eta, &zeros, f_enc, transient).unwrap();
    let ratio = a.heave.amplitude[0] / (0.5 * height);
    eprintln!(
        "wave at {fraction} wavelength ({:.3} m from the inlet), dp {dp}, coefh {coefh}, H/dp {:.1}: first harmonic {:.4} m = {ratio:.3} H/2, mean {:.4} m, over {} periods from {start:.2} s",
        fraction * lambda,
        height / dp,
        a.heave.amplitude[0],
        a.heave.mean,
        a.periods
    );
    // The still lattice's surface (the gauge's S = 1/2 lies dp / 2 over its top row: the rows
    // z0 + (k + 1/2) dp up to z = 0) and the wave's set-up M / U0 (the test's assertion).
    let depth = -c.domain.z[0];
    let rows = (depth / dp - 0.5 + 1e-9).floor() + 1.0;
    let still = -depth + rows * dp;
    let amp = 0.5 * height;
    let setup = amp * amp * wave.omega / (2.0 * (wave.kappa * depth).tanh() * u0);
    (ratio, a.heave.mean, (still, setup))
}

/// The CI target: one wavelength from the inlet the first harmonic within 10 % of H/2 at
/// a coarse dp (0.0133 m, H/dp = 3, coefh 1.0): measured 0.973 H/2 (2026-12-24), the wave
/// entering at 0.998 (the test below). With the outlet 0.3 m beyond the gauge it read 0.912, the
/// outlet's reach taken for the resolution's loss (wave_text); before the inlet's rows were
/// stretched, 0.959 there, from a wave that entered at 1.054 H/2; the inlet's earliest rule, a
/// new particle n dp behind each one that turned fluid, made 0.81 and overshot the paper's case 3
/// by half its height (docs/solver.md). FLUME_DP, FLUME_COEFH, FLUME_FRACTION (of a wavelength)
/// and FLUME_BEYOND (m) choose the resolution, the gauge and the outlet's distance from it.
#[test]
fn the_wave_keeps_its_height_over_one_wavelength() {
    let (dp, coefh) = (env_or("FLUME_DP", 0.0133), env_or("FLUME_COEFH", 1.0));
    let (ratio, mean, rest) = wave_at(dp, coefh, env_or("FLUME_FRACTION", 1.0), 4.0);
    assert!((ratio - 1.0).abs() < 0.10, "first harmonic {ratio} H/2");
    // The mean level: the still lattice's surface plus the wave's set-up. The inflow carries the
    // wave's Stokes transport M = (H/2)^2 omega / (2 tanh kd) on top of U0 d, and the outlet
    // buffer lets out U0 times its depth, so the level downstream rises by M / U0 (1.6 mm
    // here). Within dp / 2 (measured 0.9 mm over it at dp 0.0133 m, 2026-12-24): the surface of
    // a coarse lattice of particles settles to within a fraction of a row.
    assert!(
        (mean - rest.0 - rest.1).abs() < 0.5 * dp,
        "mean level {mean} m, still surface {} m, set-up {} m",
        rest.0,
        rest.1
    );
}

fn env_or(name: &str, default: f64) -> f64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// The inlet's column carries the field's surface into the domain: inside the buffer (a gauge
/// halfway along it) the first harmonic of the elevation is the field's H/2. The rows are
/// stretched over the water's depth (effects/open_boundary.rs); rows fixed at the lattice's
/// heights, each emitting while its centre lay under eta, made the surface a staircase of
/// whole rows: here 1.054 H/2, its mean 5.7 mm under the still lattice's surface (2026-12-24).
/// Within 2 %: the gauge's own error on a
/// lattice (its S = 1/2 level between samples dp / 4 apart) and the buffer's column, dp / sigma
/// apart along x, that the gauge's kernel sees as 7 to 14 particles across. FLUME_DP chooses
/// the resolution.
#[test]
fn the_inlet_buffer_carries_the_fields_surface() {
    let dp = env_or("FLUME_DP", 0.0133);
    let (ratio, mean, rest) = wave_at(dp, 1.0, -0.025, 4.0);
    assert!(
        (ratio - 1.0).abs() < 0.02,
        "first harmonic in the buffer {ratio} H/2"
    );
    // The field's mean level is the still one (the set-up builds downstream of the plane).
    assert!(
        (mean - rest.0).abs() < 0.25 * dp,
        "mean level in the buffer {mean} m, still surface {} m",
        rest.0
    );
}
