//! The scenario's JSON Schema (`usm-cli schema`, `configs/scenario.schema.json`) and the
//! reference printed from it (`usm-cli describe`, `usm-cli check`).
