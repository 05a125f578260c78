//! The rice-serving figures, as in the paper: Fig. 5 (grams delivered to
//! the target bowl against delta; green successes, red failures, the
//! threshold line, the learned delta as a vertical line) and Fig. 6 (each
//! left-arm joint over time, the demonstration dotted and the learned
//! trajectory solid), as PNG and SVG.

use std::path::Path;

use anyhow::Result;
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;
use psps::Trajectory;

use crate::figures::{write_figure, Figure};

/// One attempt in Fig. 5.
#[derive(Debug, Clone, Copy)]
pub struct MassPoint {
    /// Delta of the candidate (rad).
    pub delta: f64,
    /// Grams in the target bowl after settling.
    pub grams: f64,
    /// The oracle's verdict.
    pub success: bool,
}

/// Size of both figures (px).
const SIZE: (u32, u32) = (900, 560);

/// A legend key for a line series: a short line in `style`.
pub fn line_key(style: ShapeStyle) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style)
}

/// Draws a chart's legend at `position`: the series labels on a
/// translucent white box with a black border.
pub fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    c: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    c.configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|x| x.to_string())
}

/// Writes Fig. 5 as PNG and SVG.
pub fn write_fig5(
    points: &[MassPoint],
    threshold_g: f64,
    demo_g: f64,
    learned_delta: Option<f64>,
    png: &Path,
    svg: &Path,
) -> Result<()> {
    struct F<'a>(&'a [MassPoint], f64, f64, Option<f64>);
    impl Figure for F<'_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
        where
            DB::ErrorType: 'static,
        {
            fig5(root, self.0, self.1, self.2, self.3)
        }
    }
    write_figure(
        &F(points, threshold_g, demo_g, learned_delta),
        SIZE,
        png,
        svg,
    )
}

fn fig5<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    points: &[MassPoint],
    threshold_g: f64,
    demo_g: f64,
    learned_delta: Option<f64>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let finite: Vec<&MassPoint> = points.iter().filter(|p| p.grams.is_finite()).collect();
    let xmax = finite.iter().map(|p| p.delta).fold(0.0, f64::max).max(1e-3) * 1.12;
    let ymax = finite
        .iter()
        .map(|p| p.grams)
        .fold(demo_g.max(threshold_g), f64::max)
        .max(1.0)
        * 1.15;
    let mut c = ChartBuilder::on(root)
        .caption(
            "Rice delivered to the target bowl at each learning step",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0f64..xmax, 0f64..ymax)
        .map_err(e)?;
    c.configure_mesh()
        .x_desc("delta (rad, RMS deviation per waypoint)")
        .y_desc("mass in the target bowl (g)")
        .draw()
        .map_err(e)?;
    let orange = RGBColor(230, 140, 20);
    c.draw_series(LineSeries::new(
        [(0.0, threshold_g), (xmax, threshold_g)],
        orange.stroke_width(2),
    ))
    .map_err(e)?
    .label(format!(
        "threshold {threshold_g:.1} g (50% of the demo's {demo_g:.1} g)"
    ))
    .legend(line_key(orange.stroke_width(2)));
    if let Some(d) = learned_delta {
        c.draw_series(LineSeries::new([(d, 0.0), (d, ymax)], BLUE.stroke_width(1)))
            .map_err(e)?
            .label(format!("learned delta {d:.5} rad"))
            .legend(line_key(BLUE.stroke_width(1)));
    }
    let green = RGBColor(20, 160, 60);
    c.draw_series(
        finite
            .iter()
            .filter(|p| p.success)
            .map(|p| Circle::new((p.delta, p.grams), 6, green.filled())),
    )
    .map_err(e)?
    .label("success")
    .legend(move |(x, y)| Circle::new((x + 9, y), 5, green.filled()));
    c.draw_series(
        finite
            .iter()
            .filter(|p| !p.success)
            .map(|p| Circle::new((p.delta, p.grams), 6, RED.filled())),
    )
    .map_err(e)?
    .label("failure")
    .legend(|(x, y)| Circle::new((x + 9, y), 5, RED.filled()));
    c.draw_series(
        finite
            .iter()
            .enumerate()
            .map(|(i, p)| Text::new(format!("{}", i + 1), (p.delta, p.grams), ("sans-serif", 13))),
    )
    .map_err(e)?;
    draw_legend(&mut c, SeriesLabelPosition::LowerLeft)
}

/// Writes Fig. 6 as PNG and SVG.
pub fn write_fig6(demo: &Trajectory, learned: &Trajectory, png: &Path, svg: &Path) -> Result<()> {
    struct F<'a>(&'a Trajectory, &'a Trajectory);
    impl Figure for F<'_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
        where
            DB::ErrorType: 'static,
        {
            fig6(root, self.0, self.1)
        }
    }
    write_figure(&F(demo, learned), SIZE, png, svg)
}

/// Colours of the joints (Fig. 6): one per channel, cycling.
const JOINT_COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn fig6<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    demo: &Trajectory,
    learned: &Trajectory,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let all = demo
        .channels()
        .iter()
        .chain(learned.channels())
        .flatten()
        .copied();
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let pad = ((hi - lo) * 0.08).max(0.05);
    let t0 = demo.times()[0];
    let t1 = demo.times()[demo.len() - 1];
    let mut c = ChartBuilder::on(root)
        .caption(
            "Joint trajectories: demonstration (dotted) and learned (solid)",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
        .map_err(e)?;
    c.configure_mesh()
        .x_desc("time (s)")
        .y_desc("joint angle (rad; LHand: opening 0-1)")
        .draw()
        .map_err(e)?;
    for (j, name) in demo.names().iter().enumerate() {
        let col = JOINT_COLORS[j % JOINT_COLORS.len()];
        // Dotted demo: short dashes drawn as separate segments every other waypoint pair.
        let pts: Vec<(f64, f64)> = demo
            .times()
            .iter()
            .copied()
            .zip(demo.channel(j).iter().copied())
            .collect();
        c.draw_series(
            pts.windows(2)
                .step_by(2)
                .map(|w| PathElement::new(vec![w[0], w[1]], col.stroke_width(2))),
        )
        .map_err(e)?;
        if let Some(l) = learned.channel_by_name(name) {
            let lp: Vec<(f64, f64)> = learned
                .times()
                .iter()
                .copied()
                .zip(l.iter().copied())
                .collect();
            c.draw_series(LineSeries::new(lp, col.stroke_width(2)))
                .map_err(e)?
                .label(name.clone())
                .legend(line_key(col.stroke_width(2)));
        }
    }
    draw_legend(&mut c, SeriesLabelPosition::UpperRight)
}
