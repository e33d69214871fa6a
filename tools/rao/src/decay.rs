//! `rao decay`: the free decay of one degree of freedom of a body (the roll decay of the paper's
//! Section 5.1), its damping ratio and period (motion::decay) against the experiment.

use anyhow::{Context, Result, bail};
use flume_schema::case::Dof;
use flume_schema::csvio::{Quantities, Table};
use flume_schema::reference;
use motion::decay::{Decay, DecayOptions, analyse_decay, estimate_rest};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// A hull symmetric about its centre plane rests at zero roll, sway and yaw.
fn rests_at_zero(d: Dof) -> bool {
    matches!(d, Dof::Sway | Dof::Roll | Dof::Yaw)
}

fn parse_dof(s: &str) -> Result<Dof, String> {
    Dof::parse(s).ok_or_else(|| {
        let names: Vec<&str> = Dof::ALL.iter().map(|d| d.name()).collect();
        format!(
            "{s:?} is not a degree of freedom: one of {}",
            names.join(", ")
        )
    })
}

/// rao decay: the damping ratio and period of a free decay, against the experiment for roll.
///
/// Reads RUN/body_<BODY>.csv, takes the release (the first sample) as extremum 0 and finds the
/// rest crossings and extrema of the next --oscillations cycles. The logarithmic decrement is the
/// least-squares slope of ln|extremum| over those half cycles, zeta = delta / sqrt(4 pi^2 +
/// delta^2), the damped period twice the slope of the crossing times, T_n = T_d sqrt(1 -
/// zeta^2). For roll it adds the experiment's zeta (Capasso et al. 2023, 6.4 % over three
/// oscillations) and the paper's DualSPHysics figures.
///
/// Writes RUN/decay_<dof>.csv (quantity,value), RUN/decay_<dof>_extrema.csv (each extremum and
/// its half-cycle damping ratio) and RUN/decay_<dof>.png.
///
/// Example:
///   rao decay runs/roll_decay --dof roll
#[derive(Debug, clap::Args)]
#[command(verbatim_doc_comment)]
pub struct DecayArgs {
    /// Run folder with body_<BODY>.csv.
    pub run: PathBuf,
    /// The body's name.
    #[arg(long, default_value = "hull")]
    pub body: String,
    /// The degree of freedom that decays: surge, sway, heave, roll, pitch or yaw.
    #[arg(long, value_parser = parse_dof, default_value = "roll")]
    pub dof: Dof,
    /// Full oscillations after the release that the decrement and the period use.
    #[arg(long, default_value_t = 3)]
    pub oscillations: usize,
    /// The rest value [m or rad]; default 0 for roll, sway and yaw (a symmetric hull), else
    /// found from the series (from successive extrema shrinking geometrically).
    #[arg(long)]
    pub rest: Option<f64>,
    /// A crossing of the rest value counts once the signal is past it by this fraction of the
    /// initial offset (hysteresis against the SPH noise).
    #[arg(long, default_value_t = 0.02)]
    pub band: f64,
    /// Output CSV (default RUN/decay_<dof>.csv; the extrema go beside it, *_extrema.csv).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Output plot (default beside the CSV, as <output>.png: RUN/decay_<dof>.png).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// The rows of decay_<dof>.csv; `refs` are the paper's figures to list beside (for roll).
pub fn rows(
    body: &str,
    dof: Dof,
    d: &Decay,
    refs: &[reference::RollDecay],
) -> Vec<(String, String)> {
    let f = |v: f64| format!("{v}");
    let mut r: Vec<(String, String)> = vec![
        ("body".into(), body.into()),
        ("dof".into(), dof.name().into()),
        ("column".into(), dof.column().into()),
        ("rest".into(), f(d.options.rest)),
        ("initial_offset".into(), f(d.initial_offset)),
        ("oscillations".into(), d.options.oscillations.to_string()),
        ("band".into(), f(d.options.band)),
        ("extrema_found".into(), (d.extrema.len() - 1).to_string()),
        ("crossings_found".into(), d.crossings.len().to_string()),
        ("period_damped_s".into(), f(d.period_damped)),
        ("period_natural_s".into(), f(d.period_natural)),
        ("log_decrement".into(), f(d.log_decrement)),
        ("damping_ratio".into(), f(d.damping_ratio)),
        ("log_decrement_peaks".into(), f(d.log_decrement_peaks)),
        ("damping_ratio_peaks".into(), f(d.damping_ratio_peaks)),
    ];
    if dof.is_angle() {
        r.insert(
            5,
            (
                "initial_offset_deg".into(),
                f(d.initial_offset.to_degrees()),
            ),
        );
    }
    for p in refs {
        let key = match p.dp {
            None => format!("{}_damping_ratio", p.source),
            Some(dp) => format!("{}_dp{dp}_damping_ratio", p.source),
        };
        r.push((key, f(p.damping_ratio)));
        if p.dp.is_none() {
            r.push((
                "difference_from_experiment_points".into(),
                f(100.0 * (d.damping_ratio - p.damping_ratio)),
            ));
        }
    }
    r
}

pub fn run(args: &DecayArgs) -> Result<()> {
    let path = args.run.join(format!("body_{}.csv", args.body));
    let t = Table::read(&path)?;
    let column = args.dof.column();
    let time = t.f64_column("time_s")?;
    let y = t.f64_column(column)?;
    if time.is_empty() {
        bail!("{}: no samples", path.display());
    }
    let name = path.display().to_string();
    let rest = match args.rest {
        Some(r) => r,
        None if rests_at_zero(args.dof) => 0.0,
        None => estimate_rest(&name, &time, &y, column, args.band),
    };
    let o = DecayOptions {
        oscillations: args.oscillations,
        rest,
        band: args.band,
    };
    let d = analyse_decay(&name, &time, &y, column, o)?;
    let dof = args.dof.name();
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| args.run.join(format!("decay_{dof}.csv")));
    // The paper's roll figures, the experiment's first.
    let paper = if args.dof == Dof::Roll {
        reference::roll_decay()?
    } else {
        Vec::new()
    };
    let exp = paper
        .iter()
        .find(|p| p.dp.is_none())
        .map(|p| p.damping_ratio);
    let rows = rows(&args.body, args.dof, &d, &paper);
    flume_schema::atomic::write_atomic(&out, |w| Quantities::write(&rows, w))
        .with_context(|| format!("writing {}", out.display()))?;
    let ext = out.with_file_name(format!(
        "{}_extrema.csv",
        out.file_stem().unwrap_or_default().to_string_lossy()
    ));
    flume_schema::atomic::write_atomic(&ext, |w| {
        writeln!(w, "k,time_s,{column},offset,half_cycle_damping_ratio,used")?;
        for (k, e) in d.extrema.iter().enumerate() {
            let z = if k == 0 {
                String::new()
            } else {
                format!("{}", d.half_cycle_ratio(k))
            };
            let used = k < d.used().len();
            writeln!(
                w,
                "{k},{},{},{},{z},{}",
                e.time,
                e.offset + rest,
                e.offset,
                used as u8
            )?;
        }
        Ok(())
    })
    .with_context(|| format!("writing {}", ext.display()))?;
    eprintln!(
        "rao decay: {dof} of {} from {:.5} about {:.5}: zeta {:.2} % over {} oscillations (same-sign peaks {:.2} %), T_d {:.4} s, T_n {:.4} s{} -> {}",
        args.body,
        d.initial_offset,
        rest,
        100.0 * d.damping_ratio,
        args.oscillations,
        100.0 * d.damping_ratio_peaks,
        d.period_damped,
        d.period_natural,
        exp.map(|e| format!("; experiment {:.1} %", 100.0 * e))
            .unwrap_or_default(),
        out.display()
    );
    let png = args
        .plot
        .clone()
        .unwrap_or_else(|| out.with_extension("png"));
    flume_schema::atomic::write_path_atomic(&png, |tmp| {
        draw(tmp, &time, &y, args.dof, &d, exp).map_err(anyhow::Error::msg)
    })
    .with_context(|| format!("writing {}", png.display()))?;
    Ok(())
}

