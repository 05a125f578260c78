//! Fig. 5 redrawn with the scan: each (delta, seed) rollout as a small
//! orange point and the mean over seeds as a large one with its spread (the
//! paper's orange points), the threshold, delta* with its bootstrap
//! interval as a band, and, with `--run DIR`, the search's attempts (green
//! success, red failure, numbered in query order).

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::result::ScanResult;
use crate::figures::{write_figure, Figure};

/// Writes the figure as PNG and SVG; `unit` is the scan's delta unit (rad,
/// px), `grams` whether its values are masses (rice-serving) or verdicts.
pub fn write(
    r: &ScanResult,
    unit: &'static str,
    grams: bool,
    attempts: Option<&[(f64, f64, bool)]>,
    png: &Path,
    svg: &Path,
) -> Result<()> {
    struct F<'a> {
        r: &'a ScanResult,
        unit: &'static str,
        grams: bool,
        attempts: &'a [(f64, f64, bool)],
    }
    impl Figure for F<'_> {
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
        where
            DB::ErrorType: 'static,
        {
            draw(root, self)
        }
    }
    fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, f: &F<'_>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
        root.fill(&WHITE).map_err(e)?;
        let s = &f.r.stats;
        let xs = s
            .per_delta
            .iter()
            .map(|p| p.delta)
            .chain(f.attempts.iter().map(|a| a.0));
        let xmax = xs.fold(0.0, f64::max).max(1e-3) * 1.08;
        let ymax =
            f.r.rows
                .iter()
                .map(|r| r.result.value)
                .chain(f.attempts.iter().map(|a| a.1))
                .chain([s.reference_mean, s.threshold])
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max)
                .max(1.0)
                * 1.15;
        let mut c = ChartBuilder::on(root)
            .caption(
                if f.grams {
                    "Rice delivered against delta: scan (orange) and search"
                } else {
                    "Success rate against delta: scan (orange) and search"
                },
                ("sans-serif", 20),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0f64..xmax, 0f64..ymax)
            .map_err(e)?;
        c.configure_mesh()
            .x_desc(format!("delta ({}, RMS deviation per waypoint)", f.unit))
            .y_desc(if f.grams {
                "mass in the target bowl (g)"
            } else {
                "success (1) / failure (0), mean over seeds"
            })
            .draw()
            .map_err(e)?;
        let orange = RGBColor(230, 140, 20);
        if let (Some(lo), Some(hi)) = (s.interval.lo, s.interval.hi) {
            c.draw_series([Rectangle::new(
                [(lo, 0.0), (hi, ymax)],
                orange.mix(0.15).filled(),
            )])
            .map_err(e)?
            .label(format!(
                "delta* 90% interval [{lo:.4}, {hi:.4}] {} (bootstrap over seeds)",
                f.unit
            ))
            .legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 18, y + 5)], orange.mix(0.3).filled())
            });
        }
        c.draw_series(LineSeries::new(
            [(0.0, s.threshold), (xmax, s.threshold)],
            BLACK.mix(0.6).stroke_width(1),
        ))
        .map_err(e)?
        .label(format!(
            "threshold {:.2} ({:.0}% of the demo's {:.2})",
            s.threshold,
            s.fraction * 100.0,
            s.reference_mean
        ))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLACK.mix(0.6)));
        if let Some(d) = s.delta_star.delta() {
            c.draw_series(LineSeries::new(
                [(d, 0.0), (d, ymax)],
                orange.stroke_width(2),
            ))
            .map_err(e)?
            .label(format!("delta* {d:.4} {}", f.unit))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], orange.stroke_width(2))
            });
        }
        c.draw_series(
            f.r.rows
                .iter()
                .filter(|r| r.result.value.is_finite())
                .map(|r| {
                    Circle::new(
                        (r.params.delta, r.result.value),
                        2,
                        orange.mix(0.5).filled(),
                    )
                }),
        )
        .map_err(e)?
        .label("scan: one rollout per seed")
        .legend(move |(x, y)| Circle::new((x + 9, y), 2, orange.mix(0.5).filled()));
        c.draw_series(s.per_delta.iter().map(|p| {
            PathElement::new(
                vec![(p.delta, p.mean - p.sd), (p.delta, p.mean + p.sd)],
                orange.stroke_width(1),
            )
        }))
        .map_err(e)?;
        c.draw_series(
            s.per_delta
                .iter()
                .map(|p| Circle::new((p.delta, p.mean), 5, orange.filled())),
        )
        .map_err(e)?
        .label("scan: mean +- sd over seeds")
        .legend(move |(x, y)| Circle::new((x + 9, y), 5, orange.filled()));
        let green = RGBColor(20, 160, 60);
        for (ok, color, label) in [
            (true, green, "search: success"),
            (false, RED, "search: failure"),
        ] {
            let pts: Vec<(f64, f64)> = f
                .attempts
                .iter()
                .filter(|a| a.2 == ok && a.1.is_finite())
                .map(|a| (a.0, a.1))
                .collect();
            if pts.is_empty() {
                continue;
            }
            c.draw_series(
                pts.iter()
                    .map(|&p| Circle::new(p, 6, color.stroke_width(2))),
            )
            .map_err(e)?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 9, y), 5, color.stroke_width(2)));
        }
        c.draw_series(
            f.attempts
                .iter()
                .enumerate()
                .filter(|(_, a)| a.1.is_finite())
                .map(|(i, a)| Text::new(format!("{}", i + 1), (a.0, a.1), ("sans-serif", 13))),
        )
        .map_err(e)?;
        c.configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(e)?;
        Ok(())
    }
    write_figure(
        &F {
            r,
            unit,
            grams,
            attempts: attempts.unwrap_or(&[]),
        },
        (900, 560),
        png,
        svg,
    )
}
