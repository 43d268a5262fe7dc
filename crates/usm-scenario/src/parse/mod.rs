//! Reading a scenario from bytes: TOML or JSON, `--set` overrides, and errors that say where
//! (file, line, column, key path), what was found and what was expected.

use std::fmt;
use std::ops::Range;

use crate::composite_section::IsmcNnSection;
use crate::nodes::Nodes;
use crate::scenario::{MAX_NODES, Scenario};

pub(crate) mod keypath;

/// The largest scenario file read (bytes): 1 MiB, more than eighty times the longest scenario
/// in `configs/` (12 KB). Reading stops there whatever the file is (a regular file, a pipe, a device), and
/// a longer file is an error that gives this limit.
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// Why a scenario file could not be read.
#[derive(Debug)]
pub enum ReadError {
    /// The file cannot be opened or read (the operating system's error).
    Io(std::io::Error),
    /// The file holds more than [`MAX_SCENARIO_BYTES`].
    TooLarge,
}

impl fmt::Display for ReadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ReadError::Io(e) => write!(f, "{e}"),
            ReadError::TooLarge => write!(
                f,
                "the file is larger than {} MiB, the most a scenario file may hold: expected \
                 a TOML or JSON scenario of at most {MAX_SCENARIO_BYTES} bytes",
                MAX_SCENARIO_BYTES >> 20
            ),
        }
    }
}

impl std::error::Error for ReadError {}

/// Reads a scenario file, at most [`MAX_SCENARIO_BYTES`] of it: the bytes, or why not.
pub fn read_scenario_file(path: &std::path::Path) -> Result<Vec<u8>, ReadError> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(ReadError::Io)?;
    let mut bytes = Vec::new();
    file.take(MAX_SCENARIO_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(ReadError::Io)?;
    if bytes.len() as u64 > MAX_SCENARIO_BYTES {
        return Err(ReadError::TooLarge);
    }
    Ok(bytes)
}

/// A scenario file's format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// TOML (`.toml`).
    Toml,
    /// JSON (`.json`).
    Json,
}

impl Format {
    /// The format a file name's extension names: `.json` is JSON, anything else TOML.
    pub fn from_path(path: &std::path::Path) -> Self {
        match path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("json") => Format::Json,
            _ => Format::Toml,
        }
    }
}

/// A scenario that cannot be read or cannot be run: where, and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScenarioError {
    /// The file, as the user named it (none for bytes that came from elsewhere).
    pub file: Option<String>,
    /// 1-based line, where the format gives one.
    pub line: Option<usize>,
    /// 1-based column, where the format gives one.
    pub column: Option<usize>,
    /// The key path of the offending value, e.g. `controller.ismc-nn.k1`.
    pub path: Option<String>,
    /// What was found and what was expected.
    pub message: String,
}

