//! Reading an `.rrd` file back: which recordings it holds, which entities each logged, how
//! many chunks and rows, and the span of the simulated-time timeline. What `celltwin inspect`
//! prints, and what the tests check a written recording against.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use crate::{RecorderError, SIM_TIME};

/// What one entity of a recording holds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EntityContents {
    /// Chunks logged to it.
    pub chunks: usize,
    /// Rows over those chunks.
    pub rows: usize,
    /// Components it carries (their descriptors as Rerun names them).
    pub components: Vec<String>,
}

/// One recording in a file.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RecordingContents {
    /// Its recording id.
    pub recording_id: String,
    /// Its application id.
    pub application_id: String,
    /// Entities by path (without a leading `/`).
    pub entities: BTreeMap<String, EntityContents>,
    /// First and last `sim_time` seen, seconds.
    pub sim_time_s: Option<(f64, f64)>,
}

/// Every recording of an `.rrd` file, in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RrdContents {
    /// The recordings (blueprints are counted below).
    pub recordings: Vec<RecordingContents>,
    /// Blueprints (viewer layouts) the file holds.
    pub blueprints: usize,
}

impl RrdContents {
    /// Whether some recording has an entity at `path`.
    pub fn has_entity(&self, path: &str) -> bool {
        self.recordings.iter().any(|r| r.entities.contains_key(path.trim_start_matches('/')))
    }
}

/// Reads `path`, an `.rrd` file written by [`crate::write_rrd`] or by the Rerun viewer.
pub fn read_rrd(path: &Path) -> Result<RrdContents, RecorderError> {
    let bad = |message: String| RecorderError::Read { path: path.display().to_string(), message };
    let file = std::fs::File::open(path).map_err(|e| bad(e.to_string()))?;
    let len = file.metadata().map_err(|e| bad(e.to_string()))?.len();
    if len == 0 {
        return Err(bad("the file is empty (not an rrd recording)".into()));
    }
    let mut order: Vec<String> = Vec::new();
    let mut by_id: BTreeMap<String, RecordingContents> = BTreeMap::new();
    let mut blueprints: BTreeSet<String> = BTreeSet::new();
    crate::framing::check_payload_lengths(path).map_err(|m| bad(format!("truncated or corrupt: {m}")))?;
    let mut decoder = re_log_encoding::DecoderApp::decode_eager(std::io::BufReader::new(file)).map_err(|e| bad(format!("not an rrd file: {e}")))?;
    while let Some(msg) = crate::framing::guarded(|| decoder.next()).map_err(|p| bad(format!("corrupt message: {p}")))? {
        let msg = msg.map_err(|e| bad(format!("corrupt message: {e}")))?;
        let store = msg.store_id();
        if store.kind() != re_log_types::StoreKind::Recording {
            blueprints.insert(format!("{store:?}"));
            continue;
        }
        let id = store.recording_id().to_string();
        let entry = by_id.entry(id.clone()).or_insert_with(|| {
            order.push(id.clone());
            RecordingContents { recording_id: id.clone(), application_id: store.application_id().to_string(), ..Default::default() }
        });
        let re_log_types::LogMsg::ArrowMsg(_, arrow) = &msg else { continue };
        let chunk = crate::framing::guarded(|| re_chunk::Chunk::from_arrow_msg(arrow)).map_err(|p| bad(format!("bad chunk: {p}")))?.map_err(|e| bad(format!("bad chunk: {e}")))?;
        let entity = entry.entities.entry(chunk.entity_path().to_string().trim_start_matches('/').to_string()).or_default();
        entity.chunks += 1;
        entity.rows += chunk.num_rows();
        for c in chunk.components_identifiers() {
            let name = c.to_string();
            if !entity.components.contains(&name) {
                entity.components.push(name);
            }
        }
        if let Some(times) = chunk.timelines().get(&re_log_types::TimelineName::from(SIM_TIME)) {
            let range = times.time_range();
            // A duration timeline, in nanoseconds.
            let (lo, hi) = (range.min().as_i64() as f64 * 1e-9, range.max().as_i64() as f64 * 1e-9);
            entry.sim_time_s = Some(match entry.sim_time_s {
                Some((a, b)) => (a.min(lo), b.max(hi)),
                None => (lo, hi),
            });
        }
    }
    // The decoder stops quietly at a message cut short: the bytes it took say whether the
    // whole file was read.
    let read = decoder.num_bytes_processed();
    if read < len {
        return Err(bad(format!("truncated or corrupt: only the first {read} of its {len} bytes are whole messages")));
    }
    if order.is_empty() {
        return Err(bad("holds no recording".into()));
    }
    Ok(RrdContents { recordings: order.into_iter().filter_map(|id| by_id.remove(&id)).collect(), blueprints: blueprints.len() })
}
