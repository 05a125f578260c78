//! `psps compare`: how well two teachers agree.
//!
//! - `psps compare --verdicts A.jsonl --against B.jsonl`: pairs the two files'
//!   verdicts on shared candidate ids (and seeds; the k-th verdict on a
//!   candidate in A with the k-th in B).
//! - `psps compare --verdicts A.jsonl [--scene S]`: re-judges each candidate
//!   stored in A with the scene's oracle (the scene recorded in A unless
//!   `--scene` is given) and compares A with the oracle.
//!
//! A is the reference (usually the human). Reported: agreement rate,
//! confusion matrix, Cohen's kappa, and, when the other side measured a mass
//! (`--mass-key`, default `target_mass_g`) and the demo's mass is known, the
//! fraction `f` such that "mass >= f x demo mass" best matches A, with a
//! figure of the mass against A's verdict (PNG + SVG). Files go to `--out`
//! (default `<folder of A>/compare/`): `compare.json`, `compare_mass.png`,
//! `compare_mass.svg`, and, when re-judging, `rejudged.jsonl` (the oracle's
//! verdicts, usable later with `--against`). `--json` prints the report as
//! JSON on stdout instead of text.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use anyhow::{anyhow, Context, Result};
use plotters::prelude::*;
use psps::{Query, Teacher, TeacherError, Trajectory};
use psps_oracles::agreement::{
    best_threshold, confusion_of, pair_records, Confusion, MassSample, ThresholdFit, ThresholdGrid,
};
use psps_oracles::measurements::Measurement;
use psps_oracles::verdicts::{read_verdicts, VerdictRecord, VerdictWriter};
use serde::Serialize;

use crate::exit::bad_input;
use crate::scene::Scene;
use crate::task::{Overrides, Task};

/// Command-line arguments of `psps compare`.
#[derive(Debug, Clone, clap::Args)]
pub struct CompareArgs {
    /// The reference verdicts (usually a human's): a verdicts.jsonl file.
    #[arg(long, value_name = "FILE")]
    pub verdicts: PathBuf,
    /// A second verdict file, compared on shared candidate ids instead of re-judging.
    #[arg(long, value_name = "FILE2")]
    pub against: Option<PathBuf>,
    /// The scene whose oracle re-judges the candidates (a scene name or file;
    /// default: the scene recorded in the verdicts).
    #[arg(long, value_name = "S", conflicts_with = "against")]
    pub scene: Option<String>,
    /// Print the report as JSON on stdout instead of text.
    #[arg(long)]
    pub json: bool,
    /// Folder for compare.json, the figure and rejudged.jsonl (default: <folder of FILE>/compare).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// The measurement that holds the other teacher's mass in the target (g).
    #[arg(long, value_name = "KEY", default_value = "target_mass_g")]
    pub mass_key: String,
    /// The demo's mass (g) for the threshold fit (default: a `demo_mass_g`
    /// measurement in the records, else the oracle's weighing of the demo).
    #[arg(long, value_name = "G")]
    pub demo_mass: Option<f64>,
    /// rice-serving re-judging: the oracle's success threshold, a fraction of the demo's
    /// mass (as `psps run --threshold`; the best-matching fraction is reported regardless)
    /// [default: the recorded one, else 0.5].
    #[arg(long, value_name = "F", conflicts_with = "against")]
    pub threshold: Option<f64>,
    /// rice-serving re-judging: the pile seed the candidates were shown with (as
    /// `psps run --seed`; 0 = the scene's settled pile) [default: the recorded one, else 0].
    #[arg(long, value_name = "S", conflicts_with = "against")]
    pub seed: Option<u64>,
}

/// What re-judging a scene's candidates needs.
pub struct Rejudge {
    /// The setup the oracle judges in (stamped on every re-judged record).
    pub provenance: psps_oracles::provenance::Provenance,
    /// The scene's automated oracle.
    pub teacher: Box<dyn Teacher>,
    /// The scene's demonstration (the queries' `demo`).
    pub demo: Trajectory,
    /// The demo's mass (g), if the oracle knows it (the scale oracle caches it).
    pub demo_mass_g: Option<f64>,
}

/// The task that re-judges candidates of a scene (named `name`):
/// `feeding-2d` with the scene's demo (its `demo` file, else the generator's
/// demo for its seed) unless `overrides` say otherwise; `rice-serving` as
/// the overrides say (threshold, seed, demo, URDF, physics, food).
pub fn rejudge_task(name: &str, scene: Scene, overrides: &Overrides) -> Result<Task> {
    let mut o = overrides.clone();
    if let Scene::Feeding2d(s2) = &scene {
        if s2.demo.is_none() && o.demo.is_none() && o.demo_seed.is_none() {
            o.demo_seed = Some(s2.generator.seed());
        }
    }
    Ok(Task::from_scene(
        name,
        scene,
        &o,
        psps::CandidateFactory::default(),
    )?)
}

