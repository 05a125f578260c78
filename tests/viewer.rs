//! What a viewer gets from a rice-serving `run.rrd`: the default blueprint
//! (its views, the 3D eye framed on the table and the bowls, the time
//! panel on `search_time`, activated as the default), and the recording's
//! pieces it shows: the attempts end to end on `search_time`, each cleared
//! before the next, the mass series and the threshold line, a table-sized
//! floor. Decodes the file; never starts a viewer.
#![cfg(feature = "rerun")]

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use rerun::external::re_log_encoding::DecoderApp;
use rerun::external::re_sdk_types::blueprint::archetypes::{
    EyeControls3D, TimePanelBlueprint, ViewBlueprint, ViewContents,
};
use rerun::log::{Chunk, LogMsg};
use rerun::{Boxes3D, Capsules3D, Clear, ComponentIdentifier, Scalars};

use crate::util::{psps, reduced_scene, tmp};

/// The decoded file: recording chunks, blueprint chunks, activation commands
/// (blueprint id is a blueprint store, make_default).
struct Rrd {
    rec: Vec<Chunk>,
    bp: Vec<Chunk>,
    activations: Vec<(bool, bool)>,
}

fn decode(path: &Path) -> Rrd {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut r = Rrd {
        rec: Vec::new(),
        bp: Vec::new(),
        activations: Vec::new(),
    };
    for msg in DecoderApp::decode_eager(file).unwrap() {
        match msg.unwrap() {
            LogMsg::ArrowMsg(store, arrow) => {
                let c = Chunk::from_arrow_msg(&arrow).unwrap();
                if store.is_blueprint() {
                    r.bp.push(c);
                } else {
                    r.rec.push(c);
                }
            }
            LogMsg::BlueprintActivationCommand(cmd) => r
                .activations
                .push((cmd.blueprint_id.is_blueprint(), cmd.make_default)),
            LogMsg::SetStoreInfo(_) => {}
        }
    }
    r
}

