//! `psps calibrate --food NAME`: the calibration tests of a food preset at
//! the scene's own physics settings (sim's `rice::calibrate`): the angle of
//! repose of a funnel pour on a plate and the loose bulk density of a cup
//! filled by rain and struck level. Prints measured against target with the
//! sources; writes DIR/calibrate.json, DIR/<test>/grains.csv (x,y,z,radius
//! in m, one row per ball: a sphere grain's, or each of a clump's 2-3) and the heap profile DIR/repose/heap.{png,svg}.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;
use plotters::coord::Shift;
use plotters::prelude::*;
use psps_sim::rice::calibrate::{
    self, GrainRow, Repose, ReposeOptions, SpoonOptions, SpoonTest, Target,
};
use psps_sim::rice::config::GrainShape;
use psps_sim::rice::RiceScene;
use serde::Serialize;

use crate::exit::{bad_input, internal};
use crate::figures::{write_figure, Figure};
use crate::figures_rice::{draw_legend, line_key};

/// `psps calibrate`'s flags.
#[derive(Debug, Clone, Args)]
pub struct CalibrateArgs {
    /// The food preset (a key of the scene's `[food_presets]`).
    #[arg(long, value_name = "NAME")]
    pub food: String,
    /// A rice-serving scene: a name in scenes/ or a path (its physics settings are used).
    #[arg(long, default_value = "rice-serving", value_name = "NAME|PATH")]
    pub scene: String,
    /// Output folder [default: out/calibrate-<food>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Grains poured for the angle of repose.
    #[arg(long, default_value_t = 3000, value_name = "N")]
    pub grains: usize,
    /// Seed of the pours.
    #[arg(long, default_value_t = 0, value_name = "S")]
    pub seed: u64,
    /// Override the preset's rolling-friction coefficient (> 0 switches the contact law on and
    /// the angular damping off; 0 switches the law off and keeps the preset's damping).
    #[arg(long, value_name = "MU")]
    pub rolling_friction: Option<f64>,
    /// Override the preset's grain shape: sphere, clump2 or clump3. The grain keeps its volume
    /// (the ball radius becomes the preset's radius / cbrt(balls)) unless --radius is given.
    #[arg(long, value_name = "SHAPE")]
    pub shape: Option<String>,
    /// Override the preset's ball radius (m).
    #[arg(long, value_name = "M")]
    pub radius: Option<f64>,
    /// Override the preset's angular damping (1/s).
    #[arg(long, value_name = "D")]
    pub angular_damping: Option<f64>,
    /// Set the scene's contact stiffness: physics.contact_natural_frequency (Hz; rapier's
    /// default 30, against fixed bodies twice it).
    #[arg(long, value_name = "HZ")]
    pub contact_hz: Option<f64>,
    /// Set physics.contact_damping_ratio (rapier's default 10).
    #[arg(long, value_name = "Z")]
    pub contact_damping: Option<f64>,
    /// Skip the bulk-density test.
    #[arg(long)]
    pub no_bulk: bool,
    /// Skip the spoon test.
    #[arg(long)]
    pub no_spoon: bool,
}

#[derive(Serialize)]
struct Report<'a> {
    food: &'a str,
    scene: String,
    rate_hz: f64,
    solver_iterations: usize,
    radius_m: f64,
    shape: GrainShape,
    /// Absent: rapier's default contacts (30 Hz, 60 Hz against fixed bodies).
    #[serde(skip_serializing_if = "Option::is_none")]
    contact_natural_frequency_hz: Option<f64>,
    /// Absent: rapier's default damping ratio 10.
    #[serde(skip_serializing_if = "Option::is_none")]
    contact_damping_ratio: Option<f64>,
    friction: f64,
    angular_damping: f64,
    rolling_friction: Option<f64>,
    repose: &'a Repose,
    repose_target: Option<Target>,
    repose_inside: Option<bool>,
    bulk: Option<&'a calibrate::Bulk>,
    bulk_target: Target,
    bulk_inside: Option<bool>,
    /// The cup did not overflow: the fill fraction is a lower bound.
    bulk_is_lower_bound: Option<bool>,
    spoon: Option<&'a SpoonTest>,
    /// No measured target is known for the spoon test (none in the sources we have).
    spoon_target: Option<Target>,
}