/// Builds the oracle that re-judges candidates from a task: the 2D
/// geometric oracle, or the scale oracle (success iff the target bowl gets
/// the task's threshold x the demo's mass) on the pile of the task's seed
/// (as `psps run --seed`), with the
/// demo weighed once ([`Rejudge::demo_mass_g`]).
pub fn build_oracle(task: Task) -> Result<Rejudge> {
    match task {
        Task::Feeding2d(t) => Ok(Rejudge {
            provenance: t.provenance().clone(),
            teacher: Box::new(t.oracle()),
            demo: t.demo().clone(),
            demo_mass_g: None,
        }),
        Task::RiceServing(task) => {
            let path = task.scene_file().to_path_buf();
            let t = std::time::Instant::now();
            let oracle = task.oracle()?.with_hook(Box::new(|a, _| {
                if let Some(i) = a.iteration {
                    eprintln!(
                        "compare: re-judged iteration {} (delta {}): {:.2} g in the target, {}",
                        i + 1,
                        crate::figures::fmt_delta(a.delta),
                        a.summary.target_mass_g,
                        if a.success { "success" } else { "failure" }
                    );
                }
            }));
            let r = Rejudge::rice(&task, oracle, &path.display().to_string())?;
            eprintln!(
                "compare: {}: pile settled and demo weighed ({:.2} g) in {:.1} s; re-judging at {:.0}% of it",
                path.display(),
                r.demo_mass_g.unwrap_or(f64::NAN),
                t.elapsed().as_secs_f64(),
                task.threshold() * 100.0
            );
            Ok(r)
        }
    }
}

impl Rejudge {
    /// Re-judging on a rice-serving task with `oracle` (the task's scale
    /// oracle, on its pile or a copy): the demo weighed once; a demo that
    /// cannot be weighed is bad input, `context: the demo: ...`.
    pub fn rice(
        task: &crate::task::RiceTask,
        mut oracle: psps_oracles::scale::ScaleOracle<'static>,
        context: &str,
    ) -> Result<Self> {
        let demo_mass = oracle
            .demo_mass_g(task.perturb_seed())
            .map_err(|e| bad_input(format!("{context}: the demo: {e}")))?;
        Ok(Rejudge {
            provenance: task.provenance().clone(),
            teacher: Box::new(oracle),
            demo: task.demo().clone(),
            demo_mass_g: Some(demo_mass),
        })
    }
}

/// The task that re-judges the records `a` of `file`: the setup they
/// recorded (re-created, refused naming the field if it cannot be), or with
/// `--scene` (or records without provenance) that scene as it is.
fn recorded_task(args: &CompareArgs, a: &[VerdictRecord]) -> Result<(String, Task)> {
    use crate::task::recreate;
    let recorded = recreate::recorded(a, &args.verdicts)?;
    let (name, task) = match (&args.scene, recorded) {
        (None, Some(p)) => {
            let r = recreate::recreate(&p)?;
            let loc = crate::scene::Located {
                path: r.scene_file.clone(),
                name: single_scene(a, &args.verdicts)?,
            };
            let scene = crate::scene::load(&loc)?;
            let mut o = r.overrides;
            if let Some(path) = r.urdf {
                o.urdf = crate::run::args::urdf_override(&crate::bridge::UrdfArgs {
                    urdf: Some(path),
                    ..Default::default()
                })?;
            }
            let mut expected = p;
            if let Some(t) = args.threshold {
                o.threshold = Some(t);
                expected.threshold = expected.threshold.map(|_| t);
            }
            if let Some(seed) = args.seed {
                o.seed = Some(seed);
                expected.pile_seed = expected.pile_seed.map(|_| seed);
            }
            let task = rejudge_task(&loc.name, scene, &o)?;
            recreate::check(&expected, task.provenance())?;
            (loc.name, task)
        }
        (scene_arg, _) => {
            let scene_name = match scene_arg {
                Some(s) => s.clone(),
                None => single_scene(a, &args.verdicts)?,
            };
            let loc = crate::scene::locate(&scene_name)?;
            let scene = crate::scene::load(&loc)?;
            let o = Overrides {
                threshold: Some(
                    args.threshold
                        .unwrap_or(crate::task::rice::DEFAULT_THRESHOLD),
                ),
                seed: Some(args.seed.unwrap_or(0)),
                ..Overrides::default()
            };
            (scene_name, rejudge_task(&loc.name, scene, &o)?)
        }
    };
    // Before any physics: the stored candidates must drive the scene's channels.
    for r in a {
        if let Some(c) = &r.candidate {
            let what = format!(
                "{}: candidate {} (iteration {})",
                args.verdicts.display(),
                r.candidate_id,
                r.iteration
            );
            task.check_channels(c, &what).map_err(|e| {
                bad_input(format!(
                    "{e}: these verdicts are from another scene (choose it with --scene)"
                ))
            })?;
        }
    }
    Ok((name, task))
}

