//! JSON channels: numeric fields (and booleans) become signals named
//! `topic.field.path`, with units from a `jsonschema` schema's `unit` keywords.

use std::collections::HashMap;
use std::sync::Arc;

/// Units by field path, from a schema: parsed once per schema, shared by its channels.
pub(super) type Units = HashMap<String, String>;

/// How one JSON channel's fields become signals.
#[derive(Debug, Default)]
pub(super) struct JsonChannel {
    /// Signal name prefix: the topic without its leading `/`, `/` turned to `.`.
    pub(super) prefix: String,
    /// The channel id (a name another source took is qualified with it).
    pub(super) id: u16,
    /// Units by field path, from the schema (shared with its other channels).
    pub(super) units: Arc<Units>,
    /// Field path -> signal index in the table.
    pub(super) signals: HashMap<String, usize>,
    /// Some of its fields were past the signal limit (reported once).
    pub(super) over_limit: bool,
}

/// `unit` keywords of a JSON schema's properties, by field path.
pub(super) fn schema_units(schema: &[u8]) -> Units {
    let mut units = HashMap::new();
    if let Ok(value) = serde_json::from_slice::<serde_json::Value>(schema) {
        collect_units(&value, "", 0, &mut units);
    }
    units
}

fn collect_units(
    schema: &serde_json::Value,
    path: &str,
    depth: usize,
    units: &mut HashMap<String, String>,
) {
    let Some(properties) = schema.get("properties").and_then(|p| p.as_object()) else {
        return;
    };
    if depth > 16 {
        return;
    }
    for (field, sub) in properties {
        let full = if path.is_empty() {
            field.clone()
        } else {
            format!("{path}.{field}")
        };
        if let Some(unit) = sub.get("unit").and_then(|u| u.as_str()) {
            units.insert(full.clone(), unit.to_owned());
        }
        collect_units(sub, &full, depth + 1, units);
    }
}

/// Calls `emit(path, value)` for every number (and boolean, as 0/1) in a JSON value;
/// object fields join with `.`, array elements by index. Depth is bounded.
pub(super) fn visit_numbers(
    value: &serde_json::Value,
    path: &mut String,
    depth: usize,
    emit: &mut dyn FnMut(&str, f64),
) {
    use serde_json::Value;
    if depth > 16 {
        return;
    }
    match value {
        Value::Number(n) => {
            if let Some(x) = n.as_f64() {
                emit(path, x);
            }
        }
        Value::Bool(b) => emit(path, f64::from(u8::from(*b))),
        Value::Object(map) => {
            for (key, sub) in map {
                let len = path.len();
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(key);
                visit_numbers(sub, path, depth + 1, emit);
                path.truncate(len);
            }
        }
        Value::Array(items) => {
            for (i, sub) in items.iter().enumerate().take(1024) {
                let len = path.len();
                if !path.is_empty() {
                    path.push('.');
                }
                path.push_str(&i.to_string());
                visit_numbers(sub, path, depth + 1, emit);
                path.truncate(len);
            }
        }
        _ => {}
    }
}
