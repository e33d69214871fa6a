//! `rao envelope`: the wave along the whole 2D flume from the run's snapshots, where the gauges
//! see it at a few points only.
//!
//! Each snapshot in the window (`snapshots/times.csv`, `snap_NNNNN.bin`) gives the free surface
//! on verticals every `--dx` along the flume, found as the elevation gauges find it (the kernel
//! sum of the fluid phase crossing 1/2, `sph::effects::gauges::surface_crossing`, the same
//! function); each vertical's series is then fitted over the latest whole encounter periods
//! (mean and two harmonics, motion's least squares: snapshots come a few a period, too few
//! for the gauges' three). Between the gauges' points a beat of two
//! waves, a node or a local defect look alike; the envelope tells them apart, and its complex
//! first harmonics over the free water give the two waves the current allows (modes.rs) from
//! every vertical instead of five gauges.
//!
//! The snapshots must sample the second harmonic: their interval under a quarter of the
//! encounter period (the case's `[output] snapshot_interval`); the window is `rao waves`'s, its
//! farthest point the last vertical. 2D, one level: a 3D run's surface needs a y and its
//! periodic or mirror images, a two-level run each level's kernel (not done; the gauges do both).

use crate::plot::{FAMILY, axes, legend, register_font};
use crate::waves::{
    Harmonic, Modes, WindowArgs, flume_run, modes_rows, phase_difference, two_waves,
};
use anyhow::{Context, Result, bail};
use flume_schema::csvio::{Quantities, Table};
use flume_schema::particles::{ParticleKind, ParticleSet};
use motion::analysis::{harmonics, median_step, window_samples};
use plotters::prelude::*;
use std::f64::consts::PI;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// rao envelope: the first harmonic of the surface along a 2D flume, from its snapshots.
///
/// Reads RUN/snapshots/times.csv and snap_NNNNN.bin, RUN/wave.csv and RUN/summary.csv, with the
/// case for the domain, the inlet's plane and the zones. Writes RUN/envelope.csv (per vertical:
/// x, distance from the inlet's plane, first harmonic against H/2 and its phase beside the
/// linear theory's, mean level, second harmonic against H/2), RUN/envelope_summary.csv (the
/// window, the range, the two waves over the free water) and RUN/envelope.png (the envelope
/// along the flume, with the gauges of RUN/waves.csv where rao waves has run).
///
/// Example:
///   rao envelope runs/dp0.01/flume2d_case4 --case cases/flume2d_case4.toml
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct EnvelopeArgs {
    /// Run folder with snapshots/, wave.csv and summary.csv.
    pub run: PathBuf,
    /// The case (its domain, inlet and zones).
    #[arg(long)]
    pub case: PathBuf,
    /// Spacing of the verticals [m] (default: 2 dp).
    #[arg(long)]
    pub dx: Option<f64>,
    /// The fewest whole encounter periods the window may hold.
    #[arg(long, default_value_t = 4)]
    pub min_periods: usize,
    #[command(flatten)]
    pub window: WindowArgs,
}