/// One candidate on which the two teachers disagree.
#[derive(Debug, Clone, Serialize)]
pub struct Disagreement {
    /// [`Trajectory::content_hash`].
    pub candidate_id: String,
    /// Iteration in the reference run.
    pub iteration: usize,
    /// The candidate's delta (rad or px).
    pub delta: f64,
    /// The reference's verdict.
    pub reference_success: bool,
    /// The other teacher's verdict.
    pub other_success: bool,
    /// The other teacher's mass (g), if measured.
    pub mass_g: Option<f64>,
}

/// The report (`compare.json`, and stdout with `--json`).
#[derive(Debug, Clone, Serialize)]
pub struct CompareReport {
    /// `files` (two verdict files) or `rejudge` (the oracle re-judged A).
    pub mode: String,
    /// The reference verdict file.
    pub verdicts: String,
    /// The other verdict file (`files` mode) or `rejudged.jsonl` (`rejudge` mode).
    pub against: Option<String>,
    /// The scene file (`rejudge` mode).
    pub scene: Option<String>,
    /// The reference's teacher name(s), comma-separated.
    pub reference_teacher: String,
    /// The other teacher's name(s).
    pub other_teacher: String,
    /// Verdicts paired.
    pub pairs: usize,
    /// Reference verdicts without a partner (in rejudge mode: on a candidate stored nowhere).
    pub unpaired_reference: usize,
    /// Other verdicts without a partner.
    pub unpaired_other: usize,
    /// `(TP + TN) / pairs`.
    pub agreement: Option<f64>,
    /// Agreement expected by chance from the marginals.
    pub expected_agreement: Option<f64>,
    /// Cohen's kappa (`null`: undefined, see `kappa_note`).
    pub kappa: Option<f64>,
    /// Why kappa is undefined, if it is.
    pub kappa_note: Option<String>,
    /// Reference = rows, positive = success.
    pub confusion: Confusion,
    /// The measurement read as mass (g).
    pub mass_key: String,
    /// The demo's mass (g), if known.
    pub demo_mass_g: Option<f64>,
    /// Where the demo mass came from (`--demo-mass`, `records`, `oracle`).
    pub demo_mass_source: Option<String>,
    /// The best-matching threshold fraction, if masses were available.
    pub threshold: Option<ThresholdFit>,
    /// Why there is no threshold fit, if there is none.
    pub threshold_note: Option<String>,
    /// The logistic psychometric fit of the reference's verdicts against
    /// the mass fraction ([`crate::teacher_fit`]), if one exists.
    pub logistic: Option<psps_oracles::teachers::LogisticFit>,
    /// Why there is no logistic fit, if there is none.
    pub logistic_note: Option<String>,
    /// The candidates the two disagree on.
    pub disagreements: Vec<Disagreement>,
    /// Files written.
    pub files: Vec<String>,
}

