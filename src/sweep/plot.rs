//! The merge's figures: cost ratio (mean and spread over seeds) and failed
//! attempts per schedule, as PNG and SVG.

use std::path::Path;

use plotters::prelude::*;

use super::summary::ScheduleSummary;
use crate::figures::{write_figure, Figure};

/// Writes `cost_ratio.{png,svg}` and `failures.{png,svg}` into `dir`.
pub fn sweep_bars(dir: &Path, s: &[ScheduleSummary]) -> Result<(), String> {
    let ratio: Vec<(f64, f64, f64)> = s
        .iter()
        .map(|x| (x.cost_ratio_mean, x.cost_ratio_min, x.cost_ratio_max))
        .collect();
    let failures: Vec<(f64, f64, f64)> = s
        .iter()
        .map(|x| (x.failures_mean, x.failures_mean, x.failures_mean))
        .collect();
    for (name, bars, title) in [
        (
            "cost_ratio",
            &ratio,
            "cost ratio demo/learned (mean, min-max over seeds)",
        ),
        (
            "failures",
            &failures,
            "failed attempts per run (mean over seeds)",
        ),
    ] {
        write_figure(
            &Bars { s, bars, title },
            (900, 500),
            &dir.join(format!("{name}.png")),
            &dir.join(format!("{name}.svg")),
        )
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Writes `true_success.{png,svg}` (the rate per group with its 90% Wilson
/// interval) and `error_vs_failures.{png,svg}` (learned delta minus delta*,
/// mean with its 90% interval, against the mean failed queries) for the
/// scored groups.
pub fn truth_figures(dir: &Path, s: &[ScheduleSummary]) -> Result<(), String> {
    let scored: Vec<ScheduleSummary> = s.iter().filter(|x| x.scores.is_some()).cloned().collect();
    let bars: Vec<(f64, f64, f64)> = scored
        .iter()
        .filter_map(|x| x.scores.as_ref())
        .map(|g| (g.true_success_rate, g.true_success_lo, g.true_success_hi))
        .collect();
    write_figure(
        &Bars {
            s: &scored,
            bars: &bars,
            title:
                "learned trajectory truly succeeds (noise-free oracle): rate, 90% Wilson interval",
        },
        (900, 500),
        &dir.join("true_success.png"),
        &dir.join("true_success.svg"),
    )
    .map_err(|e| e.to_string())?;
    write_figure(
        &ErrorVsFailures { s: &scored },
        (900, 560),
        &dir.join("error_vs_failures.png"),
        &dir.join("error_vs_failures.svg"),
    )
    .map_err(|e| e.to_string())
}

/// Learned delta minus delta* against failed queries, one point per group.
struct ErrorVsFailures<'a> {
    s: &'a [ScheduleSummary],
}

impl Figure for ErrorVsFailures<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
        root.fill(&WHITE).map_err(e)?;
        let pts: Vec<(&str, f64, f64, f64, f64)> = self
            .s
            .iter()
            .filter_map(|x| {
                x.scores.as_ref().map(|g| {
                    (
                        x.label.as_str(),
                        x.failures_mean,
                        g.delta_error_mean,
                        g.delta_error_lo,
                        g.delta_error_hi,
                    )
                })
            })
            .collect();
        let xmax = pts.iter().map(|p| p.1).fold(1.0, f64::max) * 1.15;
        let ylo = pts.iter().map(|p| p.3).fold(0.0, f64::min);
        let yhi = pts.iter().map(|p| p.4).fold(0.0, f64::max);
        let pad = ((yhi - ylo) * 0.15).max(1e-3);
        let mut c = ChartBuilder::on(root)
            .caption(
                "learned delta - delta* (mean, 90% interval) against failed queries",
                ("sans-serif", 20),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0f64..xmax, (ylo - pad)..(yhi + pad))
            .map_err(e)?;
        c.configure_mesh()
            .x_desc("failed queries per run (mean over seeds)")
            .y_desc("learned delta - delta* (above 0: past the true threshold)")
            .draw()
            .map_err(e)?;
        c.draw_series(LineSeries::new([(0.0, 0.0), (xmax, 0.0)], BLACK.mix(0.6)))
            .map_err(e)?;
        c.draw_series(
            pts.iter()
                .map(|p| PathElement::new(vec![(p.1, p.3), (p.1, p.4)], BLUE.stroke_width(2))),
        )
        .map_err(e)?;
        c.draw_series(
            pts.iter()
                .map(|p| Circle::new((p.1, p.2), 5, BLUE.filled())),
        )
        .map_err(e)?;
        c.draw_series(
            pts.iter()
                .map(|p| Text::new(format!(" {}", p.0), (p.1, p.2), ("sans-serif", 14))),
        )
        .map_err(e)?;
        Ok(())
    }
}

/// One bar chart: a bar (mean, min, max) per schedule.
struct Bars<'a> {
    s: &'a [ScheduleSummary],
    bars: &'a [(f64, f64, f64)],
    title: &'a str,
}

impl Figure for Bars<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        chart(root, self.s, self.bars, self.title)
    }
}

fn chart<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    s: &[ScheduleSummary],
    bars: &[(f64, f64, f64)],
    title: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    root.fill(&WHITE).map_err(e)?;
    let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
    let ymax = bars
        .iter()
        .map(|b| finite(b.2).max(finite(b.0)))
        .fold(0.0, f64::max)
        .max(1.0)
        * 1.15;
    let n = s.len().max(1);
    let mut c = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), 0f64..ymax)
        .map_err(e)?;
    let labels: Vec<String> = s.iter().map(|x| x.label.clone()).collect();
    c.configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                labels[i as usize].clone()
            } else {
                String::new()
            }
        })
        .x_desc("schedule (see summary.csv `label`)")
        .draw()
        .map_err(e)?;
    c.draw_series(bars.iter().enumerate().map(|(i, b)| {
        let x = i as f64;
        Rectangle::new(
            [(x - 0.3, 0.0), (x + 0.3, finite(b.0))],
            BLUE.mix(0.6).filled(),
        )
    }))
    .map_err(e)?;
    c.draw_series(
        bars.iter()
            .enumerate()
            .filter(|(_, b)| b.1 != b.2)
            .map(|(i, b)| {
                let x = i as f64;
                PathElement::new(
                    vec![(x, finite(b.1)), (x, finite(b.2))],
                    BLACK.stroke_width(2),
                )
            }),
    )
    .map_err(e)?;
    Ok(())
}