impl ScenarioError {
    /// An error at key `path` with `message`, position unknown.
    pub fn at_path(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            file: None,
            line: None,
            column: None,
            path: Some(path.into()),
            message: message.into(),
        }
    }

    fn message(message: impl Into<String>) -> Self {
        Self {
            file: None,
            line: None,
            column: None,
            path: None,
            message: message.into(),
        }
    }

    /// Sets the file name.
    pub fn in_file(mut self, file: impl Into<String>) -> Self {
        self.file = Some(file.into());
        self
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut wrote = false;
        if let Some(file) = &self.file {
            write!(f, "{file}")?;
            if let Some(line) = self.line {
                write!(f, ":{line}")?;
                if let Some(column) = self.column {
                    write!(f, ":{column}")?;
                }
            }
            wrote = true;
        }
        if let Some(path) = &self.path {
            if wrote {
                write!(f, ": ")?;
            }
            write!(f, "`{path}`")?;
            wrote = true;
        }
        if wrote {
            write!(f, ": ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for ScenarioError {}

/// One `--set key.path=value` override. The value is read as a TOML value (`12`, `1e-4`,
/// `"sine"`, `[1, 2, 3]`, `true`); anything that is not one is taken as a string. A part of
/// the path may name an element of a list by its index from 0: `disturbance.terms[1].std`,
/// `controller.ismc-nn.l[0]` (the element must exist: the list's length is not changed).
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    /// The key path, split at dots; each part a key with its indexes, if any (`terms[1]`).
    pub path: Vec<String>,
    /// The value.
    pub value: toml::Value,
}

/// The parts of a key path between its dots (`disturbance.terms[1].std` is `disturbance`,
/// `terms[1]`, `std`), each checked as `--set` and `describe` take it: names separated by
/// single dots, list elements by their index in brackets.
pub fn key_path(key: &str) -> Result<Vec<String>, String> {
    let path: Vec<String> = key.trim().split('.').map(|p| p.trim().to_owned()).collect();
    if path.iter().any(String::is_empty) {
        return Err(format!("`{key}`: a key path is names separated by dots"));
    }
    for part in &path {
        keypath::segment(part).map_err(|e| format!("`{}`: {e}", key.trim()))?;
    }
    Ok(path)
}

impl std::str::FromStr for Override {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let (key, raw) = s
            .split_once('=')
            .ok_or_else(|| format!("`{s}`: expected key.path=value"))?;
        let path = key_path(key)?;
        let raw = raw.trim();
        let parsed = toml::from_str::<toml::Table>(&format!("v = {raw}"))
            .ok()
            .and_then(|mut t| t.remove("v"));
        // A number too large for an f64 (1e400) is not text: say so rather than expect a
        // number of the text "1e400".
        if parsed.is_none()
            && raw.parse::<f64>().is_ok_and(f64::is_infinite)
            && !raw.to_ascii_lowercase().contains("inf")
        {
            return Err(format!(
                "`{}`: {raw} is beyond the largest number, about +-1.8e308",
                key.trim()
            ));
        }
        // Nor is a whole number too large for TOML's 64-bit signed integers (a seed of 2^64 - 1).
        let digits = raw.strip_prefix(['+', '-']).unwrap_or(raw).replace('_', "");
        if parsed.is_none() && !digits.is_empty() && digits.bytes().all(|b| b.is_ascii_digit()) {
            return Err(format!(
                "`{}`: {raw} is beyond the largest whole number a scenario can hold, \
                 9223372036854775807 (2^63 - 1, TOML's integers)",
                key.trim()
            ));
        }
        let value = parsed.unwrap_or_else(|| toml::Value::String(raw.to_owned()));
        Ok(Self { path, value })
    }
}

impl Override {
    /// The key path as written, e.g. `disturbance.terms[1].std`.
    pub fn key(&self) -> String {
        self.path.join(".")
    }
}

/// A scenario read from a file, with the text it was read from (to locate the errors found
/// after reading).
#[derive(Clone, Debug)]
pub struct Parsed {
    /// The scenario, its network at the node count the file gives.
    pub scenario: Scenario,
    /// Where its keys are in the file.
    pub source: Source,
}

/// The text a scenario was parsed from, for locating errors found after parsing.
#[derive(Clone, Debug)]
pub struct Source {
    text: String,
    format: Format,
    /// Whether `text` was regenerated after `--set` overrides (its positions are not the file's).
    regenerated: bool,
    /// Whether `controller.ismc-nn.l` is given, and so fixes the network's node count.
    nodes_given: bool,
}

impl Source {
    /// Whether the document gives the key at `path` (`controller.ismc-nn.model`), or it is
    /// left to its default.
    pub fn has(&self, path: &str) -> bool {
        match self.format {
            Format::Toml => toml_value_at(&self.text, path).is_some(),
            Format::Json => {
                let Ok(mut value) = serde_json::from_str::<serde_json::Value>(&self.text) else {
                    return false;
                };
                for part in path.split('.') {
                    let (key, indexes) = split_indexes(part);
                    let Some(next) = value.get_mut(key).map(std::mem::take) else {
                        return false;
                    };
                    value = next;
                    for i in indexes {
                        let Some(next) = value.get_mut(i).map(std::mem::take) else {
                            return false;
                        };
                        value = next;
                    }
                }
                true
            }
        }
    }

    /// Locates a key path in the file: an error at `path` with `message`, with the line and
    /// column of the value when the format allows.
    pub fn error_at(&self, path: &str, message: impl Into<String>) -> ScenarioError {
        let mut err = ScenarioError::at_path(path, message);
        if self.format == Format::Toml
            && !self.regenerated
            && let Some(span) = toml_span(&self.text, path)
        {
            let (line, column) = line_column(&self.text, span.start);
            err.line = Some(line);
            err.column = Some(column);
        }
        err
    }
}

/// Parses a scenario from `bytes` in `format` and applies `overrides`. Errors name the key path
/// and, where the format allows, the line and column.
pub fn parse(
    bytes: &[u8],
    format: Format,
    overrides: &[Override],
) -> Result<Parsed, ScenarioError> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let start = e.valid_up_to();
        let prefix = String::from_utf8_lossy(&bytes[..start]);
        let (line, column) = line_column(&prefix, start);
        ScenarioError {
            line: Some(line),
            column: Some(column),
            ..ScenarioError::message("the file is not UTF-8 text")
        }
    })?;
    let (text, l, regenerated, positional) = match format {
        Format::Toml => prepare_toml(text, overrides)?,
        Format::Json => prepare_json(text, overrides)?,
    };
    let nodes = node_count(l);
    let source = Source {
        text,
        format,
        regenerated,
        nodes_given: l.is_some(),
    };
    if let Some(path) = positional {
        let mut err = source.error_at(&path, LISTED_SETTINGS);
        if regenerated {
            err.message
                .push_str(" (in the scenario after the --set overrides)");
        }
        return Err(err);
    }
    // The one place where the node count is chosen: the section is read at the count the file
    // gives, then held as `IsmcNnNodes`.
    macro_rules! dispatch {
        ($($n:literal $variant:ident)*) => {
            match nodes {
                $($n => deserialize::<$n>(&source)?.erase(Nodes::$variant),)*
                _ => {
                    return Err(source.error_at(
                        "controller.ismc-nn.l",
                        format!(
                            "found {nodes} nodes, expected 1 to {MAX_NODES} (one rate per node)"
                        ),
                    ))
                }
            }
        };
    }
    let scenario = dispatch!(1 N1 2 N2 3 N3 4 N4 5 N5 6 N6 7 N7 8 N8);
    Ok(Parsed { scenario, source })
}

