//! wavegen: wave theory for the flume. From the case's wave (omega_GEN or period or frequency,
//! kappa or wavelength, H, depth) and current U0 it computes the encounter frequency and samples
//! the inlet fields eta(x, t), u(x, z, t), w(x, z, t) over one encounter period
//! (docs/wave_theory.md, docs/formats.md).

pub mod grid;
pub mod theory;

use anyhow::{Context, Result, bail};
use flume_schema::Case;
use flume_schema::csvio;
use flume_schema::inlet::InletGrid;
use std::path::{Path, PathBuf};
use theory::LinearWave;

/// wavegen: encounter frequency and inlet grid of a regular wave on a steady current.
///
/// Reads CASE.toml and writes DIR/wave.csv (one row: f_gen_hz, f_enc_hz, t_enc_s, omega_enc_rad_s,
/// kappa_1_m, lambda_m, wave_height_m, steepness, current_m_s, depth_m, ...) and, when the case has
/// an inlet, DIR/inlet.bin: eta(x,t), u(x,z,t), w(x,z,t) on a grid covering the inlet buffer over
/// exactly one encounter period (periodic in t), for the solver to interpolate. The waves and the
/// current travel towards +x; f_enc = f_gen + U0 / lambda with kappa unchanged.
///
/// Examples:
///   wavegen cases/case4.toml -o runs/case4
///   wavegen cases/case4.toml -o runs/case4 --csv      # also runs/case4/inlet.csv for plotting
///   wavegen --dump runs/case4/inlet.bin > inlet.csv   # any inlet.bin as CSV
#[derive(Debug, clap::Parser)]
#[command(version, about, long_about, verbatim_doc_comment)]
pub struct Args {
    /// Case file (TOML).
    #[arg(required_unless_present = "dump")]
    pub case: Option<PathBuf>,
    /// Output folder (created if missing).
    #[arg(short, long, default_value = ".")]
    pub output: PathBuf,
    /// Also write DIR/inlet.csv (columns t_s, x_m, z_m, u_m_s, w_m_s, eta_m).
    #[arg(long)]
    pub csv: bool,
    /// Override the case's particle spacing dp [m] (sets the grid spacing).
    #[arg(long)]
    pub dp: Option<f64>,
    /// Override the case's coefh.
    #[arg(long)]
    pub coefh: Option<f64>,
    /// Print an existing inlet grid (inlet.bin or inlet.csv) as CSV on standard output.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["case", "csv"])]
    pub dump: Option<PathBuf>,
}

/// What wavegen computed for one case.
#[derive(Debug, Clone)]
pub struct Output {
    pub wave: Option<LinearWave>,
    pub grid: Option<InletGrid>,
}

/// Computes the wave and, if the case has an inlet, its grid.
pub fn generate(case: &Case) -> Result<Output> {
    let wave = case
        .resolved_wave()
        .map(|w| LinearWave::new(&w, case.current_u0()));
    if wave.is_none() && case.current.is_none() {
        bail!(
            "{}: the case has neither a [wave] nor a [current]: nothing to generate",
            case.path.display()
        );
    }
    let grid = case
        .inlet
        .as_ref()
        .map(|_| grid::sample(case, wave.as_ref()));
    Ok(Output { wave, grid })
}

fn num(v: f64) -> String {
    format!("{v}")
}

