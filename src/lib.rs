//! Workspace-level tests (`tests/`) and benches (`benches/`) for the ISMC-NN controller
//! (`ismc-nn`) and the ultrasonic-motor simulator (`usm-plant`). This package has no API of its own.
