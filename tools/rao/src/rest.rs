//! `rao rest`: where a floating body settles in still water (its CG height and trim from the
//! decay of its heave and pitch, motion::decay) against the hydrostatic balance of its mesh
//! (gencase's `hydrostatics::float`), and its heave and pitch natural periods.

use anyhow::{Context, Result, bail};
use flume_schema::Case;
use flume_schema::case::Dof;
use flume_schema::csvio::{Quantities, Table};
use motion::decay::{DecayOptions, analyse_decay, estimate_rest};
use std::path::PathBuf;

/// rao rest: the draft and trim a body settles at, against hydrostatics, and its natural periods.
///
/// Reads RUN/body_<BODY>.csv of a body released near its balance in still water (free in heave
/// and pitch; `cases/hull_rest.toml`). The rest CG height and trim are where the heave and the
/// pitch decay to (successive extrema shrinking geometrically, as `rao decay` finds them); the
/// draft is the depth of the mesh's deepest point so placed. Beside them, the balance of the
/// mesh with the case's mass and CG (rho0 V = m, the centre of buoyancy under the CG), the
/// relative draft error and the trim difference, and the damped and natural periods of heave
/// and pitch over their first --oscillations, with each one's period from its first half cycle
/// alone (twice the time from the release to the first extremum: a hull's heave and pitch die
/// within a cycle or two, and the tank's slower seiche may then hold the crossings). A series
/// that starts held (the case's `release`) is read from the release. Writes RUN/rest.csv
/// (quantity,value).
///
/// Example:
///   rao rest runs/hull_rest --case cases/hull_rest.toml
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct RestArgs {
    /// Run folder with body_<BODY>.csv.
    pub run: PathBuf,
    /// The case (the body's mesh, mass, CG and position; the water's density).
    #[arg(long)]
    pub case: PathBuf,
    /// The body's name.
    #[arg(long, default_value = "hull")]
    pub body: String,
    /// Oscillations of heave and pitch that the periods use.
    #[arg(long, default_value_t = 1)]
    pub oscillations: usize,
    /// Crossing hysteresis, a fraction of the initial offset (as `rao decay --band`).
    #[arg(long, default_value_t = 0.02)]
    pub band: f64,
    /// Output CSV (default RUN/rest.csv).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// What `rao rest` finds.
#[derive(Debug, Clone, PartialEq)]
pub struct Rest {
    pub cg_z: f64,
    pub pitch: f64,
    pub draft: f64,
    pub hydro_cg_z: f64,
    pub hydro_pitch: f64,
    pub hydro_draft: f64,
    /// Periods of heave and of pitch (None where the series does not hold the oscillations
    /// asked for).
    pub heave_periods: Option<Periods>,
    pub pitch_periods: Option<Periods>,
}

/// The periods of one degree of freedom's decay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Periods {
    /// From the rest crossings over the oscillations asked for, and the natural one from it and
    /// the damping ratio.
    pub damped: f64,
    pub natural: f64,
    /// Twice the time from the release to the first extremum: a linear oscillator released from
    /// rest reaches it at T_d / 2 whatever its damping. A hull's heave and pitch are damped within
    /// a cycle or two, after which a slower motion (the tank's seiche) may hold the crossings:
    /// this one sees only the body's own first swing.
    pub first_half: f64,
}

impl Rest {
    pub fn draft_error(&self) -> f64 {
        (self.draft - self.hydro_draft) / self.hydro_draft
    }
    pub fn trim_difference_deg(&self) -> f64 {
        (self.pitch - self.hydro_pitch).to_degrees()
    }
}