/// The node count a document asks for: the length of `controller.ismc-nn.l`, or 3 when absent
/// (the deserializer then says what is missing).
fn node_count(l: Option<usize>) -> usize {
    l.unwrap_or(3)
}

/// The text to parse, the length of `controller.ismc-nn.l` if given, whether `text` was
/// regenerated, and the first listed setting's path.
fn prepare_toml(
    text: &str,
    overrides: &[Override],
) -> Result<(String, Option<usize>, bool, Option<String>), ScenarioError> {
    let mut table: toml::Table = toml::from_str(text).map_err(|e| toml_error(text, &e, None))?;
    let regenerated = !overrides.is_empty();
    for o in overrides {
        set_toml(&mut table, &o.path, o.value.clone())?;
    }
    let positional = listed_settings_toml(&table, "");
    let l = table
        .get("controller")
        .and_then(|c| c.get("ismc-nn"))
        .and_then(|c| c.get("l"))
        .and_then(|l| l.as_array())
        .map(Vec::len);
    let text = if regenerated {
        toml::to_string(&table).map_err(|e| ScenarioError::message(e.to_string()))?
    } else {
        text.to_owned()
    };
    Ok((text, l, regenerated, positional))
}

fn set_toml(
    table: &mut toml::Table,
    path: &[String],
    value: toml::Value,
) -> Result<(), ScenarioError> {
    let mut root = toml::Value::Table(std::mem::take(table));
    let result = keypath::set(&mut root, path, value);
    if let toml::Value::Table(t) = root {
        *table = t;
    }
    result
}

