//! Reading a recording back: its entity paths, the trails its blueprint shows and the positions
//! they draw, with rerun's own decoder and range queries (for tests and for checking a file
//! without a viewer).

use super::TIMELINE;
use super::blueprint::VIEW_TOP;
use crate::rerun;
use leidenfrost_model::error::{Error, Result};
use rerun::components::Position2D;
use rerun::components::VideoTimestamp;
use rerun::datatypes::TimeRange;
use rerun::external::re_chunk_store::{AbsoluteTimeRange, Chunk, RangeQuery};
use rerun::external::re_log_encoding::DecoderApp;
use rerun::external::re_sdk_types::blueprint::archetypes::{ViewContents, VisibleTimeRanges};
use rerun::external::re_sdk_types::blueprint::components::VisibleTimeRange;
use rerun::log::LogMsg;
use rerun::{EntityPath, Points2D, TimelineName, VideoFrameReference};
use std::collections::BTreeSet;
use std::path::Path;

/// The chunks of an `.rrd` file, by store.
#[derive(Debug)]
pub struct RecordingFile {
    /// Chunks of the recording store(s).
    recording: Vec<Chunk>,
    /// Chunks of the blueprint store(s).
    blueprint: Vec<Chunk>,
    /// Recording ids of the recording store(s).
    ids: BTreeSet<String>,
}

fn bad_file(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::input(
        path,
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("not a readable rerun recording: {e}"),
        ),
    )
}

impl RecordingFile {
    /// Decodes every message of the file at `path`.
    pub fn read(path: &Path) -> Result<RecordingFile> {
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        let decoder = DecoderApp::decode_eager(std::io::BufReader::new(file))
            .map_err(|e| bad_file(path, e))?;
        let (mut recording, mut blueprint) = (Vec::new(), Vec::new());
        let mut ids = BTreeSet::new();
        for msg in decoder {
            if let LogMsg::ArrowMsg(store, arrow) = msg.map_err(|e| bad_file(path, e))? {
                let chunk = Chunk::from_arrow_msg(&arrow).map_err(|e| bad_file(path, e))?;
                if store.is_recording() {
                    ids.insert(store.recording_id().to_string());
                    recording.push(chunk);
                } else {
                    blueprint.push(chunk);
                }
            }
        }
        Ok(RecordingFile {
            recording,
            blueprint,
            ids,
        })
    }

    /// The recording ids of its recording stores (one for a file of one run or segment).
    pub fn recording_ids(&self) -> &BTreeSet<String> {
        &self.ids
    }

    /// Every timed row of the 2-D positions at `entity`: (time [s], positions as logged), in
    /// time order.
    pub fn points_2d(&self, entity: &str) -> Vec<(f64, Vec<[f32; 2]>)> {
        let timeline = TimelineName::from(TIMELINE);
        let component = Points2D::descriptor_positions().component;
        let entity = EntityPath::from(entity);
        let mut rows = Vec::new();
        for chunk in self
            .recording
            .iter()
            .filter(|c| *c.entity_path() == entity && !c.is_static())
        {
            let times = chunk.iter_component_indices(timeline, component);
            let values = chunk.iter_component::<Position2D>(component);
            for ((time, _), points) in times.zip(values) {
                rows.push((
                    time.as_i64() as f64 * 1e-9,
                    points.iter().map(|p| [p.x(), p.y()]).collect(),
                ));
            }
        }
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        rows
    }

    /// Entity paths of the recording (blueprint excluded; rerun adds `/__properties`), as
    /// `/world/spheres`.
    pub fn entity_paths(&self) -> BTreeSet<String> {
        self.recording
            .iter()
            .map(|c| c.entity_path().to_string())
            .collect()
    }

    /// Rows of the recording at `entity`, static ones included.
    pub fn rows(&self, entity: &str) -> usize {
        let entity = EntityPath::from(entity);
        self.recording
            .iter()
            .filter(|c| *c.entity_path() == entity)
            .map(Chunk::num_rows)
            .sum()
    }

    /// The visible time range the default blueprint's top-down view gives `entity` (relative
    /// to the time cursor), if any.
    pub fn trail(&self, entity: &str) -> Option<TimeRange> {
        let at = ViewContents::blueprint_base_visualizer_path_for_entity(
            VIEW_TOP,
            &EntityPath::from(entity),
        );
        let component = VisibleTimeRanges::descriptor_ranges().component;
        self.blueprint
            .iter()
            .filter(|c| *c.entity_path() == at)
            .flat_map(|c| c.iter_component::<VisibleTimeRange>(component))
            .flat_map(|row| row.to_vec())
            .find(|r| r.0.timeline.as_str() == TIMELINE)
            .map(|r| r.0.range)
    }

    /// What the top-down view draws of `entity` with the time cursor at `t` [s]: the rows of its
    /// trail, found as the viewer finds them (the blueprint's range made absolute at the cursor,
    /// then a range query), as (time [s], positions as logged). Empty without a trail.
    pub fn trail_at(&self, entity: &str, t: f64) -> Vec<(f64, Vec<[f32; 2]>)> {
        let Some(range) = self.trail(entity) else {
            return Vec::new();
        };
        let cursor = rerun::datatypes::TimeInt((t * 1e9).round() as i64);
        let timeline = TimelineName::from(TIMELINE);
        let query = RangeQuery::new(
            timeline,
            AbsoluteTimeRange::from_relative_time_range(&range, cursor),
        );
        let component = Points2D::descriptor_positions().component;
        let entity = EntityPath::from(entity);
        let mut rows = Vec::new();
        for chunk in self
            .recording
            .iter()
            .filter(|c| *c.entity_path() == entity && !c.is_static())
        {
            let inside = chunk.range(&query, component);
            let times = inside.iter_component_indices(timeline, component);
            let values = inside.iter_component::<Position2D>(component);
            for ((time, _), points) in times.zip(values) {
                rows.push((
                    time.as_i64() as f64 * 1e-9,
                    points.iter().map(|p| [p.x(), p.y()]).collect(),
                ));
            }
        }
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        rows
    }

    /// The video frame references logged at `entity`: (sim_time [s], the video's timestamp
    /// [ns]) of each, in time order.
    pub fn video_frames(&self, entity: &str) -> Vec<(f64, i64)> {
        let timeline = TimelineName::from(TIMELINE);
        let component = VideoFrameReference::descriptor_timestamp().component;
        let entity = EntityPath::from(entity);
        let mut rows = Vec::new();
        for chunk in self
            .recording
            .iter()
            .filter(|c| *c.entity_path() == entity && !c.is_static())
        {
            let times = chunk.iter_component_indices(timeline, component);
            let stamps = chunk.iter_component::<VideoTimestamp>(component);
            for ((time, _), stamp) in times.zip(stamps) {
                for s in stamp.iter() {
                    rows.push((time.as_i64() as f64 * 1e-9, s.0.0));
                }
            }
        }
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        rows
    }
}