pub fn find(args: &RestArgs) -> Result<Rest> {
    let case = Case::load(&args.case)?;
    let Some(i) = case.body.iter().position(|b| b.name == args.body) else {
        bail!("{}: no body named {:?}", args.case.display(), args.body)
    };
    let b = &case.body[i];
    let mesh = case.body_mesh(i, None)?.0;
    let floating = gencase::hydrostatics::float(
        &gencase::surface::Surface::new(&mesh),
        b.cog,
        b.mass,
        case.fluid.rho0,
    )
    .map_err(anyhow::Error::msg)
    .with_context(|| format!("{}: body {:?}", args.case.display(), b.name))?;
    let path = args.run.join(format!("body_{}.csv", args.body));
    let t = Table::read(&path)?;
    let name = path.display().to_string();
    let time = t.f64_column("time_s")?;
    let mut rest = [0.0; 2];
    let mut periods = [None; 2];
    for (k, dof) in [Dof::Heave, Dof::Pitch].into_iter().enumerate() {
        let y = t.f64_column(dof.column())?;
        rest[k] = estimate_rest(&name, &time, &y, dof.column(), args.band);
        let o = DecayOptions {
            oscillations: args.oscillations,
            rest: rest[k],
            band: args.band,
        };
        periods[k] = analyse_decay(&name, &time, &y, dof.column(), o)
            .ok()
            .map(|d| Periods {
                damped: d.period_damped,
                natural: d.period_natural,
                first_half: 2.0 * (d.extrema[1].time - d.extrema[0].time),
            });
    }
    let position = [b.position[0], b.position[1], rest[0]];
    let (lo, _) = mesh.placed_bounds(b.cog, position, [0.0, rest[1], 0.0]);
    Ok(Rest {
        cg_z: rest[0],
        pitch: rest[1],
        draft: -lo[2],
        hydro_cg_z: floating.cg_z,
        hydro_pitch: floating.pitch,
        hydro_draft: floating.draft,
        heave_periods: periods[0],
        pitch_periods: periods[1],
    })
}

pub fn run(args: &RestArgs) -> Result<()> {
    let r = find(args)?;
    let f = |v: f64| format!("{v}");
    let o =
        |p: Option<Periods>, pick: fn(Periods) -> f64| p.map(|p| f(pick(p))).unwrap_or_default();
    let rows: Vec<(&str, String)> = vec![
        ("body", args.body.clone()),
        ("cg_z_m", f(r.cg_z)),
        ("trim_rad", f(r.pitch)),
        ("trim_deg", f(r.pitch.to_degrees())),
        ("draft_m", f(r.draft)),
        ("hydrostatic_cg_z_m", f(r.hydro_cg_z)),
        ("hydrostatic_trim_deg", f(r.hydro_pitch.to_degrees())),
        ("hydrostatic_draft_m", f(r.hydro_draft)),
        ("draft_error_pct", f(100.0 * r.draft_error())),
        ("trim_difference_deg", f(r.trim_difference_deg())),
        ("heave_period_damped_s", o(r.heave_periods, |p| p.damped)),
        ("heave_period_natural_s", o(r.heave_periods, |p| p.natural)),
        (
            "heave_period_first_half_s",
            o(r.heave_periods, |p| p.first_half),
        ),
        ("pitch_period_damped_s", o(r.pitch_periods, |p| p.damped)),
        ("pitch_period_natural_s", o(r.pitch_periods, |p| p.natural)),
        (
            "pitch_period_first_half_s",
            o(r.pitch_periods, |p| p.first_half),
        ),
    ];
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| args.run.join("rest.csv"));
    flume_schema::atomic::write_atomic(&out, |w| Quantities::write(&rows, w))
        .with_context(|| format!("writing {}", out.display()))?;
    let period = |p: Option<Periods>| {
        p.map(|p| {
            format!(
                "{:.3} s (first half cycle {:.3} s)",
                p.natural, p.first_half
            )
        })
        .unwrap_or_else(|| "not found".into())
    };
    eprintln!(
        "rao rest: {} settles with its CG at {:.5} m, trim {:.3} deg, draft {:.5} m; hydrostatics: {:.5} m, {:.3} deg, {:.5} m (draft {:+.2} %, trim {:+.3} deg); natural periods: heave {}, pitch {} -> {}",
        args.body,
        r.cg_z,
        r.pitch.to_degrees(),
        r.draft,
        r.hydro_cg_z,
        r.hydro_pitch.to_degrees(),
        r.hydro_draft,
        100.0 * r.draft_error(),
        r.trim_difference_deg(),
        period(r.heave_periods),
        period(r.pitch_periods),
        out.display()
    );
    Ok(())
}