/// Runs `psps compare`.
pub fn compare(args: &CompareArgs) -> Result<()> {
    if let Some(t) = args.threshold.filter(|t| !(*t > 0.0 && *t <= 1.0)) {
        return Err(bad_input(format!(
            "--threshold: expected a fraction in (0, 1], found {t}"
        )));
    }
    if let Some(m) = args.demo_mass {
        if !(m.is_finite() && m > 0.0) {
            return Err(bad_input(format!(
                "--demo-mass: expected a positive mass in g, found {m}"
            )));
        }
    }
    let a = read_verdicts(&args.verdicts).map_err(|e| bad_input(format!("--verdicts: {e}")))?;
    if a.is_empty() {
        return Err(bad_input(format!(
            "--verdicts {}: no verdicts in the file",
            args.verdicts.display()
        )));
    }
    let out_dir = args.out.clone().unwrap_or_else(|| {
        args.verdicts
            .parent()
            .unwrap_or(Path::new(""))
            .join("compare")
    });
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let mut files = Vec::new();

    let (b, mode, against, scene, oracle_demo_mass) = match &args.against {
        Some(path) => {
            let b = read_verdicts(path).map_err(|e| bad_input(format!("--against: {e}")))?;
            if b.is_empty() {
                return Err(bad_input(format!(
                    "--against {}: no verdicts in the file",
                    path.display()
                )));
            }
            (b, "files", path.display().to_string(), None, None)
        }
        None => {
            let (scene_name, task) = recorded_task(args, &a)?;
            let scene_file = task.scene_file().display().to_string();
            let mut rj = build_oracle(task)?;
            let path = out_dir.join("rejudged.jsonl");
            let b = rejudge(&a, &mut rj, &scene_name, &path)?;
            files.push(path.display().to_string());
            let demo_mass = match rj.demo_mass_g {
                Some(m) => Some(m),
                // Weigh the demo only if its mass is needed and known nowhere else.
                None if args.demo_mass.is_none()
                    && b.iter()
                        .any(|r| r.measurements.contains_key(&args.mass_key))
                    && !a
                        .iter()
                        .chain(&b)
                        .any(|r| r.measurements.contains_key(Measurement::DemoMassG.key())) =>
                {
                    weigh_demo(&mut rj, &args.mass_key)?
                }
                None => None,
            };
            (
                b,
                "rejudge",
                path.display().to_string(),
                Some(scene_file),
                demo_mass,
            )
        }
    };

    let pairing = pair_records(&a, &b);
    let confusion = confusion_of(&a, &b, &pairing);
    let mass_of = |r: &VerdictRecord| r.measurements.get(&args.mass_key).copied();
    let pair_mass = |i: usize, j: usize| mass_of(&b[j]).or_else(|| mass_of(&a[i]));

    let (demo_mass_g, demo_mass_source) = if let Some(m) = args.demo_mass {
        (Some(m), Some("--demo-mass".to_string()))
    } else if let Some(m) = a
        .iter()
        .chain(&b)
        .find_map(|r| r.measurements.get(Measurement::DemoMassG.key()).copied())
    {
        (Some(m), Some("records".to_string()))
    } else {
        (
            oracle_demo_mass,
            oracle_demo_mass.map(|_| "oracle".to_string()),
        )
    };

    let samples: Vec<MassSample> = pairing
        .pairs
        .iter()
        .filter_map(|&(i, j)| {
            pair_mass(i, j).map(|m| MassSample {
                reference_success: a[i].success,
                mass_g: m,
            })
        })
        .collect();
    let (threshold, threshold_note) = if samples.is_empty() {
        (
            None,
            Some(format!(
                "no `{}` measurement on the paired verdicts: no threshold fit",
                args.mass_key
            )),
        )
    } else if let Some(dm) = demo_mass_g {
        match best_threshold(&samples, dm, &ThresholdGrid::default()) {
            Ok(fit) => (Some(fit), None),
            Err(e) => (None, Some(e.to_string())),
        }
    } else {
        (
            None,
            Some("the demo's mass is unknown (give --demo-mass G): no threshold fit".into()),
        )
    };

    let disagreements: Vec<Disagreement> = pairing
        .pairs
        .iter()
        .filter(|&&(i, j)| a[i].success != b[j].success)
        .map(|&(i, j)| Disagreement {
            candidate_id: a[i].candidate_id.clone(),
            iteration: a[i].iteration,
            delta: a[i].delta,
            reference_success: a[i].success,
            other_success: b[j].success,
            mass_g: pair_mass(i, j),
        })
        .collect();

    let kappa = confusion.kappa();
    let kappa_note = match (kappa, confusion.total()) {
        (Some(_), _) => None,
        (None, 0) => Some("no paired verdicts".to_string()),
        (None, _) => Some(
            "undefined: both teachers gave the same single answer to every candidate \
             (chance agreement p_e = 1)"
                .to_string(),
        ),
    };

    if !samples.is_empty() {
        let png = out_dir.join("compare_mass.png");
        let svg = out_dir.join("compare_mass.svg");
        let points: Vec<(bool, bool, f64)> = pairing
            .pairs
            .iter()
            .filter_map(|&(i, j)| pair_mass(i, j).map(|m| (a[i].success, b[j].success, m)))
            .collect();
        let fig = MassFigure {
            points: &points,
            demo_mass_g,
            fit: threshold.as_ref(),
            reference: teacher_names(&a),
            other: teacher_names(&b),
            mass_key: &args.mass_key,
        };
        write_mass_figure(&fig, &png, &svg)?;
        files.push(png.display().to_string());
        files.push(svg.display().to_string());
    }

    let (logistic, logistic_note) = crate::teacher_fit::logistic_of(&samples, demo_mass_g);
    if let (Some(f), Some(dm)) = (&logistic, demo_mass_g) {
        files.extend(crate::teacher_fit::write_figure(
            &samples,
            dm,
            f,
            &teacher_names(&a),
            &out_dir,
        )?);
    }

    let json_path = out_dir.join("compare.json");
    files.push(json_path.display().to_string());
    let report = CompareReport {
        mode: mode.to_string(),
        verdicts: args.verdicts.display().to_string(),
        against: Some(against),
        scene,
        reference_teacher: teacher_names(&a),
        other_teacher: teacher_names(&b),
        pairs: pairing.pairs.len(),
        unpaired_reference: pairing.only_a.len(),
        unpaired_other: pairing.only_b.len(),
        agreement: confusion.agreement(),
        expected_agreement: confusion.expected_agreement(),
        kappa,
        kappa_note,
        confusion,
        mass_key: args.mass_key.clone(),
        demo_mass_g,
        demo_mass_source,
        threshold,
        threshold_note,
        logistic,
        logistic_note,
        disagreements,
        files,
    };
    let json = serde_json::to_string_pretty(&report)?;
    std::fs::write(&json_path, format!("{json}\n"))
        .with_context(|| format!("writing {}", json_path.display()))?;
    if args.json {
        println!("{json}");
    } else {
        print!("{}", report_text(&report));
    }
    Ok(())
}

