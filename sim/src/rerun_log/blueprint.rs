//! The default blueprint sent with a rice-serving recording: what the
//! viewer shows when it opens the file (or the live stream).
//!
//! ```text
//! +----------------------------+------------------------------+
//! |                            | masses (g): the attempt on   |
//! |  3D: the table, the bowls, | show, +-20 s around the time |
//! |  the robot and the grains  | cursor, 0 to 10 % of all the |
//! |                            | grains, and the threshold    |
//! |  of the attempt on show    +------------------------------+
//! |  (eye framed on the table  | the search: delta, success   |
//! |  and the two bowls)        +------------------------------+
//! |                            | verdicts and final masses    |
//! +----------------------------+------------------------------+
//!  time panel on `search_time` (the attempts end to end)
//! ```
//!
//! Written with the blueprint archetypes directly rather than
//! `rerun::blueprint::Blueprint`, whose views cannot carry view properties
//! (the 3D eye, the plot's visible time range) in rerun 0.36.

use rerun::blueprint::components::{
    ColumnShare, ContainerKind, Eye3DKind, IncludedContent, PanelState, PlayState, QueryExpression,
    RootContainer, RowShare, TimelineName, ViewClass, VisibleTimeRange,
};
use rerun::components::Range1D;
use rerun::datatypes::{
    Bool, Float32, TimeInt, TimeRange, TimeRangeBoundary, Uuid, VisibleTimeRange as Range,
};
use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg};
use rerun::external::re_sdk_types::blueprint::archetypes::{
    ContainerBlueprint, EyeControls3D, PanelBlueprint, ScalarAxis, TimePanelBlueprint,
    ViewBlueprint, ViewContents, ViewportBlueprint, VisibleTimeRanges,
};
use rerun::external::re_sdk_types::blueprint::components::{AutoLayout, AutoViews};
use rerun::{RecordingStream, RecordingStreamBuilder, RecordingStreamError};

use crate::rice::geometry::{Bowl, SceneGeometry};

/// The timeline on which the attempts lie end to end, in the order they
/// were rolled out (a duration, s); the search's records (`search/...`,
/// logged by the `psps` binary) get the time at which their attempt ended.
/// (Here, below the logger, because the blueprint's views follow it.)
pub const SEARCH_TIME: &str = "search_time";

/// Half-width of the masses plot's window around the time cursor (s).
pub const MASS_WINDOW_S: f64 = 20.0;

/// The masses plot's axis reaches this fraction of all the grains' mass:
/// the spoon, the target and the threshold (tens of grams) stay readable,
/// the source's hundreds of grams are above it (zoom out to see them).
pub const MASS_AXIS_FRACTION: f64 = 0.1;

/// What the views frame: where the 3D view's eye is and what it looks at
/// (world frame, m), and the top of the masses plot (g).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Framing {
    /// The eye's position.
    pub eye: [f32; 3],
    /// The point it looks at (and orbits around).
    pub target: [f32; 3],
    /// The masses plot's upper bound (g).
    pub mass_max_g: f64,
}