/// As [`prepare_toml`], for a JSON document.
fn prepare_json(
    text: &str,
    overrides: &[Override],
) -> Result<(String, Option<usize>, bool, Option<String>), ScenarioError> {
    let mut doc: serde_json::Value =
        serde_json::from_str(text).map_err(|e| json_error(&e, None))?;
    let regenerated = !overrides.is_empty();
    for o in overrides {
        if let toml::Value::Float(x) = o.value
            && !x.is_finite()
        {
            return Err(ScenarioError::at_path(
                o.path.join("."),
                format!(
                    "--set: found {x}, but JSON has no NaN or infinity: expected a finite number"
                ),
            ));
        }
        let value =
            serde_json::to_value(&o.value).map_err(|e| ScenarioError::message(e.to_string()))?;
        keypath::set(&mut doc, &o.path, value)?;
    }
    let positional = listed_settings_json(&doc, "");
    let l = doc
        .pointer("/controller/ismc-nn/l")
        .and_then(|l| l.as_array())
        .map(Vec::len);
    let text = if regenerated {
        serde_json::to_string_pretty(&doc).map_err(|e| ScenarioError::message(e.to_string()))?
    } else {
        text.to_owned()
    };
    Ok((text, l, regenerated, positional))
}

/// The keys whose value is a list of values: the per-node vectors of `[controller.ismc-nn]`, a
/// staircase reference's `speeds` and `[sweep] controllers` (names). Every other list in a scenario holds tables (fault
/// intervals, sine components, disturbance terms).
const NUMBER_LISTS: [&str; 5] = ["l", "lambda", "w0", "speeds", "controllers"];

/// What a list where settings by name are expected is told.
const LISTED_SETTINGS: &str = "found a list of values where settings go by name: expected a \
    table (such as { a1 = 202.0, a0 = 248.4 }) or a list of tables; only `l`, `lambda`, `w0` \
    and a staircase's `speeds` take a list of numbers (and `sweep.controllers` one of names)";

/// The key path of the first list in `table` (at `prefix`) that holds values other than tables
/// at a key that takes no list of numbers (a table of settings given by position, which the
/// reader would take without the key names): the list's own path, or its item's when the item
/// is a list.
fn listed_settings_toml(table: &toml::Table, prefix: &str) -> Option<String> {
    table.iter().find_map(|(key, value)| {
        let path = join_key(prefix, key);
        match value {
            toml::Value::Table(t) => listed_settings_toml(t, &path),
            toml::Value::Array(_) if NUMBER_LISTS.contains(&key.as_str()) => None,
            toml::Value::Array(items) => {
                items.iter().enumerate().find_map(|(i, item)| match item {
                    toml::Value::Table(t) => listed_settings_toml(t, &format!("{path}[{i}]")),
                    toml::Value::Array(_) => Some(format!("{path}[{i}]")),
                    _ => Some(path.clone()),
                })
            }
            _ => None,
        }
    })
}

/// [`listed_settings_toml`] for a JSON document.
fn listed_settings_json(value: &serde_json::Value, prefix: &str) -> Option<String> {
    let serde_json::Value::Object(map) = value else {
        return None;
    };
    map.iter().find_map(|(key, value)| {
        let path = join_key(prefix, key);
        match value {
            serde_json::Value::Object(_) => listed_settings_json(value, &path),
            serde_json::Value::Array(_) if NUMBER_LISTS.contains(&key.as_str()) => None,
            serde_json::Value::Array(items) => {
                items.iter().enumerate().find_map(|(i, item)| match item {
                    serde_json::Value::Object(_) => {
                        listed_settings_json(item, &format!("{path}[{i}]"))
                    }
                    serde_json::Value::Array(_) => Some(format!("{path}[{i}]")),
                    _ => Some(path.clone()),
                })
            }
            _ => None,
        }
    })
}

/// `prefix.key`, or `key` at the top.
fn join_key(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_owned()
    } else {
        format!("{prefix}.{key}")
    }
}

