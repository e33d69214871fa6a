//! The elevation gauge against a still tank and a linear standing wave; the velocity gauge
//! against the standing wave's velocity field.

mod common;

use common::*;
use sph::effects::gauges::Gauges;
use sph::solver::Solver;

const G: f64 = 9.81;

fn tank(width: f64, depth: f64, dp: f64, c0: f64) -> flume_schema::Case {
    tank_with(width, depth, dp, c0, "")
}

/// The tank with more gauges (TOML tables).
fn tank_with(width: f64, depth: f64, dp: f64, c0: f64, gauges: &str) -> flume_schema::Case {
    case(&format!(
        "version = 1\nname = \"tank\"\ndimension = 2\n[resolution]\ndp = {dp}\ncoefh = 1.2\n\
         [fluid]\nc0 = {c0}\nalpha = 0.01\n[domain]\nx = [0.0, {width}]\nz = [-{depth}, 0.06]\n\
         [time]\nend = 1.0\n[walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\n\
         [[gauge]]\nname = \"mid\"\nkind = \"elevation\"\nx = {}\n{gauges}",
        0.5 * width
    ))
}

#[test]
fn a_still_tank_reads_its_level_within_a_tenth_of_dp() {
    let dp = 0.01;
    let case = tank(0.4, 0.2, dp, 15.0);
    let mut s = Solver::new(&case, &particles(&case)).unwrap();
    let gauges = Gauges::new(&case, dp);
    // The lattice's surface is z = 0 (the top layer at -dp/2), at once and once settled.
    for x in [0.1, 0.2, 0.3] {
        let eta = gauges.elevation(&s, x, 0.0);
        assert!(eta.abs() < 0.1 * dp, "t = 0, x = {x}: eta = {eta:.5} m");
    }
    // A droplet above the surface, beyond the kernel's reach, does not move the reading (the
    // old gauge jumped to its top).
    let mut wet = particles(&case);
    let j = (0..wet.len())
        .find(|&j| wet.kind[j] == flume_schema::particles::ParticleKind::Fluid)
        .unwrap();
    wet.push(
        [0.2, 0.0, 0.045],
        [0.0; 3],
        wet.density[j],
        wet.mass[j],
        wet.kind[j],
        wet.body[j],
        [0.0; 3],
        [0.2, 0.0, 0.045],
    );
    let with_drop = Solver::new(&case, &wet).unwrap();
    let eta = gauges.elevation(&with_drop, 0.2, 0.0);
    assert!(
        eta.abs() < 0.1 * dp,
        "with a droplet above: eta = {eta:.5} m"
    );
    run_until(&mut s, 0.5, |_| {});
    for x in [0.1, 0.2, 0.3] {
        let eta = gauges.elevation(&s, x, 0.0);
        assert!(eta.abs() < 0.1 * dp, "t = 0.5 s, x = {x}: eta = {eta:.5} m");
    }
    // A dry gauge reads nothing.
    assert!(gauges.elevation(&s, 2.0, 0.0).is_nan());
}

#[test]
fn a_linear_standing_wave_rises_and_falls_as_theory_says() {
    // The second mode of a 0.5 m tank, 0.25 m deep: k = 2 pi / L, antinode at mid-tank. Started
    // flat, at the phase where the surface crosses zero, with the linear velocity field
    //   u = -a w sin(kx) cosh(k(z + D)) / sinh(kD),  w = a w cos(kx) sinh(k(z + D)) / sinh(kD),
    // so that the hydrostatic start is exact and eta(L/2, t) = -a sin(w t).
    let (l, d, dp, a) = (0.5, 0.25, 0.005, 0.008);
    let k = 2.0 * std::f64::consts::PI / l;
    let omega = (G * k * (k * d).tanh()).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    // Velocity gauges where u peaks (x = L/8: sin kx = 0.71, cos kx = 0.71) at two depths.
    let probes = [(0.0625, -0.05), (0.0625, -0.15)];
    let extra: String = probes
        .iter()
        .enumerate()
        .map(|(k, (x, z))| {
            format!("[[gauge]]\nname = \"v{k}\"\nkind = \"velocity\"\nx = {x}\nz = {z}\n")
        })
        .collect();
    let case = tank_with(l, d, dp, 16.0, &extra);
    let mut p = particles(&case);
    for i in 0..p.len() {
        if p.kind[i] != flume_schema::particles::ParticleKind::Fluid {
            continue;
        }
        let [x, _, z] = p.position[i];
        let f = a * omega / (k * d).sinh();
        p.velocity[i] = [
            -f * (k * x).sin() * (k * (z + d)).cosh(),
            0.0,
            f * (k * x).cos() * (k * (z + d)).sinh(),
        ];
    }
    let mut s = Solver::new(&case, &p).unwrap();
    let gauges = Gauges::new(&case, dp);
    // The velocity gauges at the start read the field they were given: the Shepard sum of a
    // smooth field is within O(h^2 k^2) of it (kh = 0.1: about 1 %); bound 3 % of the orbital
    // speed a omega.
    let f = a * omega / (k * d).sinh();
    let row = gauges.sample(&s);
    assert_eq!(gauges.header.len(), row.len());
    for (j, (x, z)) in probes.iter().enumerate() {
        let col = |name: &str| gauges.header.iter().position(|h| h == name).unwrap();
        let u = row[col(&format!("v{j}_u_m_s"))];
        let w = row[col(&format!("v{j}_w_m_s"))];
        let (ut, wt) = (
            -f * (k * x).sin() * (k * (z + d)).cosh(),
            f * (k * x).cos() * (k * (z + d)).sinh(),
        );
        assert!(
            (u - ut).abs() < 0.03 * a * omega && (w - wt).abs() < 0.03 * a * omega,
            "probe {j}: (u, w) = ({u:.5}, {w:.5}) m/s, theory ({ut:.5}, {wt:.5})"
        );
    }
    let (mut worst, mut next) = (0.0f64, 0.0);
    let (mut low, mut low_t) = (f64::INFINITY, 0.0);
    run_until(&mut s, period, |s| {
        if s.time >= next {
            next += period / 40.0;
            let eta = gauges.elevation(s, 0.5 * l, 0.0);
            let theory = -a * (omega * s.time).sin();
            worst = worst.max((eta - theory).abs());
            if eta < low {
                (low, low_t) = (eta, s.time);
            }
        }
    });
    // Measured (dp = 0.005 m, 2026-12-16): at most 0.49 mm (6 % of a) off over a whole period,
    // the trough 4.9 % short of -a at T/4 to 1e-4 s. Bounds: within 12 % of the amplitude
    // everywhere (second-order terms are k a = 10 % of it, the viscous decay over a period a few
    // %, the gauge itself dp / 10 = 6 %), the trough within 10 % of -a, at T/4 within 5 % of T.
    assert!(
        worst < 0.12 * a,
        "off linear theory by {worst:.5} m (a = {a} m)"
    );
    assert!((low + a).abs() < 0.1 * a, "trough {low:.5} m");
    assert!(
        (low_t - 0.25 * period).abs() < 0.05 * period,
        "trough at {low_t:.4} s, theory {:.4} s",
        0.25 * period
    );
}
