//! The default blueprint, built by hand: rerun's typed blueprint API (0.36) has no visible time
//! range for spatial views, and the trails need one per entity. It writes what the API writes
//! (views, containers, viewport in a blueprint store at `blueprint` = 0), plus the ranges at the
//! paths the viewer reads them from.

use super::TIMELINE;
use crate::rerun;
use rerun::blueprint::components::ContainerKind;
use rerun::datatypes::{TimeInt, TimeRange, TimeRangeBoundary, VisibleTimeRange};
use rerun::external::re_log_types::BlueprintActivationCommand;
use rerun::external::re_sdk_types::blueprint::archetypes::{
    ContainerBlueprint, ViewBlueprint, ViewContents, ViewportBlueprint, VisibleTimeRanges,
};
use rerun::external::uuid::Uuid;
use rerun::{EntityPath, RecordingStream, RecordingStreamBuilder, RecordingStreamResult};

/// Fixed ids, so every file carries the same layout.
pub const VIEW_3D: Uuid = Uuid::from_u128(0x1eaf_0000_0000_0000_0000_0000_0000_0001);
pub const VIEW_TOP: Uuid = Uuid::from_u128(0x1eaf_0000_0000_0000_0000_0000_0000_0002);
const VIEW_HEIGHT: Uuid = Uuid::from_u128(0x1eaf_0000_0000_0000_0000_0000_0000_0003);
const VIEW_IMPACTS: Uuid = Uuid::from_u128(0x1eaf_0000_0000_0000_0000_0000_0000_0004);
const VIEW_GAP: Uuid = Uuid::from_u128(0x1eaf_0000_0000_0000_0000_0000_0000_0005);
const VIEW_PRESSURE: Uuid = Uuid::from_u128(0x1eaf_0000_0000_0000_0000_0000_0000_0006);
const ROOT: Uuid = Uuid::from_u128(0x1eaf_0000_0000_0000_0000_0000_0000_0010);
const RIGHT: Uuid = Uuid::from_u128(0x1eaf_0000_0000_0000_0000_0000_0000_0011);
const PLOTS: Uuid = Uuid::from_u128(0x1eaf_0000_0000_0000_0000_0000_0000_0012);

/// Entities of the top-down view drawn over a trail rather than at the cursor.
pub const TRAILED: [&str; 2] = ["top/tracks", "top/video"];

/// The last `seconds` up to and including the time cursor. The start is one nanosecond
/// inside, so a frame exactly `seconds` before the cursor is not shown: (t - s, t].
pub fn trail(seconds: f64) -> VisibleTimeRanges {
    let reach = (seconds * 1e9).round() as i64;
    VisibleTimeRanges::new([VisibleTimeRange {
        timeline: TIMELINE.into(),
        range: TimeRange {
            start: TimeRangeBoundary::CursorRelative(TimeInt(-(reach - 1).max(0))),
            end: TimeRangeBoundary::AT_CURSOR,
        },
    }])
}

fn view(
    bp: &RecordingStream,
    id: Uuid,
    class: &str,
    name: &str,
    origin: &str,
) -> RecordingStreamResult<()> {
    bp.log(
        format!("view/{id}/ViewContents"),
        &ViewContents::new(["$origin/**"]),
    )?;
    bp.log(
        format!("view/{id}"),
        &ViewBlueprint::new(class)
            .with_display_name(name)
            .with_space_origin(origin),
    )
}

/// Sends the default blueprint into `rec` (so into its file): the 3-D view on the left, on
/// the right the top-down view with trails over tabs of plots.
pub fn send(rec: &RecordingStream, trail_seconds: f64) -> RecordingStreamResult<()> {
    let (bp, storage) = RecordingStreamBuilder::new("leidenfrost")
        .send_properties(false)
        .blueprint()
        .memory()?;
    // The viewer identifies blueprint data by this timeline.
    bp.set_time_sequence("blueprint", 0);

    view(&bp, VIEW_3D, "3D", "3-D", "world")?;
    view(
        &bp,
        VIEW_TOP,
        "2D",
        &format!("top (tracks: last {trail_seconds} s)"),
        "top",
    )?;
    view(&bp, VIEW_HEIGHT, "TimeSeries", "height [m]", "plots/height")?;
    view(
        &bp,
        VIEW_IMPACTS,
        "TimeSeries",
        "impact energy [μJ]",
        "plots/impact_energy",
    )?;
    view(&bp, VIEW_GAP, "TimeSeries", "chain gap [μm]", "plots/gap")?;
    view(
        &bp,
        VIEW_PRESSURE,
        "TimeSeries",
        "chain pressure [kPa]",
        "plots/pressure",
    )?;
    for entity in TRAILED {
        bp.log(
            ViewContents::blueprint_base_visualizer_path_for_entity(
                VIEW_TOP,
                &EntityPath::from(entity),
            ),
            &trail(trail_seconds),
        )?;
    }

    bp.log(
        format!("container/{PLOTS}"),
        &ContainerBlueprint::new(ContainerKind::Tabs).with_contents(
            [VIEW_HEIGHT, VIEW_IMPACTS, VIEW_GAP, VIEW_PRESSURE].map(|v| format!("view/{v}")),
        ),
    )?;
    bp.log(
        format!("container/{RIGHT}"),
        &ContainerBlueprint::new(ContainerKind::Vertical)
            .with_contents([format!("view/{VIEW_TOP}"), format!("container/{PLOTS}")])
            .with_row_shares([3.0f32, 2.0]),
    )?;
    bp.log(
        format!("container/{ROOT}"),
        &ContainerBlueprint::new(ContainerKind::Horizontal)
            .with_contents([format!("view/{VIEW_3D}"), format!("container/{RIGHT}")])
            .with_col_shares([1.0f32, 1.0]),
    )?;
    bp.log(
        "viewport",
        &ViewportBlueprint::new().with_root_container(ROOT),
    )?;

    let msgs = storage.take();
    let id = storage
        .store_id()
        .expect("a memory blueprint stream is enabled");
    rec.send_blueprint(msgs, BlueprintActivationCommand::make_default(id));
    Ok(())
}
