//! Periodic y and the symmetry plane (y_images.rs) against scenes that hold the images as real
//! particles: a periodic tank against three copies of it side by side (the middle one has every
//! neighbour the seam would give it), and a half tank on the symmetry plane against the whole
//! tank, mirrored. Same accelerations, density rates, wall densities (mDBC's ghost sums go through
//! the images too) and neighbour counts; after a step, the same positions and velocities, a
//! particle that crossed the seam wrapped.

mod common;

use common::*;
use flume_schema::particles::{ParticleKind, ParticleSet};
use sph::solver::Solver;

const DP: f64 = 0.01;

/// A small linear congruential generator: the same scene on every run.
fn rng() -> impl FnMut() -> f64 {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    move || {
        seed = seed
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// A 3D tank, x [0, 0.12], z [-0.08, 0.04], mDBC walls on `sides` (free slip on the bottom), y
/// as given, with `extra` case lines.
fn tank(y: [f64; 2], sides: &str, extra: &str) -> flume_schema::Case {
    case(&format!(
        "version = 1\nname = \"images\"\ndimension = 3\n{extra}[resolution]\ndp = {DP}\ncoefh = 1.0\n\
         [fluid]\nc0 = 20.0\nalpha = 0.1\ndensity_diffusion = \"fourtakas\"\n[domain]\n\
         x = [0.0, 0.12]\ny = [{}, {}]\nz = [-0.08, 0.04]\n[time]\nend = 1.0\n\
         [walls]\nsides = [{sides}]\nmethod = \"mdbc\"\nfree_slip = [\"bottom\"]\n",
        y[0], y[1]
    ))
}

/// Jitters the fluid by up to 0.3 dp (y kept in [y0, y1) with `wrap`, above y0 otherwise) and
/// gives it random velocities and densities an f32 holds, so that every term is non-zero.
fn scramble(p: &mut ParticleSet, y: [f64; 2], wrap: bool) {
    let mut rnd = rng();
    for i in 0..p.len() {
        if p.kind[i] != ParticleKind::Fluid {
            continue;
        }
        let r = &mut p.position[i];
        r[0] += 0.3 * DP * rnd();
        r[1] += 0.3 * DP * rnd();
        r[2] += 0.3 * DP * rnd();
        if wrap {
            r[1] = y[0] + (r[1] - y[0]).rem_euclid(y[1] - y[0]);
        } else {
            r[1] = r[1].max(y[0] + 0.05 * DP);
        }
        p.velocity[i] = [0.5 * rnd(), 0.5 * rnd(), 0.5 * rnd()];
        p.density[i] = (1000.0 + 8.0 * rnd().abs() as f32) as f64;
    }
}

/// `p` followed by each of `copies`, particle by particle transformed (y and vy, normal and
/// surface point).
fn with_copies(p: &ParticleSet, copies: &[(f64, f64)]) -> ParticleSet {
    let mut out = p.clone();
    for &(sy, oy) in copies {
        for i in 0..p.len() {
            let t = |v: [f64; 3], o: f64| [v[0], sy * v[1] + o, v[2]];
            out.push(
                t(p.position[i], oy),
                t(p.velocity[i], 0.0),
                p.density[i],
                p.mass[i],
                p.kind[i],
                p.body[i],
                t(p.normal[i], 0.0),
                t(p.surface[i], oy),
            );
        }
    }
    out
}

/// Each id's index in the state (the solver reorders its particles).
fn by_id(s: &Solver) -> Vec<usize> {
    let mut k = vec![usize::MAX; s.state.len()];
    for (i, &id) in s.state.id.iter().enumerate() {
        k[id as usize] = i;
    }
    k
}

/// Particle i of `a` against particle i of `b` (by id): pair-loop results, density, neighbours.
fn same_sums(a: &Solver, b: &Solver, what: &str) {
    let (ka, kb) = (by_id(a), by_id(b));
    let n = a.state.len();
    let top: [f64; 4] = std::array::from_fn(|c| {
        (0..n)
            .map(|i| (a.work.out[a.grid.rank[ka[i]] as usize][c] as f64).abs())
            .fold(0.0, f64::max)
    });
    let mut worst = 0.0f64;
    let mut off_by_one = 0;
    for id in 0..n {
        let (i, j) = (ka[id], kb[id]);
        let (ra, rb) = (a.grid.rank[i] as usize, b.grid.rank[j] as usize);
        // The positions are rounded to f32 from two grid corners (1e-8 m apart): a neighbour
        // that lies within that of the support's edge may count in one and not the other (its
        // terms are zero there). A seam or plane that lost its images would lose dozens.
        let (na, nb) = (a.work.neighbours[ra] as i32, b.work.neighbours[rb] as i32);
        assert!(
            (na - nb).abs() <= 1,
            "{what}: particle {id} ({:?}) has {na} neighbours, {nb} in the reference",
            a.state.role[i]
        );
        off_by_one += usize::from(na != nb);
        let (oa, ob) = (a.work.out[ra], b.work.out[rb]);
        for c in 0..4 {
            // The same terms summed in another order (the images' candidates come after the
            // box's own), on positions rounded to f32 from another grid corner: a few 1e-7 of
            // the largest sums.
            let err = (oa[c] - ob[c]).abs() as f64 / top[c];
            worst = worst.max(err);
            assert!(
                err < 1e-5,
                "{what}: particle {id} ({:?}) component {c}: {} vs {}",
                a.state.role[i],
                oa[c],
                ob[c]
            );
        }
        let drho = (a.state.rho[i] - b.state.rho[j]).abs();
        assert!(drho < 1e-3, "{what}: particle {id} density off by {drho}");
    }
    eprintln!(
        "{what}: worst difference {worst:.2e} of the largest sum, {off_by_one} of {n} particles one neighbour off"
    );
    assert!(
        off_by_one <= 3,
        "{what}: {off_by_one} particles a neighbour off"
    );
}

#[test]
fn periodic_y_sums_as_three_copies_side_by_side() {
    let y = [0.0, 0.12];
    let c = tank(y, "\"bottom\", \"x_min\", \"x_max\"", "periodic_y = true\n");
    let mut p = particles(&c);
    scramble(&mut p, y, true);
    let l = y[1] - y[0];
    // One fluid particle on its way over the seam.
    let k = (0..p.len())
        .filter(|&i| p.kind[i] == ParticleKind::Fluid)
        .max_by(|&a, &b| p.position[a][1].total_cmp(&p.position[b][1]))
        .unwrap();
    p.position[k][1] = y[1] - 1e-6;
    p.velocity[k] = [0.0, 1.0, 0.0];
    let reference = with_copies(&p, &[(1.0, -l), (1.0, l)]);
    let rc = tank([y[0] - l, y[1] + l], "\"bottom\", \"x_min\", \"x_max\"", "");
    let mut a = Solver::new(&c, &p).unwrap();
    let mut b = Solver::new(&rc, &reference).unwrap();
    a.evaluate();
    b.evaluate();
    same_sums(&a, &b, "periodic, start");
    // One step: the particle crosses and comes back in at y0 with its velocity, and the middle
    // copy of the reference moves as the periodic scene.
    a.advance(&mut []).unwrap();
    b.advance(&mut []).unwrap();
    let (ka, kb) = (by_id(&a), by_id(&b));
    let mut worst = [0.0f64; 2];
    for id in 0..p.len() {
        let (i, j) = (ka[id], kb[id]);
        let dy = (b.state.y[j] - a.state.y[i]).rem_euclid(l);
        let dy = dy.min(l - dy);
        let dr = (a.state.x[i] - b.state.x[j])
            .abs()
            .max(dy)
            .max((a.state.z[i] - b.state.z[j]).abs());
        let dv = [
            a.state.vx[i] - b.state.vx[j],
            a.state.vy[i] - b.state.vy[j],
            a.state.vz[i] - b.state.vz[j],
        ]
        .map(|v| v.abs() as f64)
        .into_iter()
        .fold(0.0, f64::max);
        worst = [worst[0].max(dr), worst[1].max(dv)];
        assert!(a.state.y[i] >= y[0] - 1e-12 && a.state.y[i] < y[1] || a.state.role[i].is_solid());
    }
    let (i, j) = (ka[k], kb[k]);
    assert!(b.state.y[j] >= y[1], "the reference's particle crossed");
    assert!(a.state.y[i] < y[0] + DP, "wrapped to {}", a.state.y[i]);
    assert!((a.state.vy[i] - b.state.vy[j]).abs() < 1e-5);
    // One step of dt ~ 1e-4 s at a few m/s^2: positions to 1e-12 m, velocities to the f32
    // rounding of the accelerations (1e-5 of their largest, 1e-3 m/s^2 here) times dt.
    eprintln!(
        "after a step: positions within {:.1e} m, velocities within {:.1e} m/s",
        worst[0], worst[1]
    );
    assert!(worst[0] < 1e-9 && worst[1] < 1e-5, "{worst:?}");
    a.evaluate();
    b.evaluate();
    same_sums(&a, &b, "periodic, after a step");
}

#[test]
fn the_symmetry_plane_sums_as_the_mirrored_whole() {
    let y = [0.0, 0.06];
    let half = tank(
        y,
        "\"bottom\", \"x_min\", \"x_max\", \"y_max\"",
        "symmetry_y0 = true\n",
    );
    let mut p = particles(&half);
    scramble(&mut p, y, false);
    let whole = tank(
        [-y[1], y[1]],
        "\"bottom\", \"x_min\", \"x_max\", \"y_min\", \"y_max\"",
        "",
    );
    let q = with_copies(&p, &[(-1.0, 0.0)]);
    let mut a = Solver::new(&half, &p).unwrap();
    let mut b = Solver::new(&whole, &q).unwrap();
    a.evaluate();
    b.evaluate();
    same_sums(&a, &b, "symmetry, start");
    a.advance(&mut []).unwrap();
    b.advance(&mut []).unwrap();
    a.evaluate();
    b.evaluate();
    same_sums(&a, &b, "symmetry, after a step");
}

#[test]
fn a_channel_between_two_mirrors_sums_as_the_mirrored_periodic_whole() {
    // The y >= 0 half with mirrors at y = 0 and y = W (symmetry_y0 + mirror_y_max, the near
    // field's sides) is the scene made of it and its mirror image, periodic over [-W, W].
    let y = [0.0, 0.08];
    let half = tank(
        y,
        "\"bottom\", \"x_min\", \"x_max\"",
        "symmetry_y0 = true\nmirror_y_max = true\n",
    );
    let mut p = particles(&half);
    scramble(&mut p, y, false);
    // Keep the fluid below y = W too, and send one particle over it.
    for i in 0..p.len() {
        if p.kind[i] == ParticleKind::Fluid {
            p.position[i][1] = p.position[i][1].min(y[1] - 0.05 * DP);
        }
    }
    let k = (0..p.len())
        .filter(|&i| p.kind[i] == ParticleKind::Fluid)
        .max_by(|&a, &b| p.position[a][1].total_cmp(&p.position[b][1]))
        .unwrap();
    p.position[k][1] = y[1] - 1e-6;
    p.velocity[k] = [0.0, 1.0, 0.0];
    let whole = tank(
        [-y[1], y[1]],
        "\"bottom\", \"x_min\", \"x_max\"",
        "periodic_y = true\n",
    );
    let q = with_copies(&p, &[(-1.0, 0.0)]);
    let mut a = Solver::new(&half, &p).unwrap();
    let mut b = Solver::new(&whole, &q).unwrap();
    a.evaluate();
    b.evaluate();
    same_sums(&a, &b, "two mirrors, start");
    a.advance(&mut []).unwrap();
    b.advance(&mut []).unwrap();
    // The particle that crossed y = W is back inside, its vy turned, as its image came in.
    let (ka, kb) = (by_id(&a), by_id(&b));
    let (i, j) = (ka[k], kb[k]);
    assert!(a.state.y[i] <= y[1], "put back to {}", a.state.y[i]);
    // In the reference the particle went over y = W and came in at -W as its mirror copy
    // went the other way: the half sees the reference's particle mirrored into y >= 0.
    let yb = b.state.y[j];
    let (seen, vb) = if yb < 0.0 {
        (-yb, -b.state.vy[j])
    } else {
        (yb, b.state.vy[j])
    };
    assert!(
        (a.state.y[i] - seen).abs() < 1e-9,
        "{} vs {seen}",
        a.state.y[i]
    );
    assert!((a.state.vy[i] - vb).abs() < 1e-5);
    // The reference's particle and its mirror copy changed sides: swap their ids, so that the
    // sums compare the one in y >= 0 with the half's.
    if yb < 0.0 {
        let j2 = kb[p.len() + k];
        b.state.id.swap(j, j2);
    }
    a.evaluate();
    b.evaluate();
    same_sums(&a, &b, "two mirrors, after a step");
}

/// A 3D dam break, column [0, 0.08] x [-0.05, 0.05] x [0, 0.12] m in a tank 0.25 x 0.1 x 0.15 m
/// (mDBC walls), whole or as its y >= 0 half on the symmetry plane; a pressure gauge on the far
/// wall at y = 0 (on the plane), and the front.
fn dam_break(half: bool) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let dp = 0.01;
    let (y0, ymin, sym) = if half {
        (0.0, "", "symmetry_y0 = true\n")
    } else {
        (-0.05, "\"y_min\", ", "")
    };
    let text = format!(
        "version = 1\nname = \"db3\"\ndimension = 3\n{sym}[resolution]\ndp = {dp}\ncoefh = 1.0\n\
         [fluid]\nc0 = 22.0\nalpha = 0.02\ndensity_diffusion = \"fourtakas\"\n[domain]\n\
         x = [0.0, 0.25]\ny = [{y0}, 0.05]\nz = [0.0, 0.15]\nstill_water = false\n\
         [[fluid_block]]\nmin = [0.0, {y0}, 0.0]\nmax = [0.08, 0.05, 0.12]\n[time]\nend = 1.0\n\
         [output]\ngauge_interval = 0.01\n\
         [walls]\nsides = [\"bottom\", \"x_min\", \"x_max\", {ymin}\"y_max\"]\nmethod = \"mdbc\"\n\
         [[gauge]]\nname = \"wall\"\nkind = \"pressure\"\nx = 0.24\ny = 0.0\nz = 0.02\n\
         [[gauge]]\nname = \"front\"\nkind = \"front\"\nx = 0.0\n"
    );
    let c = case(&text);
    let fx = run_scene(&c, &particles(&c), std::path::Path::new("."), 0.3);
    let (_, rows) = table_of(&fx, "gauges.csv");
    let col = |k: usize| rows.iter().map(|r| r[k]).collect::<Vec<f64>>();
    (col(0), col(1), col(2))
}

#[test]
fn a_dam_break_on_the_symmetry_plane_runs_as_the_whole() {
    let (t, p_whole, f_whole) = dam_break(false);
    let (t_half, p_half, f_half) = dam_break(true);
    assert_eq!(t.len(), t_half.len());
    let p_peak = p_whole.iter().copied().fold(0.0, f64::max);
    let (mut dp_worst, mut df_worst) = (0.0f64, 0.0f64);
    for k in 0..t.len() {
        df_worst = df_worst.max((f_whole[k] - f_half[k]).abs() / f_whole[k].max(0.1));
        let (a, b) = (p_whole[k], p_half[k]);
        if a.is_finite() || b.is_finite() {
            dp_worst = dp_worst.max((a - b).abs() / p_peak);
        }
    }
    eprintln!(
        "dam break whole vs half: front within {:.3} %, wall pressure within {:.3} % of its peak {p_peak:.0} Pa",
        100.0 * df_worst,
        100.0 * dp_worst
    );
    // The bound: 1 %.
    assert!(df_worst < 0.01 && dp_worst < 0.01);
}

/// A 3D box 0.2 x 0.12 x 0.12 m of relative density 0.5 (Archimedes draft 0.06 m, CG on the
/// still level), free in heave and released 0.02 m high in a tank 0.5 x 0.32 x 0.2 m deep (mDBC;
/// the half-width a whole number of dp, so that the whole's lattice is symmetric about y = 0),
/// whole or as its y >= 0 half with the whole box's mass: its CG height over 0.4 s.
fn floating_box(half: bool) -> (Vec<f64>, Vec<f64>) {
    let dir = tempfile::tempdir().unwrap();
    let body = "dof = [\"heave\"]\nposition = [0.0, 0.0, 0.02]\n";
    let (text, stl) = box_in_3d_tank(dir.path(), half, 1.0, body);
    let c = case(&text);
    let fx = run_scene(&c, &particles_with_body(&c, &stl), dir.path(), 0.4);
    let (header, rows) = table_of(&fx, "body_box.csv");
    let k = header.iter().position(|h| h == "z_m").unwrap();
    rows.iter().map(|r| (r[0], r[k])).unzip()
}

#[test]
fn a_floating_box_on_the_symmetry_plane_heaves_as_the_whole() {
    let (t, whole) = floating_box(false);
    let (t_half, half) = floating_box(true);
    let fall = whole[0] - whole.iter().copied().fold(f64::MAX, f64::min);
    assert!(fall > 0.005, "the box heaves ({fall} m)");
    // The two runs' time steps differ in their last bits, so their samples fall at slightly
    // different times: the half's series is read at the whole's by linear interpolation.
    let at = |tq: f64| {
        let k = t_half
            .partition_point(|&x| x < tq)
            .clamp(1, t_half.len() - 1);
        let (t0, t1) = (t_half[k - 1], t_half[k]);
        half[k - 1] + (half[k] - half[k - 1]) * (tq - t0) / (t1 - t0)
    };
    let worst = t
        .iter()
        .zip(&whole)
        .filter(|(tq, _)| **tq <= *t_half.last().unwrap())
        .map(|(&tq, z)| (z - at(tq)).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "floating box whole vs half: heave within {worst:.2e} m ({:.3} % of its {fall:.4} m fall)",
        100.0 * worst / fall
    );
    // The bound: 1 %.
    assert!(worst < 0.01 * fall);
}