/// The fit at one vertical.
#[derive(Debug, Clone, PartialEq)]
pub struct Vertical {
    pub at: Harmonic,
    /// The second harmonic's amplitude [m].
    pub second: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Envelope {
    pub verticals: Vec<Vertical>,
    /// The verticals' spacing [m].
    pub dx: f64,
    pub height: f64,
    pub lambda: f64,
    pub x_in: f64,
    pub window: (f64, f64),
    pub periods: usize,
    pub snapshots: usize,
    /// The two waves over the verticals in free water.
    pub modes: Option<Modes>,
}

/// The surface on each vertical of `xs` in one snapshot (NaN where dry).
pub fn surface_along(set: &ParticleSet, xs: &[f64], bottom: f64) -> Vec<f64> {
    let kernel = sph::kernel::Wendland::new(set.h, 2);
    let support = kernel.support();
    // The fluid phase (buffers included, as the gauges count them), by x.
    let mut fluid: Vec<(f64, f64, f64)> = (0..set.len())
        .filter(|&i| !matches!(set.kind[i], ParticleKind::Wall | ParticleKind::Body))
        .map(|i| {
            let p = set.position[i];
            (p[0], p[2], set.mass[i] / set.density[i])
        })
        .collect();
    fluid.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut near = Vec::new();
    xs.iter()
        .map(|&x| {
            let from = fluid.partition_point(|p| p.0 <= x - support);
            near.clear();
            near.extend(
                fluid[from..]
                    .iter()
                    .take_while(|p| p.0 < x + support)
                    .map(|&(xb, zb, vol)| (zb, (xb - x).powi(2), vol))
                    .filter(|p| p.1 < support * support),
            );
            sph::effects::gauges::surface_crossing(&mut near, &kernel, bottom, set.dp)
        })
        .collect()
}

pub fn analyse_run(args: &EnvelopeArgs) -> Result<Envelope> {
    let (case, wp, dp) = flume_run(&args.case, &args.run)?;
    if case.dimension != 2 {
        bail!(
            "{}: a 3D case; rao envelope reads 2D runs only (a 3D surface needs a y and the periodic or mirror images): use its elevation gauges",
            args.case.display()
        );
    }
    if case.refine.is_some() {
        bail!(
            "{}: a two-level case ([refine]); rao envelope reads one level's snapshots only: use its elevation gauges",
            args.case.display()
        );
    }
    let dx = args.dx.unwrap_or(2.0 * dp);
    if !(dx.is_finite() && dx > 0.0) {
        bail!("--dx {dx}: the verticals' spacing must be positive");
    }
    let [x0, x1] = case.domain.x;
    let x_in = case.inlet_plane(dp).unwrap_or(x0);
    let n = ((x1 - x0) / dx).floor() as usize;
    let xs: Vec<f64> = (0..n).map(|i| x0 + (i as f64 + 0.5) * dx).collect();
    let folder = args.run.join(sph::output::SNAPSHOTS);
    let listing = folder.join(sph::output::SNAPSHOT_TIMES);
    let listed = sph::output::snapshot_times(&folder)?;
    if listed.is_empty() {
        bail!(
            "{}: no snapshots listed (the case's [output] snapshot_interval writes them)",
            listing.display()
        );
    }
    let time: Vec<f64> = listed.iter().map(|r| r.1).collect();
    let period = 1.0 / wp.f_enc;
    if let Some(step) = median_step(&time)
        && step >= 0.25 * period
    {
        bail!(
            "{}: snapshots every {step:.4} s, which does not sample the wave's second harmonic (the encounter period is {period:.4} s): rerun with [output] snapshot_interval under {:.4} s",
            listing.display(),
            0.25 * period
        );
    }
    let far = xs.last().map_or(0.0, |&x| x - x_in).max(0.0);
    let full = case.resolved_wave().map_or(0.0, |w| w.full_from());
    let from = args.window.start(full, far, &wp);
    let end = args.window.end(time.last().copied().unwrap_or(0.0));
    // The latest whole periods to the last snapshot by `end`, as motion's window, [t - n T, t]:
    // only those snapshots are read.
    let t_last = time
        .iter()
        .copied()
        .filter(|&t| t <= end + 1e-9)
        .fold(f64::NEG_INFINITY, f64::max);
    let periods = ((t_last - from) / period + 1e-9).floor().max(0.0) as usize;
    if periods < args.min_periods {
        bail!(
            "{}: the snapshots from {from:.3} s (the front past the last vertical, {far:.3} m from the inlet, and {} periods to settle, or --from) to {end:.3} s hold {periods} whole encounter periods ({period:.4} s): at least {} are needed (--min-periods); run longer, or set the window (--from, --to)",
            listing.display(),
            args.window.settle_periods,
            args.min_periods
        );
    }
    let window = (t_last - periods as f64 * period, t_last);
    let sel: Vec<usize> = window_samples(&time, window.0, period)
        .into_iter()
        .filter(|&i| time[i] <= t_last)
        .collect();
    let ts: Vec<f64> = sel.iter().map(|&i| time[i]).collect();
    // eta[vertical][sample]
    let mut eta: Vec<Vec<f64>> = vec![Vec::with_capacity(sel.len()); xs.len()];
    let bottom = case.domain.z[0];
    // A count on a terminal; a log (make's) gets the result line only.
    let progress = std::io::stderr().is_terminal();
    for (done, &i) in sel.iter().enumerate() {
        let stem = sph::output::snapshot_stem("snap", "", Some(listed[i].0));
        let path = folder.join(format!("{stem}.bin"));
        let set = ParticleSet::read(&path)
            .map_err(|e| anyhow::anyhow!("{e}"))
            .with_context(|| format!("reading the snapshot at t = {} s", time[i]))?;
        for (v, z) in eta.iter_mut().zip(surface_along(&set, &xs, bottom)) {
            v.push(z);
        }
        if progress {
            eprint!("\rrao envelope: snapshot {} of {}", done + 1, sel.len());
        }
    }
    if progress {
        eprintln!();
    }
    let theory = wavegen::theory::LinearWave::new(
        &case
            .resolved_wave()
            .with_context(|| format!("{}: the case has no [wave]", args.case.display()))?,
        case.current_u0(),
    );
    let omega = 2.0 * PI * wp.f_enc;
    let fit = |ys: &[f64], what: &str| {
        harmonics(&ts, ys, omega, 2).with_context(|| {
            format!(
                "{what}: the fit of two harmonics to {} snapshots is singular (their times alias one onto the other)",
                ts.len()
            )
        })
    };
    let mut verticals = Vec::new();
    for (&x, ys) in xs.iter().zip(&eta) {
        // A vertical dry at any sample (over a trough's air, past the water) has no series.
        if ys.iter().any(|z| !z.is_finite()) {
            continue;
        }
        let what = format!("{}: the vertical at x = {x} m", args.run.display());
        let a = fit(ys, &what)?;
        let th: Vec<f64> = ts.iter().map(|&t| theory.eta(x, t)).collect();
        let b = fit(&th, "the linear theory")?;
        verticals.push(Vertical {
            at: Harmonic {
                x,
                from_inlet: x - x_in,
                amplitude: a.amplitude[0],
                phase: a.phase[0],
                theory_phase: b.phase[0],
                mean: a.mean,
            },
            second: a.amplitude[1],
        });
    }
    if verticals.is_empty() {
        bail!(
            "{}: every vertical is dry at some snapshot of the window",
            folder.display()
        );
    }
    let at: Vec<&Harmonic> = verticals.iter().map(|v| &v.at).collect();
    let modes = two_waves(&case, x_in, &at, &wp);
    Ok(Envelope {
        verticals,
        dx,
        height: wp.height,
        lambda: 2.0 * PI / wp.kappa,
        x_in,
        window,
        periods,
        snapshots: sel.len(),
        modes,
    })
}

pub fn run(args: &EnvelopeArgs) -> Result<()> {
    let e = analyse_run(args)?;
    let h2 = 0.5 * e.height;
    let rows: Vec<Vec<f64>> = e
        .verticals
        .iter()
        .map(|v| {
            vec![
                v.at.x,
                v.at.from_inlet,
                v.at.amplitude / h2,
                v.at.phase.to_degrees(),
                v.at.theory_phase.to_degrees(),
                phase_difference(v.at.phase, v.at.theory_phase).to_degrees(),
                v.at.mean,
                v.second / h2,
            ]
        })
        .collect();
    let table = args.run.join("envelope.csv");
    flume_schema::csvio::write_table(
        &table,
        &[
            "x_m",
            "from_inlet_m",
            "ratio_to_h2",
            "phase_deg",
            "theory_phase_deg",
            "phase_error_deg",
            "mean_m",
            "second_ratio_to_h2",
        ],
        &rows,
    )
    .with_context(|| format!("writing {}", table.display()))?;
    // The range over the free water (the two waves' verticals), else past the inlet's plane.
    let (xa, xb) = e
        .modes
        .as_ref()
        .map_or((e.x_in, f64::INFINITY), |m| (m.x.0, m.x.1));
    let free: Vec<&Vertical> = e
        .verticals
        .iter()
        .filter(|v| v.at.x >= xa - 1e-9 && v.at.x <= xb + 1e-9)
        .collect();
    let (lo, hi) = free
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| {
            (a.0.min(v.at.amplitude / h2), a.1.max(v.at.amplitude / h2))
        });
    let f = |v: f64| format!("{v}");
    let mut summary: Vec<(&str, String)> = vec![
        ("wave_height_m", f(e.height)),
        ("lambda_m", f(e.lambda)),
        ("window_from_s", f(e.window.0)),
        ("window_to_s", f(e.window.1)),
        ("periods", e.periods.to_string()),
        ("snapshots", e.snapshots.to_string()),
        ("verticals", e.verticals.len().to_string()),
        ("min_ratio_to_h2", f(lo)),
        ("max_ratio_to_h2", f(hi)),
    ];
    if let Some(m) = &e.modes {
        summary.extend(modes_rows(m, h2));
    }
    let spath = args.run.join("envelope_summary.csv");
    let qrows: Vec<(String, String)> = summary
        .iter()
        .map(|(k, v)| (k.to_string(), v.clone()))
        .collect();
    flume_schema::atomic::write_atomic(&spath, |o| Quantities::write(&qrows, o))
        .with_context(|| format!("writing {}", spath.display()))?;
    let gauges = read_gauges(&args.run.join("waves.csv"));
    let png = args.run.join("envelope.png");
    draw(&png, &e, &gauges).map_err(|m| anyhow::anyhow!(m))?;
    println!(
        "rao envelope: {} verticals every {:.4} m over {} snapshots, {} periods over [{:.3}, {:.3}] s: first harmonic {lo:.3} to {hi:.3} H/2 over x = [{xa:.3}, {:.3}] m",
        e.verticals.len(),
        args.dx.unwrap_or(
            e.verticals
                .get(1)
                .map_or(0.0, |v| v.at.x - e.verticals[0].at.x)
        ),
        e.snapshots,
        e.periods,
        e.window.0,
        e.window.1,
        free.last().map_or(xa, |v| v.at.x)
    );
    if let Some(m) = &e.modes {
        println!(
            "  two waves over {} verticals in free water, x = [{:.3}, {:.3}] m: the given one {:.4} H/2, the second (k {:.3} 1/m) {:.4} H/2",
            m.gauges,
            m.x.0,
            m.x.1,
            m.at_theory.amplitude[0].norm() / h2,
            m.theory_k[1],
            m.at_theory.amplitude[1].norm() / h2
        );
    }
    println!(
        "  -> {}, {}, {}",
        table.display(),
        spath.display(),
        png.display()
    );
    Ok(())
}

