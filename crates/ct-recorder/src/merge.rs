//! Joining `.rrd` files: the recordings of several files (the shards of a batch) into one
//! file, recording by recording in a caller-given order (episode order), each recording's
//! messages in the order they were written. What `celltwin merge` writes as the batch's
//! recording.

use std::collections::BTreeMap;
use std::path::Path;

use re_log_types::{LogMsg, StoreId, StoreKind};

use crate::RecorderError;

/// Reads every file of `inputs` and encodes their recordings as one `.rrd` stream, sorted by
/// `order(recording_id)` (recordings with equal keys keep the order they were first seen
/// in), followed by the first viewer layout (blueprint) seen: every episode of a batch sends
/// the same one. Returns the bytes, for the caller to write.
pub fn merge_rrd(inputs: &[&Path], order: impl Fn(&str) -> usize) -> Result<Vec<u8>, RecorderError> {
    // Stores by first appearance, each with its messages in file order.
    let mut stores: Vec<(StoreId, Vec<LogMsg>)> = Vec::new();
    let mut index: BTreeMap<String, usize> = BTreeMap::new();
    // The one layout kept: the first blueprint store seen.
    let mut layout: Option<String> = None;
    for path in inputs {
        let bad = |message: String| RecorderError::Read { path: path.display().to_string(), message };
        let file = std::fs::File::open(path).map_err(|e| bad(e.to_string()))?;
        crate::framing::check_payload_lengths(path).map_err(|m| bad(format!("truncated or corrupt: {m}")))?;
        let mut decoder = re_log_encoding::DecoderApp::decode_eager(std::io::BufReader::new(file)).map_err(|e| bad(format!("not an rrd file: {e}")))?;
        while let Some(msg) = crate::framing::guarded(|| decoder.next()).map_err(|p| bad(format!("corrupt message: {p}")))? {
            let msg = msg.map_err(|e| bad(format!("corrupt message: {e}")))?;
            let store = msg.store_id().clone();
            let key = format!("{store:?}");
            if store.kind() != StoreKind::Recording && *layout.get_or_insert_with(|| key.clone()) != key {
                continue;
            }
            let slot = *index.entry(key).or_insert_with(|| {
                stores.push((store.clone(), Vec::new()));
                stores.len() - 1
            });
            stores[slot].1.push(msg);
        }
    }
    let key = |store: &StoreId| if store.kind() == StoreKind::Recording { order(&store.recording_id().to_string()) } else { usize::MAX };
    // A stable sort: equal keys keep their first-seen order.
    stores.sort_by_key(|(store, _)| key(store));
    let messages = stores.iter().flat_map(|(_, msgs)| msgs.iter()).map(Ok::<_, re_chunk::ChunkError>);
    re_log_encoding::Encoder::encode(messages).map_err(|e| RecorderError::Rerun(format!("cannot encode the merged recording: {e}")))
}
