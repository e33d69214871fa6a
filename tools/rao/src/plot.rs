//! RAO against lambda / L_WL for heave and pitch: the experiment, STAR-CCM+ and the paper's SPH
//! (Table 4, their RAO rebuilt from the printed errors) and this project's runs.

use crate::table::Row;
use flume_schema::reference::ErrPct;
use plotters::prelude::*;
use std::path::Path;

pub use flume_plot::{FAMILY, axes, legend, register_font};

/// RAO of another code from the experiment and its printed error; "<1.0" is drawn at the
/// experiment (its error is below 1 %).
fn from_err(exp: f64, e: ErrPct) -> f64 {
    match e {
        ErrPct::Value(v) => exp * (1.0 + v / 100.0),
        ErrPct::Below(_) => exp,
    }
}

struct Series {
    exp: Vec<(f64, f64)>,
    star: Vec<(f64, f64)>,
    sph: Vec<(f64, f64)>,
    ours: Vec<(f64, f64)>,
}

fn series(rows: &[Row], heave: bool) -> Series {
    let mut s = Series {
        exp: vec![],
        star: vec![],
        sph: vec![],
        ours: vec![],
    };
    for r in rows {
        let Some(x) = r.lambda_over_lwl else { continue };
        if let Some(p) = &r.paper {
            let (exp, star, sph) = if heave {
                (p.exp_heave, p.star_heave_err, p.sph_heave_err)
            } else {
                (p.exp_pitch, p.star_pitch_err, p.sph_pitch_err)
            };
            s.exp.push((p.lambda_over_lwl, exp));
            s.star.push((p.lambda_over_lwl, from_err(exp, star)));
            s.sph.push((p.lambda_over_lwl, from_err(exp, sph)));
        }
        if let Some(v) = if heave { r.heave_rao() } else { r.pitch_rao() } {
            s.ours.push((x, v));
        }
    }
    s
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    rows: &[Row],
    heave: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let s = series(rows, heave);
    let ymax = s
        .exp
        .iter()
        .chain(&s.star)
        .chain(&s.sph)
        .chain(&s.ours)
        .map(|p| p.1)
        .fold(0.5, f64::max)
        * 1.2;
    let (title, ylabel) = if heave {
        ("Heave RAO", "heave amplitude / (H/2)")
    } else {
        ("Pitch RAO", "pitch amplitude / (κH/2)")
    };
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(0.8f64..4.0f64, 0.0f64..ymax)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc("λ / L_WL")
        .y_desc(ylabel)
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 15))
        .draw()
        .map_err(e)?;
    chart
        .draw_series(s.exp.iter().map(|&p| {
            Rectangle::new(
                [(p.0 - 0.03, p.1 - 0.02), (p.0 + 0.03, p.1 + 0.02)],
                BLACK.filled(),
            )
        }))
        .map_err(e)?
        .label("experiment")
        .legend(|(x, y)| Rectangle::new([(x - 4, y - 4), (x + 4, y + 4)], BLACK.filled()));
    let blue = RGBColor(30, 90, 200);
    chart
        .draw_series(
            s.star
                .iter()
                .map(|&p| TriangleMarker::new(p, 7, blue.filled())),
        )
        .map_err(e)?
        .label("STAR-CCM+ (Tavakoli et al. 2020)")
        .legend(move |(x, y)| TriangleMarker::new((x, y), 6, blue.filled()));
    let green = RGBColor(20, 140, 60);
    chart
        .draw_series(
            s.sph
                .iter()
                .map(|&p| Circle::new(p, 6, green.stroke_width(2))),
        )
        .map_err(e)?
        .label("DualSPHysics (Capasso et al. 2023)")
        .legend(move |(x, y)| Circle::new((x, y), 5, green.stroke_width(2)));
    chart
        .draw_series(s.ours.iter().map(|&p| Circle::new(p, 5, RED.filled())))
        .map_err(e)?
        .label("flume (this project)")
        .legend(|(x, y)| Circle::new((x, y), 5, RED.filled()));
    legend(&mut chart, SeriesLabelPosition::UpperLeft, 13).map_err(e)?;
    Ok(())
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// A PNG of two panels side by side over a line of notes: `fill` draws into the left and right
/// panels and returns the note.
fn two_panels(
    path: &Path,
    fill: impl FnOnce(&Area, &Area) -> Result<String, String>,
) -> Result<(), String> {
    register_font();
    let root = BitMapBackend::new(path, (1300, 560)).into_drawing_area();
    let e = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    root.fill(&WHITE).map_err(e)?;
    let (main, foot) = root.split_vertically(525);
    let (left, right) = main.split_horizontally(650);
    let note = fill(&left, &right)?;
    foot.draw(&Text::new(note, (15, 8), (FAMILY, 14).into_font()))
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// Draws both panels into a PNG; cases without a result are listed under the plot.
pub fn draw(path: &Path, rows: &[Row]) -> Result<(), String> {
    two_panels(path, |left, right| rao_panels(left, right, rows))
}

fn rao_panels(left: &Area, right: &Area, rows: &[Row]) -> Result<String, String> {
    panel(left, rows, true)?;
    panel(right, rows, false)?;
    let missing: Vec<&str> = rows
        .iter()
        .filter(|r| r.heave_rao().is_none() && r.pitch_rao().is_none())
        .map(|r| r.case.as_str())
        .collect();
    let note = if missing.is_empty() {
        "STAR-CCM+ and paper SPH rebuilt from Table 4 errors (<1 % drawn at the experiment)"
            .to_string()
    } else {
        format!(
            "no result yet (not drawn): {}. STAR-CCM+ and paper SPH rebuilt from Table 4 errors (<1 % drawn at the experiment)",
            missing.join(", ")
        )
    };
    Ok(note)
}

/// A named series of (lambda / L_WL, value) points, its colour, and whether filled.
type Points<'a> = (&'a str, Vec<(f64, f64)>, RGBColor, bool);

