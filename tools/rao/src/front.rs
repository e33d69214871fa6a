//! The dam-break surge front against Martin and Moyce (1952): front.csv and front.png from a run
//! folder's gauges.csv.

use anyhow::{Context, Result, bail};
use flume_schema::Case;
use flume_schema::csvio::Table;
use flume_schema::reference;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// rao front: the dam-break surge front of a run against Martin and Moyce (1952).
#[derive(Debug, clap::Args)]
pub struct FrontArgs {
    /// Run folder with gauges.csv (a `front` gauge).
    pub run: PathBuf,
    /// The case: its first fluid block gives the column width a.
    #[arg(long)]
    pub case: PathBuf,
    /// Output CSV (default RUN/front.csv).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Output plot (default beside the CSV, as <output>.png: RUN/front.png).
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// One row of front.csv.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrontRow {
    pub time: f64,
    pub front: f64,
    pub t_star: f64,
    pub z_star: f64,
    pub exp_z_star: Option<f64>,
}

impl FrontRow {
    pub fn rel_err(&self) -> Option<f64> {
        self.exp_z_star.map(|e| (self.z_star - e) / e)
    }
}

/// The column width a and gravity of a dam-break case.
pub fn column(case: &Case) -> Result<(f64, f64)> {
    let Some(b) = case.fluid_block.first() else {
        bail!(
            "{}: no [[fluid_block]]: not a dam break",
            case.path.display()
        )
    };
    Ok((b.max[0] - b.min[0], case.fluid.gravity))
}

/// Front rows from times and front positions (distance from the back wall).
pub fn rows(time: &[f64], front: &[f64], a: f64, g: f64) -> Vec<FrontRow> {
    let scale = (2.0 * g / a).sqrt();
    time.iter()
        .zip(front)
        .filter(|(_, f)| f.is_finite())
        .map(|(&t, &f)| {
            let t_star = t * scale;
            FrontRow {
                time: t,
                front: f,
                t_star,
                z_star: f / a,
                exp_z_star: reference::martin_moyce_z_star("a2.25in", t_star),
            }
        })
        .collect()
}

fn front_column(t: &Table) -> Result<String> {
    t.header
        .iter()
        .find(|h| h.ends_with("_front_m"))
        .cloned()
        .with_context(|| {
            format!(
                "{}: no *_front_m column (the case needs a gauge of kind \"front\")",
                t.path
            )
        })
}

pub fn run(args: &FrontArgs) -> Result<()> {
    let case = Case::load(&args.case)?;
    let (a, g) = column(&case)?;
    let t = Table::read(&args.run.join("gauges.csv"))?;
    let col = front_column(&t)?;
    let time = t.f64_column("time_s")?;
    let front = t.f64_column_nan(&col)?;
    let rows = rows(&time, &front, a, g);
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| args.run.join("front.csv"));
    flume_schema::atomic::write_atomic(&out, |w| {
        writeln!(w, "time_s,front_m,t_star,z_star,exp_z_star,rel_err")?;
        for r in &rows {
            let o = |v: Option<f64>| v.map(|v| format!("{v}")).unwrap_or_default();
            writeln!(
                w,
                "{},{},{},{},{},{}",
                r.time,
                r.front,
                r.t_star,
                r.z_star,
                o(r.exp_z_star),
                o(r.rel_err())
            )?;
        }
        Ok(())
    })
    .with_context(|| format!("writing {}", out.display()))?;
    let worst = rows
        .iter()
        .filter_map(|r| r.rel_err())
        .fold(0.0f64, |m, e| m.max(e.abs()));
    eprintln!(
        "rao front: {} samples, a = {a} m; largest |z*_sph - z*_exp| / z*_exp = {:.1} % over the experiment's range -> {}",
        rows.len(),
        100.0 * worst,
        out.display()
    );
    let png = args
        .plot
        .clone()
        .unwrap_or_else(|| out.with_extension("png"));
    flume_schema::atomic::write_path_atomic(&png, |tmp| {
        draw(tmp, &rows, &case.name).map_err(anyhow::Error::msg)
    })
    .with_context(|| format!("writing {}", png.display()))?;
    Ok(())
}

fn draw(path: &Path, rows: &[FrontRow], name: &str) -> Result<(), String> {
    crate::plot::register_font();
    let family = "sans-serif";
    let root = BitMapBackend::new(path, (800, 560)).into_drawing_area();
    let e = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    root.fill(&WHITE).map_err(e)?;
    let data = reference::dambreak().map_err(|x| x.to_string())?;
    let tmax = rows
        .iter()
        .map(|r| r.t_star)
        .chain(data.iter().map(|d| d.1))
        .fold(1.0, f64::max);
    let zmax = rows
        .iter()
        .map(|r| r.z_star)
        .chain(data.iter().map(|d| d.2))
        .fold(1.0, f64::max)
        * 1.05;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Dam-break surge front: {name} against Martin and Moyce (1952)"),
            (family, 20),
        )
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..tmax * 1.02, 0.0..zmax)
        .map_err(e)?;
    crate::plot::axes(&mut chart, "t* = t sqrt(2g/a)", "z* = front / a").map_err(e)?;
    chart
        .draw_series(LineSeries::new(
            rows.iter().map(|r| (r.t_star, r.z_star)),
            RED.stroke_width(2),
        ))
        .map_err(e)?
        .label("flume SPH")
        .legend(|(x, y)| PathElement::new(vec![(x - 10, y), (x + 10, y)], RED.stroke_width(2)));
    for (series, color, label) in [
        ("a2.25in", BLACK, "experiment, a = 2.25 in"),
        (
            "a1.125in",
            RGBColor(30, 90, 200),
            "experiment, a = 1.125 in",
        ),
    ] {
        chart
            .draw_series(
                data.iter()
                    .filter(|d| d.0 == series)
                    .map(|d| Circle::new((d.1, d.2), 4, color.filled())),
            )
            .map_err(e)?
            .label(label)
            .legend(move |(x, y)| Circle::new((x, y), 4, color.filled()));
    }
    crate::plot::legend(&mut chart, SeriesLabelPosition::UpperLeft, 14).map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}