impl Framing {
    /// Frames the table and the two bowls: the eye looks at the middle of
    /// the bowls from across the table (the robot, at the origin facing +X,
    /// faces the eye), from above at 40 degrees, far enough to see the whole
    /// table top. The masses plot reaches [`MASS_AXIS_FRACTION`] of
    /// `total_mass_g`.
    pub fn of(geom: &SceneGeometry, total_mass_g: f64) -> Self {
        let bowls = [&geom.source, &geom.target];
        let reach = |b: &Bowl| b.apothem + b.wall_thickness;
        let lo = |k: usize| {
            bowls
                .iter()
                .map(|b| b.center[k] - reach(b))
                .fold(f64::INFINITY, f64::min)
        };
        let hi = |k: usize| {
            bowls
                .iter()
                .map(|b| b.center[k] + reach(b))
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let rim = bowls.iter().map(|b| b.rim_z).fold(f64::MIN, f64::max);
        let t = &geom.table;
        let target = [
            (lo(0) + hi(0)) / 2.0,
            (lo(1) + hi(1)) / 2.0,
            (t.top_z + rim) / 2.0,
        ];
        // the table top's farthest corner from the target sets the distance
        let half = [t.x, t.y]
            .iter()
            .enumerate()
            .map(|(k, e)| (e[0] - target[k]).abs().max((e[1] - target[k]).abs()))
            .fold(0.0, f64::max);
        let dist = 1.1 * half + 0.1;
        let (az, el) = ((-20f64).to_radians(), 40f64.to_radians());
        let dir = [el.cos() * az.cos(), el.cos() * az.sin(), el.sin()];
        let eye = [0, 1, 2].map(|k| (target[k] + dist * dir[k]) as f32);
        Framing {
            eye,
            target: target.map(|v| v as f32),
            mass_max_g: MASS_AXIS_FRACTION * total_mass_g,
        }
    }
}

/// A deterministic id for the `k`-th container or view: its UUID and the
/// text form used in blueprint entity paths.
fn id(k: u8) -> (Uuid, String) {
    let mut b = *b"psps-bench-view-";
    b[6] = 0x40 | (b[6] & 0x0f); // version 4
    b[8] = 0x80 | (b[8] & 0x3f); // RFC 4122 variant
    b[15] = k;
    let h: String = b.iter().map(|x| format!("{x:02x}")).collect();
    let text = format!(
        "{}-{}-{}-{}-{}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    );
    (Uuid { bytes: b }, text)
}

/// Logs a view and its contents at `view/<id>` of the blueprint stream.
fn view(
    bp: &RecordingStream,
    k: u8,
    class: &str,
    name: &str,
    contents: &[&str],
) -> Result<String, RecordingStreamError> {
    let path = format!("view/{}", id(k).1);
    bp.log(
        format!("{path}/ViewContents"),
        &ViewContents::new(
            contents
                .iter()
                .map(|q| QueryExpression(q.to_string().into())),
        ),
    )?;
    bp.log(
        path.as_str(),
        &ViewBlueprint::new(ViewClass(class.into()))
            .with_display_name(name)
            .with_space_origin("/"),
    )?;
    Ok(path)
}

/// Logs a container of `children` (blueprint paths) at `container/<id>`.
fn container(
    bp: &RecordingStream,
    k: u8,
    kind: ContainerKind,
    children: &[String],
    shares: &[f32],
) -> Result<String, RecordingStreamError> {
    let path = format!("container/{}", id(k).1);
    let mut c = ContainerBlueprint::new(kind)
        .with_contents(children.iter().map(|p| IncludedContent(p.as_str().into())));
    c = match kind {
        ContainerKind::Horizontal => {
            c.with_col_shares(shares.iter().map(|s| ColumnShare(Float32(*s))))
        }
        _ => c.with_row_shares(shares.iter().map(|s| RowShare(Float32(*s)))),
    };
    bp.log(path.as_str(), &c)?;
    Ok(path)
}

/// Sends the default blueprint (layout above) to `rec`, activated and made
/// the default for the recording's application.
pub fn send_blueprint(
    rec: &RecordingStream,
    framing: &Framing,
) -> Result<(), RecordingStreamError> {
    let app = rec
        .store_info()
        .map(|i| i.application_id().clone())
        .unwrap_or_else(|| "psps".into());
    let (bp, storage) = RecordingStreamBuilder::new(app.clone())
        .recording_id(format!("{app}-blueprint"))
        .blueprint()
        .memory()?;
    bp.set_time_sequence("blueprint", 0);

    let scene = view(
        &bp,
        1,
        "3D",
        "rollout (the attempt on show)",
        &["+ /world/**", "+ /attempt/**"],
    )?;
    bp.log(
        format!("{scene}/EyeControls3D"),
        &EyeControls3D::new()
            .with_kind(Eye3DKind::Orbital)
            .with_position(framing.eye)
            .with_look_target(framing.target)
            .with_eye_up([0.0, 0.0, 1.0]),
    )?;
    let masses = view(
        &bp,
        2,
        "TimeSeries",
        "masses (g) and the threshold",
        &["+ /attempt/**", "+ /search/threshold_g"],
    )?;
    let w = (MASS_WINDOW_S * 1e9) as i64;
    bp.log(
        format!("{masses}/VisibleTimeRanges"),
        &VisibleTimeRanges::new([VisibleTimeRange(Range {
            timeline: SEARCH_TIME.into(),
            range: TimeRange {
                start: TimeRangeBoundary::CursorRelative(TimeInt(-w)),
                end: TimeRangeBoundary::CursorRelative(TimeInt(w)),
            },
        })]),
    )?;
    bp.log(
        format!("{masses}/ScalarAxis"),
        &ScalarAxis::new().with_range(Range1D::new(0.0, framing.mass_max_g)),
    )?;
    let search = view(
        &bp,
        3,
        "TimeSeries",
        "the search: delta (rad), success",
        &["+ /search/delta", "+ /search/success"],
    )?;
    let verdicts = view(
        &bp,
        4,
        "TextLog",
        "verdicts",
        &["+ /search/log", "+ /attempt/**"],
    )?;
    let right = container(
        &bp,
        10,
        ContainerKind::Vertical,
        &[masses, search, verdicts],
        &[3.0, 1.5, 2.0],
    )?;
    container(
        &bp,
        11,
        ContainerKind::Horizontal,
        &[scene, right],
        &[3.0, 2.0],
    )?;
    bp.log(
        "viewport",
        &ViewportBlueprint::new()
            .with_root_container(RootContainer(id(11).0))
            .with_auto_layout(AutoLayout(Bool(false)))
            .with_auto_views(AutoViews(Bool(false))),
    )?;
    for panel in ["blueprint_panel", "selection_panel"] {
        bp.log(
            panel,
            &PanelBlueprint::new().with_state(PanelState::Collapsed),
        )?;
    }
    bp.log(
        "time_panel",
        &TimePanelBlueprint::new()
            .with_state(PanelState::Collapsed)
            .with_timeline(TimelineName(SEARCH_TIME.into()))
            .with_play_state(PlayState::Paused),
    )?;
    let msgs: Vec<LogMsg> = storage.take(); // flushes the blueprint stream
    let Some(blueprint_id) = msgs.first().map(|m| m.store_id().clone()) else {
        return Ok(());
    };
    rec.send_blueprint(
        msgs,
        BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}