/// One panel of the loads' plot.
fn loads_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    ylabel: &str,
    series: &[Points],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let values = || series.iter().flat_map(|s| s.1.iter().map(|p| p.1));
    let ymax = values().fold(0.0, f64::max);
    let ymin = values().fold(0.0, f64::min);
    let pad = 0.15 * (ymax - ymin).max(0.1);
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FAMILY, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(0.8f64..4.0f64, (ymin - pad)..(ymax + pad))
        .map_err(e)?;
    axes(&mut chart, "λ / L_WL", ylabel).map_err(e)?;
    for (name, pts, color, filled) in series {
        let (c, f) = (*color, *filled);
        let style = move || if f { c.filled() } else { c.stroke_width(2) };
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 6, style())))
            .map_err(e)?
            .label(*name)
            .legend(move |(x, y)| Circle::new((x, y), 5, style()));
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft, 13).map_err(e)?;
    Ok(())
}

/// The loads against lambda / L_WL: vertical accelerations at the CG and the bow (first
/// harmonic, filled; mean of the highest tenth of the peaks, open) and the added resistance's
/// coefficient. The experiment's are not in the paper, so only this project's are drawn.
pub fn draw_loads(path: &Path, rows: &[Row]) -> Result<(), String> {
    two_panels(path, |left, right| loads_panels(left, right, rows))
}

fn loads_panels(left: &Area, right: &Area, rows: &[Row]) -> Result<String, String> {
    let of = |f: fn(&Row) -> Option<f64>| -> Vec<(f64, f64)> {
        rows.iter()
            .filter_map(|r| Some((r.lambda_over_lwl?, f(r)?)))
            .collect()
    };
    let (blue, red) = (RGBColor(30, 90, 200), RGBColor(200, 40, 40));
    loads_panel(
        left,
        "Vertical acceleration",
        "acceleration [g]",
        &[
            ("CG, first harmonic", of(|r| r.loads.accel_cg_g), blue, true),
            (
                "CG, highest 1/10",
                of(|r| r.loads.accel_cg_a110_g),
                blue,
                false,
            ),
            (
                "bow, first harmonic",
                of(|r| r.loads.accel_bow_g),
                red,
                true,
            ),
            (
                "bow, highest 1/10",
                of(|r| r.loads.accel_bow_a110_g),
                red,
                false,
            ),
        ],
    )?;
    loads_panel(
        right,
        "Added resistance",
        "R_AW / (ρ g (H/2)² B² / L)",
        &[(
            "this project",
            of(|r| r.loads.added_resistance_coefficient),
            RGBColor(20, 140, 60),
            true,
        )],
    )?;
    Ok("This project's runs only: the paper gives no accelerations or added resistance".into())
}
