//! The solver benchmark: a 3D dam break (a water column in a closed box, DBC or mDBC walls with
//! the layers a kernel support needs) run for a fixed number of steps at several coefh, printing
//! particles, neighbours per fluid particle, steps, wall time, particle-steps per second and the
//! breakdown of the step. Run it alone on the machine (`make bench`).

use crate::solver::Solver;
use anyhow::Result;
use flume_schema::Case;
use std::path::Path;
use std::time::Instant;

#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    /// Particle spacing [m]; 0.0102 gives about 170 000 particles at coefh 1.0.
    #[arg(long, default_value_t = 0.0102)]
    pub dp: f64,
    /// Steps per coefh (after 2 warm-up steps).
    #[arg(long, default_value_t = 40)]
    pub steps: u64,
    /// The coefh values to run.
    #[arg(long, value_delimiter = ',', default_value = "1.0,1.2,1.5")]
    pub coefh: Vec<f64>,
    /// The walls' boundary condition: dbc, or mdbc (ghost nodes, mdbc.rs).
    #[arg(long, default_value = "dbc", value_parser = ["dbc", "mdbc"])]
    pub walls: String,
    /// Keep the measured speeds in this CSV for `sph plan` (this walls' rows replaced, the
    /// others kept): walls, coefh, particles, particle_steps_per_s, bytes_per_particle (peak
    /// resident memory over the particles), date.
    #[arg(long, value_name = "FILE")]
    pub save: Option<std::path::PathBuf>,
}

/// The benchmark scene: a 1.0 x 0.5 x 0.5 m box with a 0.5 x 0.5 x 0.4 m column at x = 0.
pub fn case(dp: f64, coefh: f64, walls: &str) -> Result<Case> {
    let text = format!(
        "version = 1\nname = \"bench_dambreak3d\"\ndimension = 3\n[resolution]\ndp = {dp}\ncoefh = {coefh}\n\
         [fluid]\nc0 = 40.0\nalpha = 0.01\n[domain]\nx = [0.0, 1.0]\ny = [0.0, 0.5]\nz = [0.0, 0.5]\nstill_water = false\n\
         [[fluid_block]]\nmin = [0.0, 0.0, 0.0]\nmax = [0.5, 0.5, 0.4]\n[time]\nend = 1.0\n\
         [walls]\nsides = [\"bottom\", \"x_min\", \"x_max\", \"y_min\", \"y_max\"]\nmethod = \"{walls}\"\n"
    );
    Ok(Case::from_str_at(&text, Path::new("bench.toml"))?)
}

pub fn run(args: &BenchArgs) -> Result<()> {
    println!(
        "sph bench: 3D dam break, Symplectic + Wendland, {} walls, Fourtakas diffusion, {} threads, {} steps each",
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
    let mut measured: Vec<Vec<String>> = Vec::new();
    for &coefh in &args.coefh {
        let case = case(args.dp, coefh, &args.walls)?;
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
        measured.push(vec![
            args.walls.clone(),
            format!("{coefh}"),
            n.to_string(),
            format!("{:.1}", n as f64 * args.steps as f64 / wall),
            format!("{:.1}", rss / n as f64),
            crate::timing::today(),
        ]);
    }
    if let Some(path) = &args.save {
        save(path, &args.walls, measured)?;
        println!("sph bench: speeds kept in {}", path.display());
    }
    Ok(())
}

const SAVE_HEADER: &str = "walls,coefh,particles,particle_steps_per_s,bytes_per_particle,date";

/// Rewrites the speed file with this walls' rows replaced.
fn save(path: &Path, walls: &str, rows: Vec<Vec<String>>) -> Result<()> {
    use anyhow::Context;
    let mut kept: Vec<String> = Vec::new();
    if path.exists() {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let mut lines = text.lines();
        if lines.next() != Some(SAVE_HEADER) {
            anyhow::bail!(
                "{}: not a speed file of sph bench (its header is not {SAVE_HEADER:?}); move it away",
                path.display()
            );
        }
        kept.extend(
            lines
                .filter(|l| l.split(',').next() != Some(walls))
                .map(str::to_string),
        );
    }
    kept.extend(rows.iter().map(|r| r.join(",")));
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    flume_schema::atomic::write_atomic(path, |w| {
        writeln!(w, "{SAVE_HEADER}")?;
        for l in &kept {
            writeln!(w, "{l}")?;
        }
        Ok(())
    })
    .with_context(|| format!("writing {}", path.display()))
}