/// The gauges' (distance from the inlet, ratio to H/2) from rao waves' table, if it is there.
fn read_gauges(path: &Path) -> Vec<(f64, f64)> {
    let Ok(t) = Table::read(path) else {
        return Vec::new();
    };
    match (t.f64_column("from_inlet_m"), t.f64_column("ratio_to_h2")) {
        (Ok(x), Ok(r)) => x.into_iter().zip(r).collect(),
        _ => Vec::new(),
    }
}

fn draw(path: &Path, e: &Envelope, gauges: &[(f64, f64)]) -> Result<(), String> {
    register_font();
    let err = |x: DrawingAreaErrorKind<_>| format!("{}: {x}", path.display());
    let root = BitMapBackend::new(path, (1000, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let h2 = 0.5 * e.height;
    let pts: Vec<(f64, f64)> = e
        .verticals
        .iter()
        .map(|v| (v.at.from_inlet / e.lambda, v.at.amplitude / h2))
        .collect();
    let (xlo, xhi) = pts
        .iter()
        .fold((0.0f64, 0.0f64), |a, p| (a.0.min(p.0), a.1.max(p.0)));
    let (lo, hi) = pts
        .iter()
        .chain(gauges.iter())
        .fold((0.85f64, 1.1f64), |a, p| {
            (a.0.min(p.1 - 0.02), a.1.max(p.1 + 0.02))
        });
    let mut c = ChartBuilder::on(&root)
        .caption(
            format!(
                "First harmonic along the flume from {} snapshots over [{:.2}, {:.2}] s",
                e.snapshots, e.window.0, e.window.1
            ),
            (FAMILY, 17),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(xlo..xhi, lo..hi)
        .map_err(err)?;
    axes(
        &mut c,
        "distance from the inlet's plane / lambda",
        "A1 / (H/2)",
    )
    .map_err(err)?;
    for b in [0.95, 1.05] {
        c.draw_series(LineSeries::new([(xlo, b), (xhi, b)], BLACK.mix(0.4)))
            .map_err(err)?;
    }
    c.draw_series(LineSeries::new([(xlo, 1.0), (xhi, 1.0)], BLACK))
        .map_err(err)?
        .label("given wave (band: 5 %)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK));
    c.draw_series(LineSeries::new([(0.0, lo), (0.0, hi)], BLACK.mix(0.25)))
        .map_err(err)?;
    c.draw_series(LineSeries::new(pts, BLUE))
        .map_err(err)?
        .label("envelope (snapshots)")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLUE));
    if !gauges.is_empty() {
        c.draw_series(
            gauges
                .iter()
                .map(|&(x, r)| Circle::new((x / e.lambda, r), 5, RED.filled())),
        )
        .map_err(err)?
        .label("gauges (rao waves)")
        .legend(|(x, y)| Circle::new((x + 10, y), 5, RED.filled()));
    }
    legend(&mut c, SeriesLabelPosition::LowerLeft, 13).map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}
