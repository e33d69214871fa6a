//! RAO against lambda / L_WL for heave and pitch: the experiment, STAR-CCM+ and the paper's SPH
//! (Table 4, their RAO rebuilt from the printed errors) and this project's runs.

use crate::table::Row;
use flume_schema::reference::ErrPct;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::Once;

const FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
pub const FAMILY: &str = "sans-serif";

/// Registers the bundled font once: plots never look for system fonts.
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_err() {
            panic!("the bundled DejaVuSans.ttf is not a valid font");
        }
    });
}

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

/// The grid and the axes' labels of a time-series chart, in the bundled font.
pub fn axes<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<
        'a,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    x: &str,
    y: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_mesh()
        .x_desc(x)
        .y_desc(y)
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 15))
        .draw()
}

/// The series' legend, boxed on a white ground at `pos`, in the bundled font.
pub fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    pos: SeriesLabelPosition,
    size: u32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    chart
        .configure_series_labels()
        .label_font((FAMILY, size))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(pos)
        .draw()
}

/// Draws both panels into a PNG; cases without a result are listed under the plot.
pub fn draw(path: &Path, rows: &[Row]) -> Result<(), String> {
    register_font();
    let root = BitMapBackend::new(path, (1300, 560)).into_drawing_area();
    let e = |e: DrawingAreaErrorKind<_>| format!("{}: {e}", path.display());
    root.fill(&WHITE).map_err(e)?;
    let (main, foot) = root.split_vertically(525);
    let (left, right) = main.split_horizontally(650);
    panel(&left, rows, true)?;
    panel(&right, rows, false)?;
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
    foot.draw(&Text::new(note, (15, 8), (FAMILY, 14).into_font()))
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}