fn deserialize<const N: usize>(
    source: &Source,
) -> Result<Scenario<IsmcNnSection<N>>, ScenarioError> {
    let text = source.text.as_str();
    let note = |mut e: ScenarioError| {
        // inside a tagged section the message starts with the key path within it
        let (inner, message) = usm_plant::serde_tagged::split_path(&e.message);
        if let Some(inner) = inner {
            let full = match &e.path {
                Some(outer) => format!("{outer}.{inner}"),
                None => inner.to_owned(),
            };
            let message = message.to_owned();
            // the deserializer's position is the section's end: locate the key instead
            let located = source.error_at(&full, "");
            (e.line, e.column) = (located.line, located.column);
            e.path = Some(full);
            e.message = message;
        }
        let (path, mut message) = plain_words(e.path.take(), &e.message);
        // a whole number whose setting takes more than its type's 0 (`sim.substeps` >= 1)
        if let Some(min) = path.as_deref().and_then(crate::describe::minimum)
            && min > 0.0
        {
            message = message
                .replace(
                    "a whole number from 0 to",
                    &format!("a whole number from {min} to"),
                )
                .replace("a whole number >= 0", &format!("a whole number >= {min}"));
        }
        // TOML hands a date or time to serde as a table: say what it is
        if source.format == Format::Toml
            && message.starts_with("found a table")
            && let Some(when) = path.as_deref().and_then(|p| datetime_at(text, p))
        {
            message = message.replacen(
                "found a table",
                &format!(
                    "found the date or time {when} (TOML reads an unquoted date or time as one)"
                ),
                1,
            );
        }
        e.path = path;
        e.message = message;
        // a per-node vector of the wrong length: say where the node count comes from
        let per_node = format!("{} one per node", nodes_text(N));
        if e.path.as_deref() == Some("controller.ismc-nn.l") {
            // `l` itself fixes the count
            e.message = e.message.replace(
                &per_node,
                &format!("a list of 1 to {MAX_NODES} numbers, one per node"),
            );
        } else if e.message.contains("one per node") && source.nodes_given {
            e.message
                .push_str(&format!(" (`controller.ismc-nn.l` has {N})"));
        } else if e.message.contains("one per node") {
            e.message.push_str(&format!(
                " (without `controller.ismc-nn.l`, as with preset = \"paper\", the network has \
                 {N} nodes; give `l` with one rate per node for another count)"
            ));
        }
        if source.regenerated {
            e.line = None;
            e.column = None;
            e.message
                .push_str(" (in the scenario after the --set overrides)");
        }
        e
    };
    match source.format {
        Format::Toml => {
            let de =
                toml::Deserializer::parse(text).map_err(|e| note(toml_error(text, &e, None)))?;
            serde_path_to_error::deserialize(de).map_err(|e| {
                let path = path_of(e.path());
                note(toml_error(text, e.inner(), path))
            })
        }
        Format::Json => {
            let mut de = serde_json::Deserializer::from_str(text);
            let scenario = serde_path_to_error::deserialize(&mut de).map_err(|e| {
                let path = path_of(e.path());
                note(json_error(e.inner(), path))
            })?;
            de.end().map_err(|e| note(json_error(&e, None)))?;
            Ok(scenario)
        }
    }
}

/// "a list of 3 numbers," as the per-node vectors' reader says it (see ismc-nn).
fn nodes_text(n: usize) -> String {
    if n == 1 {
        "a list of 1 number,".to_owned()
    } else {
        format!("a list of {n} numbers,")
    }
}