/// Runs `psps calibrate`.
pub fn execute(args: &CalibrateArgs) -> Result<u8> {
    let (loc, mut cfg) = crate::task::rice::rice_scene(&args.scene, "calibrate")?;
    if !cfg.food_presets.contains_key(&args.food) {
        return Err(bad_input(format!(
            "--food {}: {} has no such preset (it defines {})",
            args.food,
            loc.path.display(),
            cfg.food_presets
                .keys()
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    if args.grains < 50 {
        return Err(bad_input(format!(
            "--grains {}: at least 50 grains are needed for a heap",
            args.grains
        )));
    }
    cfg.set_food(&args.food);
    let shape = match args.shape.as_deref() {
        None => None,
        Some("sphere") => Some(GrainShape::Sphere),
        Some("clump2") => Some(GrainShape::Clump2),
        Some("clump3") => Some(GrainShape::Clump3),
        Some(other) => {
            return Err(bad_input(format!(
                "--shape {other}: expected sphere, clump2 or clump3"
            )))
        }
    };
    for (flag, v) in [
        ("--radius", args.radius),
        ("--angular-damping", args.angular_damping),
        ("--contact-hz", args.contact_hz),
        ("--contact-damping", args.contact_damping),
    ] {
        if let Some(v) = v {
            if !(v.is_finite() && v >= 0.0)
                || (v == 0.0 && flag != "--angular-damping" && flag != "--contact-damping")
            {
                return Err(bad_input(format!(
                    "{flag} {v}: expected a finite number > 0{}",
                    if flag == "--angular-damping" || flag == "--contact-damping" {
                        " (or 0)"
                    } else {
                        ""
                    }
                )));
            }
        }
    }
    {
        let f = cfg.food_presets.get_mut(&args.food).expect("checked above");
        if let Some(sh) = shape {
            let old = f.shape.balls() as f64;
            f.shape = sh;
            f.radius *= (old / sh.balls() as f64).cbrt();
        }
        if let Some(r) = args.radius {
            f.radius = r;
        }
        if let Some(d) = args.angular_damping {
            f.angular_damping = d;
        }
    }
    if args.contact_hz.is_some() {
        cfg.physics.contact_natural_frequency = args.contact_hz;
    }
    if args.contact_damping.is_some() {
        cfg.physics.contact_damping_ratio = args.contact_damping;
    }
    if let Some(mu) = args.rolling_friction {
        let f = cfg.food_presets.get_mut(&args.food).expect("checked above");
        if mu > 0.0 {
            f.rolling_friction = Some(mu);
            f.angular_damping = 0.0;
        } else {
            f.rolling_friction = None;
        }
    }
    let scene = RiceScene::spoon_only(cfg, &loc.path).map_err(|e| {
        bad_input(format!(
            "{e} (with --food {}{}{})",
            args.food,
            args.rolling_friction
                .map_or(String::new(), |m| format!(", --rolling-friction {m}")),
            if args.shape.is_some()
                || args.radius.is_some()
                || args.angular_damping.is_some()
                || args.contact_hz.is_some()
                || args.contact_damping.is_some()
            {
                " and the shape/radius/damping/contact flags"
            } else {
                ""
            }
        ))
    })?;
    let cfg = scene.config();
    let food = cfg.food().clone();
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("calibrate-{}", args.food)));
    std::fs::create_dir_all(out.join("repose"))
        .map_err(|e| internal(format!("creating {}", out.display()), e))?;
    println!(
        "psps calibrate: food {:?} of {} at {} Hz, {} solver iterations, contacts {}: {} of r {} mm, friction {}, angular damping {}, rolling friction {}",
        args.food,
        loc.path.display(),
        cfg.physics.rate_hz,
        cfg.physics.solver_iterations,
        match (cfg.physics.contact_natural_frequency, cfg.physics.contact_damping_ratio) {
            (None, None) => "rapier's defaults".to_string(),
            (f, z) => format!(
                "{} Hz, damping ratio {}",
                f.map_or("30".into(), |f| f.to_string()),
                z.map_or("10".into(), |z| z.to_string())
            ),
        },
        match food.shape.balls() {
            1 => "spheres".to_string(),
            n => format!("clumps of {n} balls"),
        },
        food.radius * 1e3,
        food.friction,
        food.angular_damping,
        food.rolling_friction
            .map_or("none".to_string(), |m| m.to_string())
    );
    let repose = calibrate::angle_of_repose(
        &scene,
        &food,
        &ReposeOptions {
            grains: args.grains,
            seed: args.seed,
            ..ReposeOptions::default()
        },
    );
    let target = calibrate::repose_target(&args.food);
    let inside = match (repose.angle_deg, &target) {
        (Some(a), Some(t)) => Some(t.contains(a)),
        (None, Some(_)) => Some(false),
        _ => None,
    };
    println!(
        "  angle of repose: {} (flank fit over {}; cone through the peak and the plate rim {:.1} deg), heap {:.1} mm high, {} of {} grains on a {:.1} mm plate; {:.1} s simulated in {:.1} s",
        repose
            .angle_deg
            .map_or("no heap".to_string(), |a| format!("{a:.1} deg")),
        repose.fit.map_or("-".to_string(), |f| format!(
            "{} bins, {:.0}-{:.0} mm from the axis",
            f.bins,
            f.from * 1e3,
            f.to * 1e3
        )),
        repose.cone_angle_deg,
        repose.height_m * 1e3,
        repose.on_plate,
        repose.poured,
        repose.plate_radius_m * 1e3,
        repose.sim_time_s,
        repose.wall_time_s
    );
    match (&target, inside) {
        (Some(t), Some(i)) => println!(
            "    target {:.0}-{:.0} deg: {} ({})",
            t.lo,
            t.hi,
            if i { "inside" } else { "OUTSIDE" },
            t.source
        ),
        _ => println!(
            "    target: none known for {:?} (no measured angle of repose found)",
            args.food
        ),
    }
    write_grains(&out.join("repose").join("grains.csv"), &repose.grains)?;
    write_figure(
        &HeapFigure {
            repose: &repose,
            food: &args.food,
            target: target.as_ref(),
        },
        (900, 560),
        &out.join("repose").join("heap.png"),
        &out.join("repose").join("heap.svg"),
    )?;
    let bulk_target = calibrate::loose_fill_target();
    let bulk = if args.no_bulk {
        None
    } else {
        let b = calibrate::loose_bulk_density(&scene, args.seed)
            .map_err(|e| internal("setting up the bulk-density cup", e))?;
        std::fs::create_dir_all(out.join("bulk"))
            .map_err(|e| internal(format!("creating {}", out.display()), e))?;
        write_grains(&out.join("bulk").join("grains.csv"), &b.grains)?;
        // every grain poured stayed in the cup: it did not overflow, and the
        // fill fraction is only a lower bound
        let bound = if b.overflowed { "" } else { "at least " };
        println!(
            "  loose fill fraction: {bound}{:.3} (bulk density {bound}{:.0} kg/m^3 at {} kg/m^3 per grain), {} grains in the cup struck level of {} poured ({}; {} struck off or spilled); core of the pile before the strike {}; {:.1} s",
            b.fill_fraction,
            b.bulk_density,
            food.density,
            b.in_cup,
            b.poured,
            if b.overflowed { "it overflowed" } else { "it did NOT overflow" },
            b.struck_off,
            b.core_fill_fraction
                .map_or("-".to_string(), |f| format!("{f:.3}")),
            b.wall_time_s
        );
        println!(
            "    target {:.3}-{:.2}: {} ({})",
            bulk_target.lo,
            bulk_target.hi,
            if bulk_target.contains(b.fill_fraction) {
                "inside"
            } else {
                "OUTSIDE"
            },
            bulk_target.source
        );
        Some(b)
    };
    let spoon = if args.no_spoon {
        None
    } else {
        let sp = calibrate::spoon_test(
            &scene,
            &food,
            &SpoonOptions {
                seed: args.seed,
                ..SpoonOptions::default()
            },
        );
        std::fs::create_dir_all(out.join("spoon"))
            .map_err(|e| internal(format!("creating {}", out.display()), e))?;
        write_grains(&out.join("spoon").join("grains.csv"), &sp.grains)?;
        let angle = |a: Option<f64>| {
            a.map_or("never (up to 90 deg)".to_string(), |a| {
                format!("{a:.1} deg")
            })
        };
        println!(
            "  spoon test: a level spoon heaped with {} grains ({} poured) and held still {:.1} s keeps {:.2} g ({:.2} g below the rim, {:.2} g heaped above it); tilted tip down at {} deg/s the heap slides at {} (a tenth gone), half is gone at {}; {:.1} s simulated in {:.1} s",
            sp.held,
            sp.poured,
            sp.hold_s,
            sp.held_g,
            sp.level_g,
            sp.held_g - sp.level_g,
            sp.tilt_rate_deg_s,
            angle(sp.slide_angle_deg),
            angle(sp.half_gone_angle_deg),
            sp.sim_time_s,
            sp.wall_time_s
        );
        println!("    target: none known (no measured heaped-spoon mass or sliding angle in the sources we have)");
        Some(sp)
    };
    let report = Report {
        food: &args.food,
        scene: loc.path.display().to_string(),
        rate_hz: cfg.physics.rate_hz,
        solver_iterations: cfg.physics.solver_iterations,
        radius_m: food.radius,
        shape: food.shape,
        contact_natural_frequency_hz: cfg.physics.contact_natural_frequency,
        contact_damping_ratio: cfg.physics.contact_damping_ratio,
        friction: food.friction,
        angular_damping: food.angular_damping,
        rolling_friction: food.rolling_friction,
        repose: &repose,
        repose_target: target.clone(),
        repose_inside: inside,
        bulk: bulk.as_ref(),
        bulk_inside: bulk.as_ref().map(|b| bulk_target.contains(b.fill_fraction)),
        bulk_target,
        bulk_is_lower_bound: bulk.as_ref().map(|b| !b.overflowed),
        spoon: spoon.as_ref(),
        spoon_target: None,
    };
    let path = out.join("calibrate.json");
    let text = serde_json::to_string_pretty(&report)
        .map_err(|e| internal("serializing calibrate.json", e))?;
    std::fs::write(&path, text + "\n")
        .map_err(|e| internal(format!("writing {}", path.display()), e))?;
    println!("  wrote {}", out.display());
    Ok(crate::exit::OK)
}

fn write_grains(path: &Path, rows: &[GrainRow]) -> Result<()> {
    let write = || -> std::io::Result<()> {
        let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(f, "x,y,z,radius")?;
        for g in rows {
            writeln!(f, "{},{},{},{}", g[0], g[1], g[2], g[3])?;
        }
        f.flush()
    };
    write().map_err(|e| internal(format!("writing {}", path.display()), e))
}

/// The heap: every grain as (distance from the axis, height), the surface
/// profile and the fitted flank.
struct HeapFigure<'a> {
    repose: &'a Repose,
    food: &'a str,
    target: Option<&'a Target>,
}

impl Figure for HeapFigure<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
        let rp = self.repose;
        root.fill(&WHITE).map_err(e)?;
        let xmax = rp.plate_radius_m * 1e3 * 1.1;
        // the profile is the grains' tops above the plate; the heap's height
        // is counted above the glued base layer, so its peak is the profile's top
        let peak = rp.peak_z_m * 1e3;
        let ymax = (peak * 1.2).max(10.0).max(xmax * 0.3);
        let title = format!(
            "{}: heap profile, angle of repose {}",
            self.food,
            rp.angle_deg
                .map_or("- (no heap)".to_string(), |a| format!("{a:.1} deg"))
        );
        let mut c = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(0f64..xmax, 0f64..ymax)
            .map_err(e)?;
        c.configure_mesh()
            .x_desc("distance from the funnel axis (mm)")
            .y_desc("height above the plate (mm)")
            .draw()
            .map_err(e)?;
        let grey = RGBColor(150, 150, 150);
        c.draw_series(rp.grains.iter().map(|g| {
            let rho = (g[0] * g[0] + g[1] * g[1]).sqrt() * 1e3;
            Circle::new((rho, g[2] * 1e3), 1, grey.filled())
        }))
        .map_err(e)?
        .label("grains (centres)")
        .legend(move |(x, y)| Circle::new((x + 9, y), 3, grey.filled()));
        c.draw_series(LineSeries::new(
            rp.profile.iter().map(|(x, h)| (x * 1e3, h * 1e3)),
            BLACK.stroke_width(2),
        ))
        .map_err(e)?
        .label("surface (highest grain top per bin)")
        .legend(line_key(BLACK.stroke_width(2)));
        if let Some(f) = rp.fit {
            let line = [f.from, f.to].map(|x| (x * 1e3, (f.a + f.b * x) * 1e3));
            c.draw_series(LineSeries::new(line, RED.stroke_width(3)))
                .map_err(e)?
                .label(format!("flank fit: {:.1} deg", (-f.b).atan().to_degrees()))
                .legend(line_key(RED.stroke_width(3)));
        }
        if let Some(t) = self.target {
            let blue = RGBColor(40, 90, 200);
            for deg in [t.lo, t.hi] {
                // target slopes drawn from the peak
                let h0 = peak;
                let run = h0 / deg.to_radians().tan();
                c.draw_series(LineSeries::new(
                    [
                        (0.0, h0),
                        (run.min(xmax), h0 - run.min(xmax) * deg.to_radians().tan()),
                    ],
                    blue.stroke_width(1),
                ))
                .map_err(e)?;
            }
            c.draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                .map_err(e)?
                .label(format!("target {:.0}-{:.0} deg from the peak", t.lo, t.hi))
                .legend(line_key(blue.stroke_width(1)));
        }
        draw_legend(&mut c, SeriesLabelPosition::UpperRight)
    }
}
