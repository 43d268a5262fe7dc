//! The JSON Schema of a scenario file, generated from the settings types (their doc comments
//! are its descriptions), which `describe` and `check` read ([`crate::describe`]): one source for the
//! rustdoc, the command line and an editor.

use serde_json::Value;

use crate::scenario::Scenario;

/// The JSON Schema (draft 7) of a whole scenario file, as `usm-cli schema` prints it and
/// `configs/scenario.schema.json` holds it.
pub fn scenario_schema() -> Value {
    let generator = schemars::generate::SchemaSettings::draft07().into_generator();
    let mut schema = generator.into_root_schema_for::<Scenario>().to_value();
    if let Some(object) = schema.as_object_mut() {
        object.insert(
            "title".to_owned(),
            Value::String("usm-cli scenario".to_owned()),
        );
    }
    schema
}

/// The schema as `usm-cli schema` prints it: pretty JSON with a final newline.
pub fn scenario_schema_text() -> String {
    let text = serde_json::to_string_pretty(&scenario_schema()).unwrap_or_default();
    format!("{text}\n")
}