/// The one scene all records name, or an error asking for `--scene`.
fn single_scene(records: &[VerdictRecord], file: &Path) -> Result<String> {
    let mut scenes: Vec<&str> = records.iter().map(|r| r.scene.as_str()).collect();
    scenes.sort_unstable();
    scenes.dedup();
    match scenes.as_slice() {
        [one] => Ok(one.to_string()),
        many => Err(bad_input(format!(
            "{}: the verdicts name {} scenes ({}): choose one with --scene",
            file.display(),
            many.len(),
            many.join(", ")
        ))),
    }
}

/// Re-judges every verdict of `a` whose candidate is stored (on its own line
/// or on another line with the same id); returns the oracle's records (also
/// written to `path`). Verdicts on candidates stored nowhere are left out
/// (they show as unpaired).
pub fn rejudge(
    a: &[VerdictRecord],
    rj: &mut Rejudge,
    scene: &str,
    path: &Path,
) -> Result<Vec<VerdictRecord>> {
    let mut stored: HashMap<&str, &Trajectory> = HashMap::new();
    for r in a {
        if let Some(c) = &r.candidate {
            stored.entry(r.candidate_id.as_str()).or_insert(c);
        }
    }
    let mut writer = VerdictWriter::create(path)?;
    let mut out = Vec::new();
    let mut skipped = 0;
    let name = rj.teacher.name();
    for r in a {
        let Some(candidate) = stored.get(r.candidate_id.as_str()).copied() else {
            skipped += 1;
            continue;
        };
        let query = Query {
            iteration: r.iteration,
            delta: r.delta,
            candidate,
            demo: &rj.demo,
        };
        let verdict = match r.seed {
            Some(seed) => rj.teacher.judge_seeded(&query, seed),
            None => rj.teacher.judge(&query),
        };
        let verdict = match verdict {
            Ok(v) => v,
            Err(TeacherError::Stopped(why)) => {
                eprintln!("compare: the oracle stopped ({why}); comparing what was judged");
                break;
            }
            Err(e) => {
                return Err(anyhow!(e).context(format!(
                    "re-judging candidate {} (iteration {}, delta {})",
                    r.candidate_id, r.iteration, r.delta
                )))
            }
        };
        let mut rec = VerdictRecord::new(scene, &name, &query, &verdict, SystemTime::now());
        rec.seed = r.seed;
        rec.provenance = Some(rj.provenance.clone());
        writer.append(&rec)?;
        out.push(rec);
    }
    if skipped > 0 {
        eprintln!(
            "compare: {skipped} verdict(s) are on candidates stored nowhere in the file and were not re-judged"
        );
    }
    Ok(out)
}

/// The demo's mass (g) as the oracle weighs it (`None` if it reports none).
fn weigh_demo(rj: &mut Rejudge, mass_key: &str) -> Result<Option<f64>> {
    let demo = rj.demo.clone();
    let v = rj
        .teacher
        .judge(&Query {
            iteration: 0,
            delta: 0.0,
            candidate: &demo,
            demo: &demo,
        })
        .map_err(|e| anyhow!(e).context("weighing the demo with the oracle"))?;
    Ok(v.measurements.get(mass_key).copied())
}

fn teacher_names(records: &[VerdictRecord]) -> String {
    let mut v: Vec<&str> = records.iter().map(|r| r.teacher.as_str()).collect();
    v.sort_unstable();
    v.dedup();
    if v.is_empty() {
        "(none)".into()
    } else {
        v.join(",")
    }
}

fn pct(x: Option<f64>) -> String {
    x.map_or("n/a".into(), |x| format!("{:.1}%", 100.0 * x))
}