/// The fields of wave.csv, in order. Wave fields are empty for a current-only case.
pub fn wave_record(case: &Case, out: &Output) -> Vec<(&'static str, String)> {
    let u0 = case.current_u0();
    let rw = case.resolved_wave();
    let pi2 = 2.0 * std::f64::consts::PI;
    let w = |f: &dyn Fn(&flume_schema::case::ResolvedWave, &LinearWave) -> f64| match (
        &rw, &out.wave,
    ) {
        (Some(r), Some(l)) => num(f(r, l)),
        _ => String::new(),
    };
    let g = out.grid.as_ref();
    vec![
        ("case", case.name.clone()),
        ("f_gen_hz", w(&|r, _| r.omega_gen / pi2)),
        ("f_enc_hz", w(&|_, l| l.omega_enc / pi2)),
        ("t_gen_s", w(&|r, _| pi2 / r.omega_gen)),
        ("t_enc_s", w(&|_, l| l.period_enc())),
        ("omega_gen_rad_s", w(&|r, _| r.omega_gen)),
        ("omega_enc_rad_s", w(&|_, l| l.omega_enc)),
        ("kappa_1_m", w(&|r, _| r.kappa)),
        ("lambda_m", w(&|r, _| r.lambda())),
        ("wave_height_m", w(&|r, _| r.height)),
        ("amplitude_m", w(&|r, _| r.amplitude())),
        ("steepness", w(&|r, _| r.steepness())),
        ("h_over_lambda", w(&|r, _| r.height / r.lambda())),
        ("current_m_s", num(u0)),
        ("depth_m", w(&|r, _| r.depth)),
        ("flume_depth_m", num(case.water_depth())),
        (
            "dispersion",
            rw.map(|r| r.dispersion.name().to_string())
                .unwrap_or_default(),
        ),
        ("phase_speed_m_s", w(&|r, _| r.omega_gen / r.kappa)),
        ("orbital_speed_m_s", w(&|r, _| r.orbital_speed())),
        ("bottom_w_ratio", w(&|_, l| l.w_ratio(-case.water_depth()))),
        (
            "particles_per_height",
            w(&|r, _| r.height / case.resolution.dp),
        ),
        ("grid_nt", g.map(|g| g.nt.to_string()).unwrap_or_default()),
        ("grid_nx", g.map(|g| g.nx().to_string()).unwrap_or_default()),
        ("grid_nz", g.map(|g| g.nz().to_string()).unwrap_or_default()),
    ]
}

fn dump(path: &Path) -> Result<()> {
    let grid = InletGrid::read(path)?;
    csvio::write_stdout(|w| grid.write_csv(w)).context("writing CSV to standard output")
}

pub fn run(args: &Args) -> Result<()> {
    if let Some(path) = &args.dump {
        return dump(path);
    }
    let case_path = args.case.as_ref().expect("clap requires a case");
    let case = Case::load(case_path)?.with_resolution(args.dp, args.coefh)?;
    let out = generate(&case)?;
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("creating {}", args.output.display()))?;

    let wave_csv = args.output.join("wave.csv");
    csvio::write_record(&wave_csv, &wave_record(&case, &out))
        .with_context(|| format!("writing {}", wave_csv.display()))?;
    if let Some(w) = &out.wave {
        let pi2 = 2.0 * std::f64::consts::PI;
        eprintln!(
            "wavegen: {}: f_gen {:.4} Hz, f_enc {:.4} Hz (T_enc {:.4} s), lambda {:.4} m, H {} m, U0 {} m/s",
            case.name,
            w.omega / pi2,
            w.omega_enc / pi2,
            w.period_enc(),
            pi2 / w.kappa,
            2.0 * w.amplitude,
            w.u0
        );
    }
    match &out.grid {
        Some(g) => {
            let p = args.output.join("inlet.bin");
            g.write_bin(&p)
                .with_context(|| format!("writing {}", p.display()))?;
            eprintln!(
                "wavegen: inlet grid {} t x {} x x {} z over x = [{:.4}, {:.4}] m, z = [{:.4}, {:.4}] m -> {}",
                g.nt,
                g.nx(),
                g.nz(),
                g.x[0],
                g.x[g.nx() - 1],
                g.z[0],
                g.z[g.nz() - 1],
                p.display()
            );
            if args.csv {
                let p = args.output.join("inlet.csv");
                flume_schema::atomic::write_atomic(&p, |w| g.write_csv(w))
                    .with_context(|| format!("writing {}", p.display()))?;
            }
        }
        None => {
            eprintln!("wavegen: the case has no [inlet]: wrote wave.csv only");
            if args.csv {
                bail!("--csv asks for inlet.csv, but the case has no [inlet]");
            }
        }
    }
    Ok(())
}
