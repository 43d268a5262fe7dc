//! `usm-cli schema`: the JSON Schema of a scenario file.

use crate::output::{Failure, emit};

/// Prints the schema (what `configs/scenario.schema.json` holds).
pub fn schema() -> Result<(), Failure> {
    emit(&usm_scenario::schema::scenario_schema_text(), false)
}
