//! A pipeline file over the defaults: the file's keys replace the defaults' keys, table by
//! table, and every key the file sets must be one the settings have.

use serde::Serialize;
use serde::de::DeserializeOwned;
use toml::{Table, Value};

use super::PipelineError;

/// `user` laid over `default`, deserialised and checked key by key.
pub(super) fn overlay<T: Serialize + DeserializeOwned>(file: &str, text: &str, default: &T, user: Table) -> Result<T, PipelineError> {
    let err = |field: Option<String>, message: String| {
        let line = field.as_deref().and_then(|f| line_of(text, f));
        PipelineError { file: file.to_string(), line, field, message }
    };
    let mut merged = match Value::try_from(default) {
        Ok(Value::Table(t)) => t,
        _ => return Err(err(None, "internal: the default settings are not a table".into())),
    };
    overlay_table(&mut merged, user.clone());
    let settings: T = serde_path_to_error::deserialize(Value::Table(merged)).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        err(Some(path).filter(|p| !p.is_empty() && p != "."), inner.message().trim().to_string())
    })?;
    // Structs that ignore unknown fields would let a misspelt key through: every key the file
    // sets must be in the settings read back.
    let back = match Value::try_from(&settings) {
        Ok(Value::Table(t)) => t,
        _ => return Err(err(None, "internal: the settings are not a table".into())),
    };
    if let Some(path) = first_unknown(&user, &back, "") {
        let known = parent_keys(&back, &path);
        return Err(err(Some(path), format!("unknown key (known here: {known})")));
    }
    Ok(settings)
}

/// Lays `user` over `base`. A table whose one key differs from the default's one key is an
/// enum variant changed: it replaces the default's whole.
fn overlay_table(base: &mut Table, user: Table) {
    for (key, value) in user {
        match (base.get_mut(&key), value) {
            (Some(Value::Table(b)), Value::Table(u)) => {
                let variant_change = b.len() == 1 && u.len() == 1 && b.keys().next() != u.keys().next();
                if variant_change {
                    *b = u;
                } else {
                    overlay_table(b, u);
                }
            }
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// The first key path of `user` that `back` does not have.
fn first_unknown(user: &Table, back: &Table, prefix: &str) -> Option<String> {
    for (key, value) in user {
        let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
        match (back.get(key), value) {
            (None, _) => return Some(path),
            (Some(Value::Table(b)), Value::Table(u)) => {
                if let Some(p) = first_unknown(u, b, &path) {
                    return Some(p);
                }
            }
            _ => {}
        }
    }
    None
}

/// The keys beside `path`'s last segment, for the message.
fn parent_keys(back: &Table, path: &str) -> String {
    let mut table = back;
    let segments: Vec<&str> = path.split('.').collect();
    for s in &segments[..segments.len().saturating_sub(1)] {
        match table.get(*s) {
            Some(Value::Table(t)) => table = t,
            _ => break,
        }
    }
    table.keys().cloned().collect::<Vec<_>>().join(", ")
}

/// The line where `field` (a dotted path) is set in `text`, when it can be found: a
/// `key = ...` line under its `[table]` header, or the header of a table.
pub(super) fn line_of(text: &str, field: &str) -> Option<u32> {
    let mut table = String::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(h) = t.strip_prefix('[').and_then(|h| h.strip_suffix(']')) {
            table = h.trim().to_string();
            if table == field {
                return Some(i as u32 + 1);
            }
            continue;
        }
        if let Some((k, _)) = t.split_once('=') {
            let k = k.trim().trim_matches('"');
            let full = if table.is_empty() { k.to_string() } else { format!("{table}.{k}") };
            if full == field {
                return Some(i as u32 + 1);
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_lines_of_keys_and_tables() {
        let text = "name = \"a\"\n\n[grasp]\nforce = 3\n[mpc.inner]\nx = 1\n";
        assert_eq!(line_of(text, "name"), Some(1));
        assert_eq!(line_of(text, "grasp.force"), Some(4));
        assert_eq!(line_of(text, "mpc.inner"), Some(5));
        assert_eq!(line_of(text, "mpc.inner.x"), Some(6));
        assert_eq!(line_of(text, "nothing"), None);
    }
}