/// The text report (stdout without `--json`).
pub fn report_text(r: &CompareReport) -> String {
    use std::fmt::Write as _;
    let mut t = String::new();
    let other = if r.mode == "rejudge" {
        format!("the {} oracle re-judging them", r.other_teacher)
    } else {
        format!(
            "{} ({})",
            r.against.as_deref().unwrap_or("?"),
            r.other_teacher
        )
    };
    let _ = writeln!(
        t,
        "compare: {} ({}) against {}",
        r.verdicts, r.reference_teacher, other
    );
    let _ = writeln!(
        t,
        "paired: {} verdict(s); unpaired: {} reference, {} other",
        r.pairs, r.unpaired_reference, r.unpaired_other
    );
    let c = &r.confusion;
    let _ = writeln!(
        t,
        "agreement: {} ({} of {}), chance agreement {}",
        pct(r.agreement),
        c.tp + c.tn,
        c.total(),
        pct(r.expected_agreement)
    );
    match (r.kappa, &r.kappa_note) {
        (Some(k), _) => {
            let _ = writeln!(t, "Cohen's kappa: {k:.3}");
        }
        (None, note) => {
            let _ = writeln!(
                t,
                "Cohen's kappa: {}",
                note.as_deref().unwrap_or("undefined")
            );
        }
    }
    let w = r.reference_teacher.len().max(8);
    let _ = writeln!(
        t,
        "confusion (rows: {}, columns: {}):",
        r.reference_teacher, r.other_teacher
    );
    let _ = writeln!(t, "  {:w$}  {:>8}  {:>8}", "", "success", "failure");
    let _ = writeln!(t, "  {:w$}  {:>8}  {:>8}", "success", c.tp, c.fn_);
    let _ = writeln!(t, "  {:w$}  {:>8}  {:>8}", "failure", c.fp, c.tn);
    match (&r.threshold, &r.threshold_note) {
        (Some(f), _) => {
            let _ = writeln!(
                t,
                "best threshold: mass >= {:.3} x demo mass {:.3} g (= {:.3} g); \
                 agreement {} ({} of {}), kappa {}; best interval [{:.2}, {:.2}]{}",
                f.fraction,
                f.demo_mass_g,
                f.fraction * f.demo_mass_g,
                pct(Some(f.agreement)),
                f.agreements,
                f.total,
                f.kappa.map_or("undefined".into(), |k| format!("{k:.3}")),
                f.interval.0,
                f.interval.1,
                if f.best_intervals.len() > 1 {
                    format!(" (one of {} tied intervals)", f.best_intervals.len())
                } else {
                    String::new()
                }
            );
        }
        (None, Some(note)) => {
            let _ = writeln!(t, "threshold: {note}");
        }
        (None, None) => {}
    }
    t.push_str(&crate::teacher_fit::text(
        r.logistic.as_ref(),
        r.logistic_note.as_deref(),
    ));
    if !r.disagreements.is_empty() {
        let _ = writeln!(t, "disagreements:");
        for d in &r.disagreements {
            let word = |s: bool| if s { "success" } else { "failure" };
            let _ = writeln!(
                t,
                "  iteration {}, delta {}, candidate {}: {} {}, {} {}{}",
                d.iteration,
                d.delta,
                d.candidate_id,
                r.reference_teacher,
                word(d.reference_success),
                r.other_teacher,
                word(d.other_success),
                d.mass_g
                    .map_or(String::new(), |m| format!(" (mass {m:.3} g)"))
            );
        }
    }
    let _ = writeln!(t, "wrote {}", r.files.join(", "));
    t
}

/// What the mass figure shows.
struct MassFigure<'a> {
    /// `(reference success, other success, mass g)` per paired candidate.
    points: &'a [(bool, bool, f64)],
    demo_mass_g: Option<f64>,
    fit: Option<&'a ThresholdFit>,
    reference: String,
    other: String,
    mass_key: &'a str,
}

/// Size of the mass figure (px).
const MASS_FIG_SIZE: (u32, u32) = (720, 540);

fn write_mass_figure(fig: &MassFigure<'_>, png: &Path, svg: &Path) -> Result<()> {
    crate::figures::write_figure(fig, MASS_FIG_SIZE, png, svg)
}

impl crate::figures::Figure for MassFigure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> std::result::Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        draw_mass(root, self).map_err(|e| e.to_string())
    }
}

