//! Scenario files of the ultrasonic-motor simulator (docs/design.md §4) and the checked plan of
//! a run: everything between the bytes of a file and a run that can be trusted.
//!
//! - [`parse`]: TOML or JSON from bytes, `--set` overrides ([`parse::Override`]), and errors
//!   that say where (file, line, column, key path), what was found and what was expected;
//! - [`scenario`]: the scenario's types, each section deserialized straight into the settings
//!   type of the crate that owns it (`usm_plant`, `ismc_nn`), with [`preset`]s and the
//!   `[controller.ismc-nn]` section ([`composite_section`], the network's node count held by
//!   [`nodes`]) and the trace's settings ([`trace_settings`]);
//! - [`schema`] and [`describe`]: the JSON Schema of a file and the reference text of each key,
//!   generated from the same types and their doc comments;
//! - [`warnings`]: settings that are legal but almost surely a mistake;
//! - [`plan`]: [`plan::Plan::new`], the one step that checks a scenario for one controller and
//!   builds every part of its run, so that a runner receives only what is right.
//!
//! ```
//! use std::path::Path;
//! use usm_scenario::{parse, plan::Plan};
//!
//! let text = "duration = 0.01\n[controller]\nkind = \"ismc-nn\"\n[controller.ismc-nn]\npreset = \"paper\"\n";
//! let parsed = parse::parse(text.as_bytes(), parse::Format::Toml, &[])?;
//! let kind = parsed.scenario.controller.kind;
//! let plan = Plan::new(&parsed.scenario, &parsed.source, kind, Path::new("."))?;
//! assert_eq!(plan.samples, 101); // 0.01 s at the paper's Ts = 1e-4 s, both ends
//!
//! let bad = text.replace("duration = 0.01", "duration = -1.0");
//! let parsed = parse::parse(bad.as_bytes(), parse::Format::Toml, &[])?;
//! let err = Plan::new(&parsed.scenario, &parsed.source, kind, Path::new(".")).unwrap_err();
//! assert_eq!(
//!     err.in_file("s.toml").to_string(),
//!     "s.toml:1:12: `duration`: found -1, expected a finite time > 0 s"
//! );
//! # Ok::<(), usm_scenario::parse::ScenarioError>(())
//! ```

pub mod composite_section;
pub mod describe;
pub mod nodes;
pub mod parse;
pub mod plan;
pub mod preset;
pub mod printable;
pub mod scenario;
pub mod schema;
pub mod trace_settings;
pub mod warnings;

pub use nodes::MAX_NODES;
pub use scenario::{ControllerKind, Scenario};