/// Every string of `component` at `entity` (all rows).
fn strings(chunks: &[Chunk], entity: &str, component: ComponentIdentifier) -> Vec<String> {
    chunks
        .iter()
        .filter(|c| c.entity_path().to_string() == entity)
        .flat_map(|c| {
            c.iter_slices::<String>(component)
                .flat_map(|s| s.into_iter().map(|x| x.as_str().to_string()))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// The `search_time` stamps (ns) of the rows of `entity` holding `component`.
fn search_times(chunks: &[Chunk], entity: &str, component: ComponentIdentifier) -> Vec<i64> {
    let mut t: Vec<i64> = chunks
        .iter()
        .filter(|c| c.entity_path().to_string() == entity)
        .flat_map(|c| {
            c.iter_component_indices("search_time".into(), component)
                .map(|(t, _)| t.as_i64())
                .collect::<Vec<_>>()
        })
        .collect();
    t.sort_unstable();
    t
}

#[test]
fn run_rrd_carries_the_default_blueprint_and_one_attempt_on_show_at_a_time() {
    let d = tmp();
    let scene = reduced_scene(d.path(), 1000);
    let out = d.path().join("o");
    let o = psps(
        d.path(),
        &[
            "run",
            "--scene",
            scene.to_str().unwrap(),
            "--iterations",
            "1",
            "--skip-precheck",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert_eq!(o.code, 0, "{}\n{}", o.stdout, o.stderr);
    let rrd = decode(&out.join("run.rrd"));

    // --- the blueprint: sent once, activated as the default
    assert_eq!(rrd.activations, vec![(true, true)]);
    let views: BTreeMap<String, String> = rrd
        .bp
        .iter()
        .filter(|c| c.entity_path().to_string().starts_with("/view/"))
        .flat_map(|c| {
            let e = c.entity_path().to_string();
            c.iter_slices::<String>(ViewBlueprint::descriptor_class_identifier().component)
                .flat_map(|s| s.into_iter().map(|x| x.as_str().to_string()))
                .map(move |class| (e.clone(), class))
                .collect::<Vec<_>>()
        })
        .collect();
    let classes: Vec<&str> = views.values().map(String::as_str).collect();
    assert_eq!(
        classes.iter().copied().collect::<BTreeSet<_>>(),
        BTreeSet::from(["3D", "TextLog", "TimeSeries"]),
        "{views:?}"
    );
    assert_eq!(classes.iter().filter(|c| **c == "TimeSeries").count(), 2);
    let view_of = |class: &str| {
        views
            .iter()
            .filter(|(_, c)| c.as_str() == class)
            .map(|(e, _)| e.clone())
            .collect::<Vec<_>>()
    };
    let scene_view = view_of("3D").remove(0);
    let queries = |view: &str| {
        strings(
            &rrd.bp,
            &format!("{view}/ViewContents"),
            ViewContents::descriptor_query().component,
        )
    };
    assert_eq!(queries(&scene_view), ["+ /world/**", "+ /attempt/**"]);
    let plots: Vec<Vec<String>> = view_of("TimeSeries").iter().map(|v| queries(v)).collect();
    assert!(
        plots
            .iter()
            .any(|q| q.contains(&"+ /attempt/**".to_string())
                && q.contains(&"+ /search/threshold_g".to_string())),
        "one plot of the masses with the threshold: {plots:?}"
    );
    assert!(queries(&view_of("TextLog")[0]).contains(&"+ /search/log".to_string()));
    assert_eq!(
        strings(
            &rrd.bp,
            "/time_panel",
            TimePanelBlueprint::descriptor_timeline().component
        ),
        ["search_time"]
    );

    // the eye looks at the bowls, from within 2 m (not at the whole floor)
    let eye_entity = format!("{scene_view}/EyeControls3D");
    let get3 = |component: ComponentIdentifier| -> [f32; 3] {
        let v: Vec<[f32; 3]> = rrd
            .bp
            .iter()
            .filter(|c| c.entity_path().to_string() == eye_entity)
            .flat_map(|c| {
                c.iter_slices::<[f32; 3]>(component)
                    .flat_map(|s| s.to_vec())
                    .collect::<Vec<_>>()
            })
            .collect();
        assert_eq!(v.len(), 1, "{eye_entity}: {v:?}");
        v[0]
    };
    let target = get3(EyeControls3D::descriptor_look_target().component);
    let eye = get3(EyeControls3D::descriptor_position().component);
    // the bundled scene: bowls at (0.36, 0.22) and (0.34, 0.0), table top 0.58 m
    assert!(
        (0.3..0.4).contains(&target[0])
            && (0.0..0.25).contains(&target[1])
            && (0.58..0.7).contains(&target[2]),
        "look target {target:?}"
    );
    let dist = (0..3)
        .map(|k| (eye[k] - target[k]).powi(2))
        .sum::<f32>()
        .sqrt();
    assert!(
        (0.3..2.0).contains(&dist) && eye[2] > target[2],
        "eye {eye:?}"
    );

    // --- the recording
    // the floor is a patch under the table and the base, not the slab
    let floor: Vec<[f32; 3]> = rrd
        .rec
        .iter()
        .filter(|c| c.entity_path().to_string() == "/world/floor")
        .flat_map(|c| {
            c.iter_slices::<[f32; 3]>(Boxes3D::descriptor_half_sizes().component)
                .flat_map(|s| s.to_vec())
                .collect::<Vec<_>>()
        })
        .collect();
    // (logged again with each attempt)
    assert!(!floor.is_empty());
    assert!(floor.iter().all(|h| h[0] < 1.0 && h[1] < 1.0), "{floor:?}");

    // the demo, then candidate 0, end to end; each cleared before the next starts
    // the bundled rice: clumps, drawn as capsules
    let pos = Capsules3D::descriptor_translations().component;
    let clear = Clear::descriptor_is_recursive().component;
    let demo = search_times(&rrd.rec, "/attempt/demo/particles", pos);
    let cand = search_times(&rrd.rec, "/attempt/0/particles", pos);
    assert!(demo.len() > 100 && cand.len() > 100);
    let demo_clear = search_times(&rrd.rec, "/attempt/demo/particles", clear);
    assert_eq!(demo_clear.len(), 1, "one clear of the demo's grains");
    assert!(demo.last() < demo_clear.first() && demo_clear.first() <= cand.first());
    assert_eq!(
        search_times(&rrd.rec, "/attempt/demo/robot", clear).len(),
        1,
        "the demo's robot is cleared too"
    );
    // the mass series on both timelines, and the threshold from 0 to the verdict
    let demo_target = search_times(
        &rrd.rec,
        "/attempt/demo/mass_g/target",
        Scalars::descriptor_scalars().component,
    );
    assert_eq!(demo_target.len(), demo.len());
    let th: Vec<f64> = rrd
        .rec
        .iter()
        .filter(|c| c.entity_path().to_string() == "/search/threshold_g")
        .flat_map(|c| {
            c.iter_slices::<f64>(Scalars::descriptor_scalars().component)
                .map(|s| s[0])
                .collect::<Vec<_>>()
        })
        .collect();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let want = summary["threshold_g"].as_f64().unwrap();
    assert_eq!(th.len(), 2, "{th:?}");
    assert!(
        th.iter().all(|v| (v - want).abs() < 1e-9),
        "{th:?} vs {want}"
    );
    let th_t = search_times(
        &rrd.rec,
        "/search/threshold_g",
        Scalars::descriptor_scalars().component,
    );
    assert_eq!(th_t[0], 0);
    assert!(th_t[1] >= *cand.last().unwrap());
    // the verdict text is on the search timeline too
    assert_eq!(
        search_times(
            &rrd.rec,
            "/search/log",
            rerun::TextLog::descriptor_text().component
        )
        .len(),
        1
    );
}
