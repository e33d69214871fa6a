//! Relaxation zones (effects/relaxation.rs) as a wavemaker and an absorber: in a closed 2D tank of
//! still water, a zone at the x_min wall relaxing to the wave (peaked at its `from` end, on the
//! wall) makes the wave it relaxes to, and one at the x_max wall relaxing to the still water
//! (U0 = 0) takes it out again.

mod common;

use common::*;
use sph::solver::Solver;

#[test]
fn a_wave_zone_makes_its_wave_and_a_current_zone_absorbs_it() {
    // A 0.8 s, H 0.04 m wave (lambda 0.96 m, kd 2.0) in 0.3 m of water, dp 0.0133 m (H/dp 3):
    // made over [0, 0.6] m, measured 0.25 m past that zone, absorbed over [1.3, 2.0] m.
    let text = "version = 1\nname = \"wavezone\"\ndimension = 2\n[resolution]\ndp = 0.0133\ncoefh = 1.0\n\
        [fluid]\nc0 = 18.0\nalpha = 0.01\n[domain]\nx = [0.0, 2.0]\nz = [-0.3, 0.12]\n\
        [time]\nend = 3.2\n[output]\ngauge_interval = 0.005\n\
        [walls]\nsides = [\"bottom\", \"x_min\", \"x_max\"]\nmethod = \"mdbc\"\nfree_slip = [\"bottom\"]\n\
        [wave]\nperiod = 0.8\nheight = 0.04\ndispersion = \"finite\"\n\
        [[relaxation]]\nfrom = 0.0\nto = 0.6\ntarget = \"wave\"\npeak = \"from\"\n\
        [[relaxation]]\nfrom = 1.3\nto = 2.0\n\
        [[gauge]]\nname = \"made\"\nkind = \"elevation\"\nx = 0.85\n\
        [[gauge]]\nname = \"absorbed\"\nkind = \"elevation\"\nx = 1.85\n";
    let c = case(text);
    let wave = wavegen::generate(&c).unwrap().wave.unwrap();
    let dir = tempfile::tempdir().unwrap();
    let fx = run_scene(&c, &particles(&c), dir.path(), 3.2);
    assert!(
        fx.iter()
            .any(|e| e.name() == "relaxation(wave+current(theory);current)"),
        "the wave zone evaluates the theory (no grid in the run folder)"
    );
    let (_, rows) = table_of(&fx, "gauges.csv");
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let zeros = vec![0.0; t.len()];
    // From 1.2 s: the front (c_g 0.69 m/s) passed the gauge at 0.4 s; the wave reflected by the
    // absorber's remains could not come back before 3.2 s.
    let f_enc = 1.0 / wave.period_enc();
    let amp = |k: usize| {
        let eta: Vec<f64> = rows.iter().map(|r| r[k]).collect();
        let a = motion::analysis::analyse(
            "gauge",
            &t,
            &eta,
            &zeros,
            f_enc,
            motion::analysis::Transient::Time(1.2),
        )
        .unwrap();
        a.heave.amplitude[0] / 0.02
    };
    let (made, absorbed) = (amp(1), amp(2));
    eprintln!("wave zone: {made:.3} H/2 past the zone, {absorbed:.3} H/2 in the absorber");
    // Measured 0.920 H/2 over the last two periods, 0.019 in the absorber (2026-12-16); bound
    // 10 %, the flume's own.
    assert!((made - 1.0).abs() < 0.10, "made {made} H/2");
    assert!(absorbed < 0.2, "absorbed {absorbed} H/2");
}