fn draw(
    path: &Path,
    time: &[f64],
    y: &[f64],
    dof: Dof,
    d: &Decay,
    exp: Option<f64>,
) -> Result<(), String> {
    crate::plot::register_font();
    let family = "sans-serif";
    let (scale, unit) = if dof.is_angle() {
        (1f64.to_degrees(), "deg")
    } else {
        (1.0, "m")
    };
    let rest = d.options.rest;
    let v = |x: f64| (x - rest) * scale;
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    let e = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    root.fill(&WHITE).map_err(e)?;
    let amax = y.iter().map(|&x| v(x).abs()).fold(0.0, f64::max) * 1.1;
    let t0 = time[0];
    let t1 = time[time.len() - 1];
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "Free {} decay: zeta {:.2} % over {} oscillations, T_d {:.3} s",
                dof.name(),
                100.0 * d.damping_ratio,
                d.options.oscillations,
                d.period_damped
            ),
            (family, 20),
        )
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, -amax..amax)
        .map_err(e)?;
    crate::plot::axes(
        &mut chart,
        "t [s]",
        &format!("{} about rest [{unit}]", dof.name()),
    )
    .map_err(e)?;
    chart
        .draw_series(LineSeries::new(
            time.iter().zip(y).map(|(&t, &x)| (t, v(x))),
            RED.stroke_width(2),
        ))
        .map_err(e)?
        .label("flume SPH")
        .legend(|(x, y)| PathElement::new(vec![(x - 10, y), (x + 10, y)], RED.stroke_width(2)));
    let used = d.used();
    chart
        .draw_series(
            used.iter()
                .map(|p| Circle::new((p.time, p.offset * scale), 5, BLACK.filled())),
        )
        .map_err(e)?
        .label("extrema used")
        .legend(|(x, y)| Circle::new((x, y), 5, BLACK.filled()));
    // Envelopes a e^(-zeta omega_n t) = a e^(-delta t / T_d): the fit's (through its own
    // intercept) and the experiment's (from the release).
    let wn = 2.0 * std::f64::consts::PI / d.period_natural;
    let a0 = d.initial_offset.abs() * scale;
    let fit = d.ln_offset_fit.exp() * scale;
    let envelope = move |zeta: f64, sign: f64, a: f64| {
        (0..=200).map(move |i| {
            let t = t0 + (t1 - t0) * i as f64 / 200.0;
            (t, sign * a * (-zeta * wn * (t - t0)).exp())
        })
    };
    let blue = RGBColor(30, 90, 200);
    for sign in [1.0, -1.0] {
        let s = chart
            .draw_series(DashedLineSeries::new(
                envelope(d.damping_ratio, sign, fit),
                6,
                4,
                blue.stroke_width(1),
            ))
            .map_err(e)?;
        if sign > 0.0 {
            s.label(format!(
                "fitted envelope, zeta {:.2} %",
                100.0 * d.damping_ratio
            ))
            .legend(move |(x, y)| PathElement::new(vec![(x - 10, y), (x + 10, y)], blue));
        }
    }
    if let Some(z) = exp {
        for sign in [1.0, -1.0] {
            let s = chart
                .draw_series(LineSeries::new(
                    envelope(z, sign, a0),
                    BLACK.stroke_width(1),
                ))
                .map_err(e)?;
            if sign > 0.0 {
                s.label(format!("experiment's envelope, zeta {:.1} %", 100.0 * z))
                    .legend(|(x, y)| PathElement::new(vec![(x - 10, y), (x + 10, y)], BLACK));
            }
        }
    }
    crate::plot::legend(&mut chart, SeriesLabelPosition::UpperRight, 14).map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}