/// serde's messages in the words of a scenario's author: "found 3, expected a whole number >= 0"
/// rather than "invalid value: integer `-1`, expected u64". Also moves a missing key into the
/// path. Messages of other shapes are returned as they are.
fn plain_words(path: Option<String>, message: &str) -> (Option<String>, String) {
    let join = |key: &str| match &path {
        Some(p) if p.rsplit('.').next() == Some(key) => p.clone(),
        Some(p) => format!("{p}.{key}"),
        None => key.to_owned(),
    };
    if let Some(rest) = message.strip_prefix("missing field `")
        && let Some((key, tail)) = rest.split_once('`')
    {
        let expected = tail
            .strip_prefix(", expected ")
            .map(|e| format!(", expected {}", expected_words(e)))
            .unwrap_or_default();
        return (
            Some(join(key)),
            format!("missing: this key is required here{expected}"),
        );
    }
    if let Some(rest) = message.strip_prefix("unknown field `")
        && let Some((key, tail)) = rest.split_once('`')
    {
        let full = join(key);
        let path = Some(match full.strip_suffix(key) {
            Some(parent) => format!("{parent}{}", clipped(key)),
            None => full,
        });
        let tail = if let Some(e) = tail.strip_prefix(", expected ") {
            format!(", expected {}", expected_words(e))
        } else if tail == ", there are no fields" {
            ": this section takes no keys".to_owned()
        } else {
            tail.to_owned()
        };
        return (path, format!("unknown key{tail}"));
    }
    if let Some(rest) = message.strip_prefix("duplicate field `")
        && let Some((key, _)) = rest.split_once('`')
    {
        return (Some(join(key)), "the key is given twice".to_owned());
    }
    if let Some(rest) = message.strip_prefix("unknown variant `")
        && let Some((name, tail)) = rest.split_once('`')
    {
        let expected = tail
            .strip_prefix(", expected ")
            .map(expected_words)
            .unwrap_or_else(|| "another name".to_owned());
        return (
            path,
            format!("found \"{}\", expected {expected}", clipped(name)),
        );
    }
    if message == "data did not match any variant of untagged enum ControllerNames" {
        return (
            path,
            "expected the controllers' names, in one text separated by commas \
             (\"ismc-nn, pid\") or as a list ([\"ismc-nn\", \"pid\"])"
                .to_owned(),
        );
    }
    if message == "invalid type: unit variant, expected struct variant"
        && let Some(p) = &path
    {
        // `velocity = "estimated"`: the path ends with the variant's name
        let (parent, name) = p.rsplit_once('.').unwrap_or(("", p));
        let message = format!(
            "found \"{name}\" without its settings, expected them with it: \
             {{ {name} = {{ ... }} }}"
        );
        return ((!parent.is_empty()).then(|| parent.to_owned()), message);
    }
    for prefix in ["invalid type: ", "invalid value: "] {
        if let Some(rest) = message.strip_prefix(prefix)
            && let Some((found, expected)) = rest.split_once(", expected ")
        {
            return (
                path,
                format!(
                    "found {}, expected {}",
                    found_words(found),
                    expected_words(expected)
                ),
            );
        }
    }
    if let Some(rest) = message.strip_prefix("invalid length ")
        && let Some((len, expected)) = rest.split_once(", expected ")
    {
        let found = match len {
            "1" => "a list of 1 value".to_owned(),
            len => format!("a list of {len} values"),
        };
        return (
            path,
            format!("found {found}, expected {}", expected_words(expected)),
        );
    }
    // the TOML reader's own messages for an enum given as a table (`velocity = { .. }`)
    if let Some(rest) = message.strip_prefix("unexpected keys in table: ")
        && let Some((keys, available)) = rest.split_once(", available keys: ")
    {
        let first = keys.split(", ").next().unwrap_or(keys);
        return (
            Some(join(first)),
            format!("unknown key, expected one of: {available}"),
        );
    }
    if message == "expected empty table"
        && let Some(p) = &path
    {
        let name = p.rsplit('.').next().unwrap_or(p);
        return (
            path.clone(),
            format!("found settings, but \"{name}\" takes none: expected \"{name}\" alone"),
        );
    }
    if message == "wanted string or table" {
        return (
            path,
            "expected a name in quotes (or a table of settings)".to_owned(),
        );
    }
    (path, message.to_owned())
}

/// Characters of a text found that a message quotes: a longer one is cut.
const QUOTED_CHARS: usize = 60;

/// `text` as a message quotes it: whole up to [`QUOTED_CHARS`] characters, else its start and
/// its length (a scenario may hold a text of a megabyte).
fn clipped(text: &str) -> String {
    let n = text.chars().count();
    if n <= QUOTED_CHARS {
        return text.to_owned();
    }
    let start: String = text.chars().take(QUOTED_CHARS).collect();
    format!("{start}... ({n} characters)")
}

