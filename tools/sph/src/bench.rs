//! The solver benchmark: a dam break (a water column in a closed box, DBC or mDBC walls with the
//! layers a kernel support needs), in 3D or in its 2D section, run for a fixed number of steps at
//! several coefh, printing particles, neighbours per fluid particle, steps, wall time,
//! particle-steps per second and the breakdown of the step. Run it alone on the machine (`make
//! bench`).

use crate::plan::{SPEED_HEADER, Speed, read_speeds};
use crate::solver::Solver;
use anyhow::Result;
use flume_schema::Case;
use std::path::Path;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// 3 (the 3D dam break) or 2 (its x-z section, for 2D cases' plans).
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(2..=3))]
    pub dimension: u8,
    /// Particle spacing [m]; by default 0.0102 in 3D and 0.0016 in 2D, about 179 000 and
    /// 82 000 particles at coefh 1.0 (the 2D flume at dp 0.01 m has 105 000 to 182 000).
    #[arg(long)]
    pub dp: Option<f64>,
    /// Steps per coefh (after 2 warm-up steps).
    #[arg(long, default_value_t = 40)]
    pub steps: u64,
    /// The coefh values to run.
    #[arg(long, value_delimiter = ',', default_value = "0.8,1.0,1.2,1.5")]
    pub coefh: Vec<f64>,
    /// The walls' boundary condition: dbc, or mdbc (ghost nodes, mdbc.rs).
    #[arg(long, default_value = "dbc", value_parser = ["dbc", "mdbc"])]
    pub walls: String,
    /// Keep the measured speeds in this CSV for `sph plan` (this dimension's and walls' rows
    /// replaced, the others kept): walls, coefh, particles, particle_steps_per_s,
    /// bytes_per_particle (peak resident memory over the particles), date, dimension.
    #[arg(long, value_name = "FILE")]
    pub save: Option<std::path::PathBuf>,
}

/// The benchmark scene: a 1.0 x 0.5 x 0.5 m box with a 0.5 x 0.5 x 0.4 m column at x = 0, or
/// its x-z section in 2D.
pub fn case(dimension: u8, dp: f64, coefh: f64, walls: &str) -> Result<Case> {
    let (y, block, sides) = if dimension == 2 {
        (
            "",
            "min = [0.0, 0.0]\nmax = [0.5, 0.4]",
            "\"bottom\", \"x_min\", \"x_max\"",
        )
    } else {
        (
            "y = [0.0, 0.5]\n",
            "min = [0.0, 0.0, 0.0]\nmax = [0.5, 0.5, 0.4]",
            "\"bottom\", \"x_min\", \"x_max\", \"y_min\", \"y_max\"",
        )
    };
    let text = format!(
        "version = 1\nname = \"bench_dambreak{dimension}d\"\ndimension = {dimension}\n[resolution]\ndp = {dp}\ncoefh = {coefh}\n\
         [fluid]\nc0 = 40.0\nalpha = 0.01\n[domain]\nx = [0.0, 1.0]\n{y}z = [0.0, 0.5]\nstill_water = false\n\
         [[fluid_block]]\n{block}\n[time]\nend = 1.0\n\
         [walls]\nsides = [{sides}]\nmethod = \"{walls}\"\n"
    );
    Ok(Case::from_str_at(&text, Path::new("bench.toml"))?)
}

pub fn run(args: &BenchArgs) -> Result<()> {
    let dp = args
        .dp
        .unwrap_or(if args.dimension == 2 { 0.0016 } else { 0.0102 });
    println!(
        "sph bench: {}D dam break, Symplectic + Wendland, {} walls, Fourtakas diffusion, {} threads, {} steps each",
        args.dimension,
        args.walls.to_uppercase().replace("MDBC", "mDBC"),
        rayon::current_num_threads(),
        args.steps
    );
    println!(
        "{:>6} {:>10} {:>11} {:>6} {:>9} {:>16} {:>9} {:>9} {:>9} {:>9} {:>9}",
        "coefh",
        "particles",
        "nb_fluid",
        "steps",
        "wall_s",
        "particle_steps/s",
        "nlist_%",
        "forces_%",
        "mdbc_%",
        "integr_%",
        "checks_%"
    );
    let mut measured: Vec<Speed> = Vec::new();
    for &coefh in &args.coefh {
        let case = case(args.dimension, dp, coefh, &args.walls)?;
        let scene = gencase::scene::build(&case, &[])?;
        let mut solver = Solver::new(&case, &scene.particles)?;
        for _ in 0..2 {
            solver
                .advance(&mut [])
                .map_err(|b| anyhow::anyhow!("{b}"))?;
        }
        solver.timers = Default::default();
        let n = solver.state.len();
        let t = Instant::now();
        for _ in 0..args.steps {
            solver
                .advance(&mut [])
                .map_err(|b| anyhow::anyhow!("{b}"))?;
        }
        let wall = t.elapsed().as_secs_f64();
        let share = |name: &str| {
            solver
                .timers
                .breakdown()
                .iter()
                .find(|b| b.0 == name)
                .map_or(0.0, |b| 100.0 * b.2)
        };
        println!(
            "{:>6.2} {:>10} {:>11.1} {:>6} {:>9.3} {:>16.4e} {:>9.1} {:>9.1} {:>9.1} {:>9.1} {:>9.1}",
            coefh,
            n,
            solver.mean_neighbours(),
            args.steps,
            wall,
            n as f64 * args.steps as f64 / wall,
            share("neighbour_list"),
            share("interactions"),
            share("boundary_mdbc"),
            share("integration"),
            share("checks")
        );
        let rss = crate::timing::peak_rss_bytes().unwrap_or(f64::NAN);
        measured.push(Speed {
            walls: args.walls.clone(),
            coefh,
            particles: n,
            particle_steps_per_s: n as f64 * args.steps as f64 / wall,
            bytes_per_particle: rss / n as f64,
            date: crate::timing::today(),
            dimension: args.dimension,
            threads: Some(rayon::current_num_threads()),
        });
    }
    if let Some(path) = &args.save {
        save(path, measured)?;
        println!("sph bench: speeds kept in {}", path.display());
    }
    Ok(())
}