#[test]
fn a_users_wave_field_must_cover_every_wave_zone() {
    // A flume with an inlet and a wave zone at [1.0, 1.5] m: wavegen's grid covers the inlet
    // only. With inlet.bin (wavegen's) the zone evaluates the same theory; with a user's
    // inlet.csv alone it is refused, since the theory would be another wave there.
    let text = "version = 1\nname = \"zones\"\ndimension = 2\n[resolution]\ndp = 0.02\ncoefh = 1.0\n\
        [fluid]\nc0 = 25.0\n[domain]\nx = [0.0, 2.0]\nz = [-0.5, 0.15]\n[time]\nend = 1.0\n\
        [walls]\nsides = [\"bottom\"]\nmethod = \"mdbc\"\n\
        [wave]\nperiod = 0.8\nheight = 0.04\ndispersion = \"finite\"\n[current]\nu0 = 1.0\n\
        [inlet]\nlength = 0.06\n[outlet]\nlength = 0.06\n\
        [[relaxation]]\nfrom = 1.0\nto = 1.5\ntarget = \"wave\"\npeak = \"from\"\n";
    let c = case(text);
    let grid = wavegen::generate(&c).unwrap().grid.unwrap();
    let s = Solver::new(&c, &particles(&c)).unwrap();
    let bin = tempfile::tempdir().unwrap();
    grid.write_bin(&bin.path().join("inlet.bin")).unwrap();
    let fx = sph::effects::assemble(&c, &s, bin.path()).unwrap();
    assert!(
        fx.iter()
            .any(|e| e.name() == "relaxation(wave+current(theory))")
    );
    let csv = tempfile::tempdir().unwrap();
    let mut f = std::fs::File::create(csv.path().join("inlet.csv")).unwrap();
    grid.write_csv(&mut f).unwrap();
    drop(f);
    let err = match sph::effects::assemble(&c, &s, csv.path()) {
        Ok(_) => panic!("a user's field short of the zone must be refused"),
        Err(e) => format!("{e:#}"),
    };
    assert!(
        err.contains("does not cover the relaxation zone [1, 1.5]"),
        "{err}"
    );
}

/// Under the Verlet integrator a zone relaxes at the rate it has under the Symplectic: what the
/// zone does to v at t reaches both of the leapfrog's interleaved chains of steps (reaching the
/// step's own only, every velocity would be relaxed every other step: half the rate). A lone,
/// light fluid particle at rest in a zone relaxing to a 0.5 m/s current: its vx step by step.
#[test]
fn a_zone_relaxes_at_its_rate_under_verlet_too() {
    let vx = |integrator: &str| {
        let text = format!(
            "version = 1\nname = \"relax\"\ndimension = 2\n[resolution]\ndp = 0.01\ncoefh = 1.0\n\
             [fluid]\nc0 = 20.0\nalpha = 0.0\n[domain]\nx = [0.0, 1.0]\nz = [-0.3, 0.1]\n\
             still_water = false\n[[fluid_block]]\nmin = [0.0, -0.3]\nmax = [0.02, -0.28]\n\
             [time]\nend = 1.0\nintegrator = \"{integrator}\"\n[current]\nu0 = 0.5\n\
             [[relaxation]]\nfrom = 0.2\nto = 0.8\nrate = 2000.0\n"
        );
        let c = case(&text);
        let mut p = flume_schema::particles::ParticleSet {
            dimension: 2,
            dp: c.resolution.dp,
            h: c.h(),
            ..Default::default()
        };
        let at = [0.5, 0.0, 0.0];
        p.push(
            at,
            [0.0; 3],
            1000.0,
            1e-9,
            flume_schema::particles::ParticleKind::Fluid,
            flume_schema::particles::NO_BODY,
            [0.0; 3],
            at,
        );
        let mut s = Solver::new(&c, &p).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let mut fx = sph::effects::assemble(&c, &s, dir.path()).unwrap();
        (0..400)
            .map(|_| {
                s.advance(&mut fx).unwrap_or_else(|b| panic!("{b}"));
                s.state.vx[0] as f64
            })
            .collect::<Vec<f64>>()
    };
    let (a, b) = (vx("symplectic"), vx("verlet"));
    let worst = a
        .iter()
        .zip(&b)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "relaxed to {:.4} / {:.4} m/s after 400 steps, worst difference {worst:.2e} m/s",
        a[399], b[399]
    );
    // Most of the way to the current (0.412 m/s on 2026-12-25) and the same to f32 rounding
    // (the same bits: with no force along x, both carry the relaxed velocity alone).
    assert!(a[399] > 0.25, "{}", a[399]);
    assert!(worst < 1e-5, "{worst}");
}
