//! The merge's figures: cost ratio (mean and spread over seeds) and failed
//! attempts per schedule, as PNG and SVG.

use std::path::Path;

use plotters::prelude::*;

use super::merge::ScheduleSummary;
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
