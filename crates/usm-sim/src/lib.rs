//! The runner of the ultrasonic-motor simulator: a checked plan in
//! ([`usm_scenario::plan::Plan`]), a run out.
//!
//! - [`runner`]: the discrete loop of docs/design.md §2 (measure, step the controller at
//!   `t_k`, hold `u_k` while the plant integrates over `[t_k, t_k + Ts)`), divergence, and the
//!   all-or-nothing commit of a run's traces;
//! - [`metrics`]: the scores of docs/design.md §5, accumulated sample by sample, and
//!   [`report`], their table;
//! - [`trace`]: MCAP and CSV traces streamed as the run goes, their output path rules, and
//!   reading a trace back; [`faults`], the per-sample fault bits they carry.
//!
//! ```no_run
//! use std::path::Path;
//! use std::sync::atomic::AtomicBool;
//! use usm_scenario::{parse, plan::{Plan, TraceTargets}};
//!
//! let bytes = std::fs::read("configs/paper.toml")?;
//! let parsed = parse::parse(&bytes, parse::Format::Toml, &[])?;
//! let kind = parsed.scenario.controller.kind;
//! let targets = TraceTargets { mcap: Some("paper.mcap".into()), csv: None };
//! let plan = Plan::new(&parsed.scenario, &parsed.source, kind, Path::new("configs"))?
//!     .trace_to(&parsed.source, targets)?;
//! let outcome = usm_sim::runner::run(plan, &AtomicBool::new(false))?;
//! println!("e_ss = {:?} mm, {} records", outcome.metrics.e_ss, outcome.records);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod faults;
pub mod metrics;
pub mod report;
pub mod runner;
pub mod trace;