/// A strip plot: x = the reference's verdict (failure | success, with a
/// deterministic jitter), y = the mass (g); green = the other teacher said
/// success, red = failure; lines at 0.5 x demo mass and at the best fit.
fn draw_mass<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    fig: &MassFigure<'_>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let max_mass = fig
        .points
        .iter()
        .map(|p| p.2)
        .chain(fig.demo_mass_g)
        .filter(|m| m.is_finite())
        .fold(0.0f64, f64::max);
    let y_max = if max_mass > 0.0 { max_mass * 1.1 } else { 1.0 };
    let reference = fig.reference.clone();
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("{} mass vs {} verdict", fig.other, fig.reference),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5f64..1.5f64, 0.0..y_max)?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(5)
        .x_label_formatter(&|x| {
            // Only the two categories get a label (the ticks are at multiples of 0.5).
            if x.abs() < 1e-9 {
                format!("{reference}: failure")
            } else if (x - 1.0).abs() < 1e-9 {
                format!("{reference}: success")
            } else {
                String::new()
            }
        })
        .y_desc(format!("{} (g)", fig.mass_key))
        .label_style(("sans-serif", 14))
        .draw()?;
    let green = RGBColor(0, 160, 0);
    let red = RGBColor(210, 0, 0);
    let jitter = |i: usize| ((i as f64 * 0.618_033_988_75).fract() - 0.5) * 0.5;
    for (ok, color, label) in [
        (true, green, format!("{}: success", fig.other)),
        (false, red, format!("{}: failure", fig.other)),
    ] {
        let pts: Vec<(f64, f64)> = fig
            .points
            .iter()
            .enumerate()
            .filter(|(_, p)| p.1 == ok && p.2.is_finite())
            .map(|(i, p)| (if p.0 { 1.0 } else { 0.0 } + jitter(i), p.2))
            .collect();
        if pts.is_empty() {
            continue;
        }
        chart
            .draw_series(pts.into_iter().map(|p| Circle::new(p, 5, color.filled())))?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 8, y), 5, color.filled()));
    }
    if let Some(dm) = fig.demo_mass_g {
        let half = 0.5 * dm;
        let gray = RGBColor(120, 120, 120);
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(-0.5, half), (1.5, half)],
                gray.stroke_width(1),
            )))?
            .label(format!("0.5 x demo = {half:.2} g"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], gray.stroke_width(1))
            });
    }
    if let Some(f) = fig.fit {
        let m = f.fraction * f.demo_mass_g;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(-0.5, m), (1.5, m)],
                BLUE.stroke_width(2),
            )))?
            .label(format!(
                "best fit {:.3} x demo = {m:.2} g (agreement {:.0}%)",
                f.fraction,
                100.0 * f.agreement
            ))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use psps::Verdict;

    fn traj(k: f64) -> Trajectory {
        let times: Vec<f64> = (0..6).map(|i| i as f64).collect();
        let x: Vec<f64> = times.iter().map(|t| t * k).collect();
        Trajectory::from_columns(times, vec!["x".into()], vec![x], "t").unwrap()
    }

    fn record(k: f64, teacher: &str, success: bool, mass: Option<f64>) -> VerdictRecord {
        let c = traj(k);
        let q = Query {
            iteration: 0,
            delta: k,
            candidate: &c,
            demo: &c,
        };
        let mut v = if success {
            Verdict::success()
        } else {
            Verdict::failure("x")
        };
        if let Some(m) = mass {
            v = v.with_measurement(Measurement::TargetMassG.key(), m);
        }
        VerdictRecord::new("feeding-2d", teacher, &q, &v, SystemTime::UNIX_EPOCH)
    }

    fn write(path: &Path, recs: &[VerdictRecord]) {
        let mut w = VerdictWriter::create(path).unwrap();
        for r in recs {
            w.append(r).unwrap();
        }
    }

    /// The classic table (20 yes/yes, 5 yes/no, 10 no/yes, 15 no/no) as two
    /// verdict files: kappa 0.4, and the masses put the best fit at 0.47.
    #[test]
    fn two_files_give_the_known_kappa_and_threshold() {
        let dir = std::env::temp_dir().join(format!("psps-compare-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let mut k = 1.0;
        let mut push = |n: usize, ra: bool, rb: bool| {
            for _ in 0..n {
                k += 1.0;
                a.push(record(k, "human", ra, None));
                // masses: the oracle's verdict is mass >= 15 g of a 30 g demo
                b.push(record(k, "oracle", rb, Some(if rb { 20.0 } else { 10.0 })));
            }
        };
        push(20, true, true);
        push(5, true, false);
        push(10, false, true);
        push(15, false, false);
        let (pa, pb) = (dir.join("human.jsonl"), dir.join("oracle.jsonl"));
        write(&pa, &a);
        write(&pb, &b);
        let out = dir.join("out");
        let args = CompareArgs {
            verdicts: pa,
            against: Some(pb),
            scene: None,
            json: true,
            out: Some(out.clone()),
            mass_key: "target_mass_g".into(),
            demo_mass: Some(30.0),
            threshold: None,
            seed: None,
        };
        compare(&args).unwrap();
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap())
                .unwrap();
        assert_eq!(j["pairs"], 50);
        assert!((j["kappa"].as_f64().unwrap() - 0.4).abs() < 1e-12);
        assert!((j["agreement"].as_f64().unwrap() - 0.7).abs() < 1e-12);
        assert_eq!(
            j["confusion"],
            serde_json::json!({"tp":20,"fp":10,"fn":5,"tn":15})
        );
        // every split between 10 g and 20 g (f in (1/3, 2/3]) gives the same 0.7:
        // grid 0.34 ..= 0.66, midpoint 0.5
        let f = j["threshold"]["fraction"].as_f64().unwrap();
        assert!((f - 0.5).abs() < 1e-12, "{f}");
        assert_eq!(j["disagreements"].as_array().unwrap().len(), 15);
        assert!(out.join("compare_mass.png").is_file());
        let svg = std::fs::read_to_string(out.join("compare_mass.svg")).unwrap();
        assert!(
            svg.contains("human: success"),
            "the x labels name the verdicts"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn all_same_answers_make_kappa_undefined() {
        let dir = std::env::temp_dir().join(format!("psps-compare-deg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let a: Vec<_> = (0..4)
            .map(|i| record(i as f64, "human", true, None))
            .collect();
        let b: Vec<_> = (0..4)
            .map(|i| record(i as f64, "oracle", true, None))
            .collect();
        let (pa, pb) = (dir.join("a.jsonl"), dir.join("b.jsonl"));
        write(&pa, &a);
        write(&pb, &b);
        let args = CompareArgs {
            verdicts: pa,
            against: Some(pb),
            scene: None,
            json: false,
            out: Some(dir.join("out")),
            mass_key: "target_mass_g".into(),
            demo_mass: None,
            threshold: None,
            seed: None,
        };
        compare(&args).unwrap();
        let j: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join("out").join("compare.json")).unwrap(),
        )
        .unwrap();
        assert!(j["kappa"].is_null());
        assert!(j["kappa_note"].as_str().unwrap().contains("p_e = 1"));
        assert_eq!(j["agreement"], 1.0);
        assert!(j["threshold"].is_null());
        assert!(!dir.join("out").join("compare_mass.png").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn shifted(d: &Trajectory, dx: f64, dy: f64) -> Trajectory {
        let x = d
            .channel_by_name("x")
            .unwrap()
            .iter()
            .map(|v| v + dx)
            .collect();
        let y = d
            .channel_by_name("y")
            .unwrap()
            .iter()
            .map(|v| v + dy)
            .collect();
        let (ix, iy) = (
            d.names().iter().position(|n| n == "x").unwrap(),
            d.names().iter().position(|n| n == "y").unwrap(),
        );
        let mut ch = d.channels().to_vec();
        ch[ix] = x;
        ch[iy] = y;
        d.with_channels(ch).unwrap()
    }

    /// Re-judging a human's verdicts on feeding-2d with the geometric oracle:
    /// the demo passes; the demo pushed 150 px down runs through the table
    /// (top at y = 400 px) and fails.
    #[test]
    fn rejudge_feeding_2d_with_the_geometric_oracle() {
        let scene = crate::scene::load(&crate::scene::locate("feeding-2d").unwrap()).unwrap();
        let rj = build_oracle(rejudge_task("feeding-2d", scene, &Overrides::default()).unwrap())
            .unwrap();
        assert_eq!(rj.teacher.name(), "oracle-2d");
        let demo = rj.demo.clone();
        let down = shifted(&demo, 0.0, 150.0);
        let nudged = shifted(&demo, 0.25, 0.0);
        // the human: demo yes, nudged yes, down yes (wrong), down again... no
        let mut a = Vec::new();
        for (i, (c, human)) in [(&demo, true), (&nudged, true), (&down, true)]
            .into_iter()
            .enumerate()
        {
            let q = Query {
                iteration: i,
                delta: i as f64,
                candidate: c,
                demo: &demo,
            };
            let v = if human {
                psps::Verdict::success()
            } else {
                psps::Verdict::failure("human")
            };
            let mut r = VerdictRecord::new("feeding-2d", "human", &q, &v, SystemTime::UNIX_EPOCH);
            r.candidate = Some(c.clone());
            a.push(r);
        }
        // a verdict on a candidate stored nowhere: counted, not re-judged
        let mut bare = a[0].clone();
        bare.candidate_id = shifted(&demo, 0.5, 0.0).content_hash();
        bare.candidate = None;
        a.push(bare);
        // a second verdict on the demo whose line does not repeat the candidate:
        // re-judged with the candidate stored on the first line
        let mut again = a[0].clone();
        again.candidate = None;
        again.success = false;
        a.push(again);
        let dir = std::env::temp_dir().join(format!("psps-compare-rj-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let pa = dir.join("verdicts.jsonl");
        write(&pa, &a);
        let args = CompareArgs {
            verdicts: pa.clone(),
            against: None,
            scene: None,
            json: false,
            out: None,
            mass_key: "target_mass_g".into(),
            demo_mass: None,
            threshold: None,
            seed: None,
        };
        compare(&args).unwrap();
        let out = dir.join("compare");
        let j: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("compare.json")).unwrap())
                .unwrap();
        assert_eq!(j["mode"], "rejudge");
        assert_eq!(j["other_teacher"], "oracle-2d");
        assert_eq!(j["unpaired_reference"], 1);
        // oracle: demo ok, nudged ok, down fails, demo ok; human: yes, yes, yes, no
        // -> TP 2, FP 1 (human no, oracle yes), FN 1, TN 0
        assert_eq!(j["pairs"], 4);
        assert_eq!(
            j["confusion"],
            serde_json::json!({"tp":2,"fp":1,"fn":1,"tn":0})
        );
        // p_o = 2/4, p_e = (3/4)(3/4) + (1/4)(1/4) = 10/16, kappa = (8/16 - 10/16) / (6/16) = -1/3
        assert!((j["kappa"].as_f64().unwrap() + 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(j["disagreements"][0]["candidate_id"], down.content_hash());
        assert!(j["threshold"].is_null(), "the 2D oracle measures no mass");
        // the re-judged file compares as a verdict file, with the same numbers
        let rejudged = read_verdicts(&out.join("rejudged.jsonl")).unwrap();
        assert_eq!(rejudged.len(), 4);
        assert!(!rejudged[2].success);
        let args2 = CompareArgs {
            against: Some(out.join("rejudged.jsonl")),
            out: Some(dir.join("again")),
            json: true,
            ..args
        };
        compare(&args2).unwrap();
        let j2: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join("again").join("compare.json")).unwrap(),
        )
        .unwrap();
        assert_eq!(j2["confusion"], j["confusion"]);
        // the bare record pairs with nothing in the re-judged file
        assert_eq!(j2["unpaired_reference"], 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
