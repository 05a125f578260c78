//! The logistic psychometric fit of a teacher's verdicts against the
//! oracle's delivered mass (as a fraction of the demo's), for `psps compare`
//! (printed, in `compare.json`, and drawn as `compare_logistic.png`/`.svg`)
//! and for `--teacher fitted:FILE` ([`crate::teacher_cli`]). The fit itself
//! is [`psps_oracles::teachers::logistic`].

use std::path::Path;

use anyhow::Result;
use plotters::prelude::*;
use psps_oracles::agreement::MassSample;
use psps_oracles::teachers::{fit_mass_samples, LogisticFit};

/// One line: midpoint and slope with their 95% intervals.
pub fn describe(f: &LogisticFit) -> String {
    format!(
        "P(success) = 1 / (1 + exp(-{:.2} (x - {:.4}))), x = delivered / demo mass; midpoint {:.4} [{:.4}, {:.4}], slope {:.2} [{:.2}, {:.2}] (95% Wald intervals, {} verdicts, {} successes)",
        f.slope,
        f.midpoint,
        f.midpoint,
        f.midpoint_ci[0],
        f.midpoint_ci[1],
        f.slope,
        f.slope_ci[0],
        f.slope_ci[1],
        f.n,
        f.successes
    )
}

/// The fit of the reference's verdicts on `samples`, or why there is none.
pub fn logistic_of(
    samples: &[MassSample],
    demo_mass_g: Option<f64>,
) -> (Option<LogisticFit>, Option<String>) {
    match demo_mass_g {
        _ if samples.is_empty() => (None, Some("no masses: no logistic fit".into())),
        None => (
            None,
            Some("the demo's mass is unknown: no logistic fit".into()),
        ),
        Some(dm) => match fit_mass_samples(samples, dm) {
            Ok(f) => (Some(f), None),
            Err(e) => (None, Some(e.to_string())),
        },
    }
}

/// The report's line for the fit (text mode of `psps compare`).
pub fn text(fit: Option<&LogisticFit>, note: Option<&str>) -> String {
    match (fit, note) {
        (Some(f), _) => format!("logistic fit of the reference: {}\n", describe(f)),
        (None, Some(n)) => format!("logistic fit: {n}\n"),
        (None, None) => String::new(),
    }
}

/// Draws the reference's verdicts (0/1, jittered) against the mass
/// fraction with the fitted curve and the midpoint's interval, into
/// `<dir>/compare_logistic.png` and `.svg`; returns the files written.
pub fn write_figure(
    samples: &[MassSample],
    demo_mass_g: f64,
    fit: &LogisticFit,
    reference: &str,
    dir: &Path,
) -> Result<Vec<String>> {
    let png = dir.join("compare_logistic.png");
    let svg = dir.join("compare_logistic.svg");
    let fig = LogisticFigure {
        points: samples
            .iter()
            .filter(|s| s.mass_g.is_finite())
            .map(|s| (s.mass_g / demo_mass_g, s.reference_success))
            .collect(),
        fit,
        reference,
    };
    crate::figures::write_figure(&fig, (720, 480), &png, &svg)?;
    Ok(vec![png.display().to_string(), svg.display().to_string()])
}

struct LogisticFigure<'a> {
    points: Vec<(f64, bool)>,
    fit: &'a LogisticFit,
    reference: &'a str,
}

impl crate::figures::Figure for LogisticFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> std::result::Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        draw(root, self).map_err(|e| e.to_string())
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    fig: &LogisticFigure<'_>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let f = fig.fit;
    let xs = fig.points.iter().map(|p| p.0);
    let lo = xs.clone().fold(f.midpoint_ci[0], f64::min).min(0.0);
    let hi = xs.fold(f.midpoint_ci[1], f64::max).max(1.0) * 1.05;
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!(
                "{}: logistic fit, midpoint {:.3} [{:.3}, {:.3}], slope {:.1}",
                fig.reference, f.midpoint, f.midpoint_ci[0], f.midpoint_ci[1], f.slope
            ),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(lo..hi, -0.1f64..1.1f64)?;
    chart
        .configure_mesh()
        .x_desc("delivered mass / demo mass")
        .y_desc("P(success)")
        .label_style(("sans-serif", 14))
        .draw()?;
    let band = RGBColor(180, 200, 255);
    chart.draw_series(std::iter::once(Rectangle::new(
        [(f.midpoint_ci[0], -0.1), (f.midpoint_ci[1], 1.1)],
        band.mix(0.5).filled(),
    )))?;
    let n = 200;
    let curve: Vec<(f64, f64)> = (0..=n)
        .map(|i| {
            let x = lo + (hi - lo) * i as f64 / n as f64;
            (x, f.p_success(x))
        })
        .collect();
    chart
        .draw_series(std::iter::once(PathElement::new(
            curve,
            BLUE.stroke_width(2),
        )))?
        .label("fitted P(success)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
    let jitter = |i: usize| ((i as f64 * 0.618_033_988_75).fract() - 0.5) * 0.08;
    let green = RGBColor(0, 160, 0);
    let red = RGBColor(210, 0, 0);
    chart.draw_series(fig.points.iter().enumerate().map(|(i, &(x, ok))| {
        let y = if ok { 1.0 } else { 0.0 } + jitter(i);
        Circle::new((x, y), 4, if ok { green } else { red }.filled())
    }))?;
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()?;
    Ok(())
}