/// What serde says was found (`integer `3``, `string "x"`, `sequence`), as a reader says it.
fn found_words(found: &str) -> String {
    let quoted = |s: &str| s.trim_matches('`').to_owned();
    if let Some(n) = found.strip_prefix("integer ") {
        return quoted(n);
    }
    if let Some(x) = found.strip_prefix("floating point ") {
        return quoted(x);
    }
    if let Some(b) = found.strip_prefix("boolean ") {
        return quoted(b);
    }
    if let Some(s) = found.strip_prefix("string ") {
        let inner = s.strip_prefix('"').and_then(|s| s.strip_suffix('"'));
        return match inner {
            Some(text) => format!("the text \"{}\"", clipped(text)),
            None => format!("the text {}", clipped(s)),
        };
    }
    if let Some(c) = found.strip_prefix("character ") {
        return format!("the text \"{}\"", quoted(c));
    }
    match found {
        "sequence" => "a list".to_owned(),
        "map" => "a table".to_owned(),
        "unit value" | "null" => "nothing (null)".to_owned(),
        "unit variant" => "a bare name".to_owned(),
        "struct variant" | "newtype variant" | "tuple variant" => "a name with settings".to_owned(),
        other => other.to_owned(),
    }
}

/// What serde says was expected (`f64`, `usize`, `a boolean`, `struct X`, `` `a` or `b` ``), as
/// a reader says it.
fn expected_words(expected: &str) -> String {
    // a list of names: "one of `a`, `b`", "`a` or `b`", "`a`"
    let names = expected.strip_prefix("one of ").unwrap_or(expected);
    if names.starts_with('`') {
        let list: Vec<&str> = names
            .split(['`', ','])
            .map(str::trim)
            .filter(|n| !n.is_empty() && *n != "or")
            .collect();
        if !list.is_empty() {
            return format!("one of: {}", list.join(", "));
        }
    }
    match expected {
        "f64" | "f32" => "a number".to_owned(),
        "u8" => "a whole number from 0 to 255".to_owned(),
        "u16" => "a whole number from 0 to 65535".to_owned(),
        "u32" => "a whole number from 0 to 4294967295".to_owned(),
        "u64" | "u128" | "usize" => "a whole number >= 0".to_owned(),
        "i8" | "i16" | "i32" | "i64" | "i128" | "isize" => "a whole number".to_owned(),
        "a boolean" => "true or false".to_owned(),
        "a string" => "text in quotes".to_owned(),
        "a sequence" => "a list".to_owned(),
        "struct variant" => "the name with its settings, as a table".to_owned(),
        "unit variant" => "a bare name in quotes".to_owned(),
        other if other.starts_with("struct ") || other.starts_with("a map") => "a table".to_owned(),
        other => other.to_owned(),
    }
}

fn path_of(path: &serde_path_to_error::Path) -> Option<String> {
    let p = path.to_string();
    (p != ".").then_some(p)
}

fn toml_error(text: &str, e: &toml::de::Error, path: Option<String>) -> ScenarioError {
    let (line, column) = match e.span() {
        Some(span) => {
            let (l, c) = line_column(text, span.start);
            (Some(l), Some(c))
        }
        None => (None, None),
    };
    ScenarioError {
        file: None,
        line,
        column,
        path,
        message: e.message().trim().to_owned(),
    }
}

fn json_error(e: &serde_json::Error, path: Option<String>) -> ScenarioError {
    let message = e.to_string();
    // serde_json appends " at line L column C"; the position is reported separately.
    let message = match message.rfind(" at line ") {
        Some(i) => message[..i].to_owned(),
        None => message,
    };
    ScenarioError {
        file: None,
        line: (e.line() > 0).then_some(e.line()),
        column: (e.line() > 0).then_some(e.column()),
        path,
        message,
    }
}

/// 1-based line and column (in characters) of byte offset `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// The span of the value at `path` (`a.b.c`, `a.b[2]`) in a TOML document.
fn toml_span(text: &str, path: &str) -> Option<Range<usize>> {
    let root = toml::de::DeTable::parse(text).ok()?;
    let mut span = root.span();
    let mut value: Option<&toml::de::DeValue<'_>> = None;
    let root_table = root.get_ref();
    for part in path.split('.') {
        let (key, indexes) = split_indexes(part);
        let table = match value {
            None => root_table,
            Some(toml::de::DeValue::Table(t)) => t,
            Some(_) => return Some(span),
        };
        let Some(entry) = table.get(key) else {
            return Some(span);
        };
        span = entry.span();
        let mut v = entry.get_ref();
        for i in indexes {
            match v {
                toml::de::DeValue::Array(a) => match a.get(i) {
                    Some(item) => {
                        span = item.span();
                        v = item.get_ref();
                    }
                    None => return Some(span),
                },
                _ => return Some(span),
            }
        }
        value = Some(v);
    }
    Some(span)
}