/// Rewrites the speed file with the rows of `rows`' dimension and walls replaced by them, the
/// others kept (a file of an older header read as plan::read_speeds reads it, and rewritten in
/// today's).
pub fn save(path: &Path, rows: Vec<Speed>) -> Result<()> {
    use anyhow::Context;
    let mut kept: Vec<Speed> = Vec::new();
    if path.exists() {
        kept = read_speeds(path).with_context(|| {
            format!(
                "{}: not a speed file of sph bench (its columns are {}); move it away",
                path.display(),
                SPEED_HEADER.join(",")
            )
        })?;
        kept.retain(|k| {
            !rows
                .iter()
                .any(|r| r.dimension == k.dimension && r.walls == k.walls)
        });
    }
    kept.extend(rows);
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    flume_schema::atomic::write_atomic(path, |w| {
        writeln!(w, "{}", SPEED_HEADER.join(","))?;
        for k in &kept {
            writeln!(w, "{}", k.cells().join(","))?;
        }
        Ok(())
    })
    .with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::speed_at;

    #[test]
    fn a_2d_bench_keeps_the_3d_rows_of_an_older_speed_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("machine.csv");
        // A file of the header before the 2D bench: its rows are 3D, their threads unknown.
        std::fs::write(
            &path,
            "walls,coefh,particles,particle_steps_per_s,bytes_per_particle,date\n\
             mdbc,1.5,160000,300000.0,1100.0,2026-12-17\n",
        )
        .unwrap();
        let row = |ps: f64| Speed {
            walls: "mdbc".into(),
            coefh: 1.5,
            particles: 100_000,
            particle_steps_per_s: ps,
            bytes_per_particle: 600.0,
            date: "2026-12-24".into(),
            dimension: 2,
            threads: Some(2),
        };
        save(&path, vec![row(2.0e6)]).unwrap();
        let s = read_speeds(&path).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(speed_at(&s, 3, "mdbc", 1.5), Some((3.0e5, 1100.0)));
        assert_eq!(speed_at(&s, 2, "mdbc", 1.5), Some((2.0e6, 600.0)));
        assert_eq!((s[0].dimension, s[0].threads), (3, None));
        assert_eq!(s[1], row(2.0e6));
        // Again: the 2D rows replaced, the 3D ones kept.
        save(&path, vec![row(2.5e6)]).unwrap();
        let s = read_speeds(&path).unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!(speed_at(&s, 2, "mdbc", 1.5), Some((2.5e6, 600.0)));
        assert_eq!(speed_at(&s, 3, "mdbc", 1.5), Some((3.0e5, 1100.0)));
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with(&SPEED_HEADER.join(",")), "{text}");
        // Not a speed file: refused, and left as it was.
        let other = dir.path().join("other.csv");
        std::fs::write(&other, "a,b\n1,2\n").unwrap();
        let e = save(&other, vec![row(1.0)]).unwrap_err();
        assert!(format!("{e:#}").contains("not a speed file"), "{e:#}");
        assert_eq!(std::fs::read_to_string(&other).unwrap(), "a,b\n1,2\n");
    }

    #[test]
    fn the_2d_bench_scene_is_the_3d_ones_section() {
        let (c2, c3) = (
            case(2, 0.02, 1.0, "mdbc").unwrap(),
            case(3, 0.02, 1.0, "mdbc").unwrap(),
        );
        assert_eq!((c2.dimension, c3.dimension), (2, 3));
        let fluid = |c: &Case| {
            gencase::scene::build(c, &[])
                .unwrap()
                .particles
                .count(flume_schema::particles::ParticleKind::Fluid)
        };
        // The same column: the 3D one is 0.5 m deep in y, 25 sections of dp 0.02 m.
        assert_eq!(fluid(&c3), 25 * fluid(&c2));
    }
}
