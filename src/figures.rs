//! Figures (plotters): the paper's Fig. 3 — the 2D map with the
//! demonstration (dotted black), the attempts (green = success, red =
//! failure) and the learned trajectory (blue) — as PNG and SVG.
//!
//! Text is drawn with the bundled DejaVu Sans, registered as plotters'
//! `sans-serif` family, so PNGs render without system fonts; SVGs name the
//! `sans-serif` family and let the viewer pick it.

use std::path::Path;
use std::sync::Once;

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use psps_sim::feeding2d::{World2d, P2};

static FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Registers the bundled DejaVu Sans as plotters' `sans-serif` family (idempotent; call
/// before drawing text).
pub fn register_fonts() {
    REGISTER.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            // The bytes are a valid TrueType font checked in with the repo;
            // if they were not, text would be missing, not the figure.
            let _ = register_font("sans-serif", style, FONT);
        }
    });
}

/// Figure size (px) of the PNG; the SVG uses the same user units.
pub const FIG_SIZE: (u32, u32) = (900, 615);

/// One judged candidate to draw.
#[derive(Debug, Clone)]
pub struct Attempt {
    /// The delta that produced it (px).
    pub delta: f64,
    /// Its waypoints (px).
    pub path: Vec<P2>,
    /// The teacher's verdict.
    pub success: bool,
}

/// What Fig. 3 shows.
#[derive(Debug, Clone)]
pub struct Fig3<'a> {
    /// The map.
    pub world: &'a World2d,
    /// The demonstration's waypoints (px).
    pub demo: &'a [P2],
    /// The attempts in the order they were made.
    pub attempts: &'a [Attempt],
    /// The learned trajectory (the best success; the demo if none succeeded).
    pub learned: &'a [P2],
    /// The delta of the learned trajectory (px; 0 = the demo).
    pub learned_delta: f64,
    /// The caption above the map.
    pub title: String,
}

/// A figure that draws itself on any plotters backend (the bitmap for PNG,
/// the SVG one), for [`write_figure`].
pub trait Figure {
    /// Draws the whole figure on `root`; errors are messages.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static;
}

/// Writes `fig` at `size` (px) as a PNG and as an SVG (same user units), with
/// the bundled font registered; an error names the file.
pub fn write_figure(fig: &impl Figure, size: (u32, u32), png: &Path, svg: &Path) -> Result<()> {
    register_fonts();
    {
        let root = BitMapBackend::new(png, size).into_drawing_area();
        fig.draw(&root)
            .and_then(|()| root.present().map_err(|e| e.to_string()))
            .map_err(|e| anyhow!("writing {}: {e}", png.display()))?;
    }
    let root = SVGBackend::new(svg, size).into_drawing_area();
    fig.draw(&root)
        .and_then(|()| root.present().map_err(|e| e.to_string()))
        .map_err(|e| anyhow!("writing {}: {e}", svg.display()))
}

impl Figure for Fig3<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        draw_fig3(root, self).map_err(|e| e.to_string())
    }
}

/// Writes the figure as PNG and SVG.
pub fn write_fig3(fig: &Fig3<'_>, png: &Path, svg: &Path) -> Result<()> {
    write_figure(fig, FIG_SIZE, png, svg)
}

fn closed(poly: &[P2]) -> Vec<(f64, f64)> {
    poly.iter()
        .chain(poly.first())
        .map(|p| (p[0], p[1]))
        .collect()
}

fn draw_fig3<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Fig3<'_>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let w = fig.world;
    root.fill(&WHITE)?;
    // y grows downwards, as in the image the paper drew on.
    let mut chart = ChartBuilder::on(root)
        .caption(&fig.title, ("sans-serif", 20))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..w.width, w.height..0.0)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (px)")
        .y_desc("y (px)")
        .label_style(("sans-serif", 13))
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .draw()?;

    let table = w.table.polygon();
    chart.draw_series(std::iter::once(Rectangle::new(
        [(table[0][0], table[0][1]), (table[2][0], table[2][1])],
        RGBColor(181, 137, 94).filled(),
    )))?;
    let rice_fill = RGBColor(230, 236, 255);
    chart.draw_series(std::iter::once(Polygon::new(
        closed(&w.rice.polygon),
        rice_fill.filled(),
    )))?;
    chart.draw_series(std::iter::once(PathElement::new(
        closed(&w.rice.polygon),
        BLUE.stroke_width(2),
    )))?;
    let target_fill = RGBColor(200, 240, 200);
    chart.draw_series(std::iter::once(Polygon::new(
        closed(&w.target.polygon),
        target_fill.filled(),
    )))?;
    chart.draw_series(std::iter::once(PathElement::new(
        closed(&w.target.polygon),
        RGBColor(0, 150, 0).stroke_width(2),
    )))?;
    let wall = RGBColor(70, 70, 70);
    for b in &w.bowls {
        chart.draw_series(std::iter::once(PathElement::new(
            b.outline.iter().map(|p| (p[0], p[1])).collect::<Vec<_>>(),
            wall.stroke_width(4),
        )))?;
    }
    let label =
        |s: &str, p: (f64, f64)| Text::new(s.to_string(), p, ("sans-serif", 14).into_font());
    chart.draw_series(std::iter::once(Circle::new(
        (w.start[0], w.start[1]),
        5,
        BLACK.filled(),
    )))?;
    chart.draw_series(std::iter::once(label(
        "start",
        (w.start[0] + 8.0, w.start[1] - 20.0),
    )))?;

    let pts = |p: &[P2]| p.iter().map(|q| (q[0], q[1])).collect::<Vec<_>>();
    let green = RGBColor(0, 170, 0);
    let red = RGBColor(220, 0, 0);
    // The legend lists the deltas of each kind of attempt, in the order asked.
    let deltas = |ok: bool| {
        let ds: Vec<String> = fig
            .attempts
            .iter()
            .filter(|a| a.success == ok)
            .map(|a| fmt_delta(a.delta))
            .collect();
        ds.join(", ")
    };
    let (mut ok_labelled, mut bad_labelled) = (false, false);
    for a in fig.attempts {
        let color = if a.success { green } else { red };
        let s = chart.draw_series(LineSeries::new(pts(&a.path), color.stroke_width(1)))?;
        let first = if a.success {
            &mut ok_labelled
        } else {
            &mut bad_labelled
        };
        if !*first {
            *first = true;
            let kind = if a.success {
                "successful attempt"
            } else {
                "failed attempt"
            };
            s.label(format!("{kind} (δ = {} px)", deltas(a.success)))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
    }
    chart
        .draw_series(
            fig.demo
                .iter()
                .map(|q| Circle::new((q[0], q[1]), 1, BLACK.filled())),
        )?
        .label("demonstration")
        .legend(|(x, y)| {
            EmptyElement::at((x, y))
                + Circle::new((4, 0), 1, BLACK.filled())
                + Circle::new((10, 0), 1, BLACK.filled())
                + Circle::new((16, 0), 1, BLACK.filled())
        });
    let learned = if fig.learned_delta > 0.0 {
        format!("learned (δ = {} px)", fmt_delta(fig.learned_delta))
    } else {
        "learned (= demonstration)".to_string()
    };
    chart
        .draw_series(LineSeries::new(pts(fig.learned), BLUE.stroke_width(3)))?
        .label(learned)
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(3)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()?;
    Ok(())
}

/// A delta for labels: as few digits as represent it (5, 2.5, 0.15625).
pub fn fmt_delta(d: f64) -> String {
    let s = format!("{d:.6}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}