/// The value at the key path `path` of the TOML document `text`, if it has one.
fn toml_value_at(text: &str, path: &str) -> Option<toml::Value> {
    let root: toml::Table = toml::from_str(text).ok()?;
    let mut value: Option<&toml::Value> = None;
    for part in path.split('.') {
        let (key, indexes) = split_indexes(part);
        value = match value {
            None => root.get(key),
            Some(v) => v.get(key),
        };
        for i in indexes {
            value = value?.get(i);
        }
    }
    value.cloned()
}

/// The TOML date or time at the key path `path` of the document `text`, if that is what is
/// there.
fn datetime_at(text: &str, path: &str) -> Option<String> {
    match toml_value_at(text, path)? {
        toml::Value::Datetime(when) => Some(when.to_string()),
        _ => None,
    }
}

/// `l[1][2]` -> (`l`, [1, 2]).
fn split_indexes(part: &str) -> (&str, Vec<usize>) {
    let (key, rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
    let indexes = rest
        .split('[')
        .filter_map(|s| s.trim_end_matches(']').parse().ok())
        .collect();
    (key, indexes)
}

/// The key of the first `--set` in `overrides` that adds `[controller.ismc-nn.composite]` to a
/// scenario (`bytes`, in `format`) that has no such table by setting a key inside it
/// (`--set controller.ismc-nn.composite.kappa=3`): since the table's presence turns the
/// composite law on, with every other key at its recommended value, the caller says so. `None`
/// when the file has the table, when an earlier `--set` gives the table itself
/// (`controller.ismc-nn.composite={}`, which says what it does), or when the file does not
/// parse (its own error is reported then).
pub fn added_by_override(bytes: &[u8], format: Format, overrides: &[Override]) -> Option<String> {
    const TABLE: [&str; 3] = [
        "controller",
        "ismc-nn",
        crate::composite_section::COMPOSITE_KEY,
    ];
    let text = std::str::from_utf8(bytes).ok()?;
    let has_table = match format {
        Format::Toml => {
            let doc: toml::Table = toml::from_str(text).ok()?;
            doc.get(TABLE[0])
                .and_then(|c| c.get(TABLE[1]))
                .and_then(|c| c.get(TABLE[2]))
                .is_some()
        }
        Format::Json => {
            let doc: serde_json::Value = serde_json::from_str(text).ok()?;
            doc.get(TABLE[0])
                .and_then(|c| c.get(TABLE[1]))
                .and_then(|c| c.get(TABLE[2]))
                .is_some()
        }
    };
    if has_table {
        return None;
    }
    for o in overrides {
        if o.path.len() >= TABLE.len() && o.path[..TABLE.len()] == TABLE {
            return (o.path.len() > TABLE.len()).then(|| o.key());
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_count_from_one() {
        assert_eq!(line_column("ab\ncd", 0), (1, 1));
        assert_eq!(line_column("ab\ncd", 4), (2, 2));
    }

    #[test]
    fn overrides_parse_toml_values() {
        let o: Override = "controller.ismc-nn.k1=12.5".parse().expect("valid");
        assert_eq!(o.path, ["controller", "ismc-nn", "k1"]);
        assert_eq!(o.value, toml::Value::Float(12.5));
        let o: Override = "reference.kind = sine".parse().expect("valid");
        assert_eq!(o.value, toml::Value::String("sine".into()));
        let o: Override = "controller.ismc-nn.l=[1, 2]".parse().expect("valid");
        assert!(o.value.is_array());
        assert!("no-equals".parse::<Override>().is_err());
        assert!("a..b=1".parse::<Override>().is_err());
    }

    #[test]
    fn spans_follow_key_paths() {
        let text = "duration = 1.0\n[controller.ismc-nn]\nk1 = -1.0\nl = [1.0, -2.0]\n";
        let span = toml_span(text, "controller.ismc-nn.k1").expect("found");
        assert_eq!(line_column(text, span.start), (3, 6));
        let span = toml_span(text, "controller.ismc-nn.l[1]").expect("found");
        assert_eq!(&text[span], "-2.0");
    }
}
