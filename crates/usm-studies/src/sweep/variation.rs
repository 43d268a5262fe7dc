//! What a sweep varies: a key path with its distribution, and where it was given.

use super::dist::Dist;

/// Where a varied setting was declared, for messages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Origin {
    /// A `--vary KEY=DIST` flag.
    Flag,
    /// `[sweep.vary]` in the scenario file.
    File,
}

/// One varied setting.
#[derive(Clone, Debug, PartialEq)]
pub struct Variation {
    /// Its key path, as `--set` takes it.
    pub key: String,
    /// Its distribution.
    pub dist: Dist,
    /// The text it was given as.
    pub text: String,
    /// Where it was declared.
    pub origin: Origin,
    /// The scenario's value of the setting, for a relative distribution.
    pub base: Option<f64>,
}

impl Variation {
    /// How the user wrote it: `--vary KEY=DIST` or `[sweep.vary] "KEY" = "DIST"`.
    pub fn named(&self) -> String {
        naming(&self.origin, &self.key, &self.text)
    }
}

/// A variation as the user wrote it.
pub(super) fn naming(origin: &Origin, key: &str, text: &str) -> String {
    match origin {
        Origin::Flag => format!("--vary {key}={text}"),
        Origin::File => format!("[sweep.vary] \"{key}\" = \"{text}\""),
    }
}
