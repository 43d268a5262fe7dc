//! Key paths of `--set` (and of the overrides other commands build the same way) with list
//! elements: `disturbance.terms[1].std`, `controller.ismc-nn.l[0]`, in TOML and JSON
//! documents alike.

use super::ScenarioError;

/// One part of a key path between dots: a key and the list indexes after it (`terms[1]` is
/// `terms` and `[1]`; `l[0][2]` has two).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Segment<'a> {
    /// The key.
    pub key: &'a str,
    /// The indexes, outermost first.
    pub indexes: Vec<usize>,
}

/// Reads one part of a key path; the error says what a part looks like.
pub(crate) fn segment(part: &str) -> Result<Segment<'_>, String> {
    let expected = "an element of a list is named by its index from 0 in brackets after the \
                    key, e.g. terms[1] or l[0]";
    let (key, mut rest) = match part.find(['[', ']']) {
        Some(i) => (part[..i].trim_end(), &part[i..]),
        None => (part, ""),
    };
    if key.is_empty() {
        return Err(format!(
            "`{part}`: a key is missing before the brackets; {expected}"
        ));
    }
    let mut indexes = Vec::new();
    while !rest.is_empty() {
        let inner = rest
            .strip_prefix('[')
            .and_then(|r| r.split_once(']'))
            .map(|(inner, after)| {
                rest = after.trim_start();
                inner.trim()
            });
        match inner.and_then(|i| {
            (!i.is_empty() && i.bytes().all(|b| b.is_ascii_digit()))
                .then(|| i.parse::<usize>().ok())
                .flatten()
        }) {
            Some(i) => indexes.push(i),
            None => return Err(format!("`{part}`: {expected}")),
        }
    }
    Ok(Segment { key, indexes })
}

/// A document that `--set` walks: a TOML or a JSON value.
pub(super) trait Node: Sized {
    /// An empty table.
    fn new_table() -> Self;
    /// Whether it is a table.
    fn is_table(&self) -> bool;
    /// The value at `key` of a table, if there is one.
    fn get_mut(&mut self, key: &str) -> Option<&mut Self>;
    /// The value at `key` of a table, made an empty table if absent.
    fn entry(&mut self, key: &str) -> &mut Self;
    /// Sets `key` of a table.
    fn insert(&mut self, key: &str, value: Self);
    /// Its items, if it is a list.
    fn as_list_mut(&mut self) -> Option<&mut Vec<Self>>;
    /// What it holds, in words: "a number", "a list", ...
    fn kind(&self) -> &'static str;
}

impl Node for toml::Value {
    fn new_table() -> Self {
        toml::Value::Table(toml::Table::new())
    }
    fn is_table(&self) -> bool {
        self.is_table()
    }
    fn get_mut(&mut self, key: &str) -> Option<&mut Self> {
        self.as_table_mut()?.get_mut(key)
    }
    fn entry(&mut self, key: &str) -> &mut Self {
        match self {
            toml::Value::Table(t) => t.entry(key).or_insert_with(Self::new_table),
            // callers check `is_table` first
            other => other,
        }
    }
    fn insert(&mut self, key: &str, value: Self) {
        if let toml::Value::Table(t) = self {
            t.insert(key.to_owned(), value);
        }
    }
    fn as_list_mut(&mut self) -> Option<&mut Vec<Self>> {
        self.as_array_mut()
    }
    fn kind(&self) -> &'static str {
        match self {
            toml::Value::Integer(_) | toml::Value::Float(_) => "a number",
            toml::Value::String(_) => "a text",
            toml::Value::Boolean(_) => "true or false",
            toml::Value::Datetime(_) => "a date",
            toml::Value::Array(_) => "a list",
            toml::Value::Table(_) => "a table",
        }
    }
}

impl Node for serde_json::Value {
    fn new_table() -> Self {
        serde_json::Value::Object(Default::default())
    }
    fn is_table(&self) -> bool {
        self.is_object()
    }
    fn get_mut(&mut self, key: &str) -> Option<&mut Self> {
        self.as_object_mut()?.get_mut(key)
    }
    fn entry(&mut self, key: &str) -> &mut Self {
        match self {
            serde_json::Value::Object(m) => m.entry(key).or_insert_with(Self::new_table),
            other => other,
        }
    }
    fn insert(&mut self, key: &str, value: Self) {
        if let serde_json::Value::Object(m) = self {
            m.insert(key.to_owned(), value);
        }
    }
    fn as_list_mut(&mut self) -> Option<&mut Vec<Self>> {
        self.as_array_mut()
    }
    fn kind(&self) -> &'static str {
        match self {
            serde_json::Value::Null => "nothing (null)",
            serde_json::Value::Bool(_) => "true or false",
            serde_json::Value::Number(_) => "a number",
            serde_json::Value::String(_) => "a text",
            serde_json::Value::Array(_) => "a list",
            serde_json::Value::Object(_) => "a table",
        }
    }
}

/// "2 elements, [0] to [1]" / "1 element, [0]" / "no elements".
fn elements(len: usize) -> String {
    match len {
        0 => "no elements".to_owned(),
        1 => "1 element, [0]".to_owned(),
        n => format!("{n} elements, [0] to [{}]", n - 1),
    }
}

/// Sets the value at `path` (parts as [`segment`] reads them) in `root`: tables on the way are
/// created where absent; a list element must exist. Errors name the key path up to the fault,
/// the list's length, and what would be right.
pub(super) fn set<N: Node>(root: &mut N, path: &[String], value: N) -> Result<(), ScenarioError> {
    let full = path.join(".");
    let segments = path
        .iter()
        .map(|p| segment(p))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|m| ScenarioError::at_path(full.clone(), format!("--set: {m}")))?;
    let Some(last) = segments.len().checked_sub(1) else {
        return Err(ScenarioError::at_path(full, "--set: the key path is empty"));
    };
    let mut value = Some(value);
    let mut here = root;
    let mut shown = String::new();
    for (i, seg) in segments.iter().enumerate() {
        if !here.is_table() {
            return Err(ScenarioError::at_path(
                shown,
                format!(
                    "--set {full}: this holds {}, not a table, so it has no key `{}`",
                    here.kind(),
                    seg.key
                ),
            ));
        }
        shown = if shown.is_empty() {
            seg.key.to_owned()
        } else {
            format!("{shown}.{}", seg.key)
        };
        if seg.indexes.is_empty() {
            if i == last {
                if let Some(v) = value.take() {
                    here.insert(seg.key, v);
                }
                return Ok(());
            }
            here = here.entry(seg.key);
            continue;
        }
        let Some(mut node) = here.get_mut(seg.key) else {
            return Err(ScenarioError::at_path(
                shown.clone(),
                format!(
                    "--set {full}: the scenario gives no list here, so it has no element [{}]; \
                     set the whole list (--set {shown}=[...]) or give it in the file",
                    seg.indexes[0]
                ),
            ));
        };
        for (j, &ix) in seg.indexes.iter().enumerate() {
            let kind = node.kind();
            let Some(list) = node.as_list_mut() else {
                return Err(ScenarioError::at_path(
                    shown,
                    format!(
                        "--set {full}: this holds {kind}, not a list, so it has no element [{ix}]"
                    ),
                ));
            };
            if ix >= list.len() {
                return Err(ScenarioError::at_path(
                    shown,
                    format!(
                        "--set {full}: the list has {}, so it has no element [{ix}]; set the \
                         whole list to lengthen it",
                        elements(list.len())
                    ),
                ));
            }
            shown = format!("{shown}[{ix}]");
            if i == last && j == seg.indexes.len() - 1 {
                if let Some(v) = value.take() {
                    list[ix] = v;
                }
                return Ok(());
            }
            node = &mut list[ix];
        }
        here = node;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_read_keys_and_indexes() {
        assert_eq!(
            segment("k1"),
            Ok(Segment {
                key: "k1",
                indexes: vec![]
            })
        );
        assert_eq!(
            segment("terms[1]"),
            Ok(Segment {
                key: "terms",
                indexes: vec![1]
            })
        );
        assert_eq!(
            segment("l[0][12]"),
            Ok(Segment {
                key: "l",
                indexes: vec![0, 12]
            })
        );
        assert_eq!(
            segment("l [ 2 ]"),
            Ok(Segment {
                key: "l",
                indexes: vec![2]
            })
        );
        for bad in [
            "terms[x]",
            "terms[]",
            "terms[1",
            "terms]",
            "[1]",
            "terms[-1]",
            "terms[1]x",
            "t[1.5]",
        ] {
            let err = segment(bad).expect_err(bad);
            assert!(
                err.contains(bad) && err.contains("index from 0"),
                "{bad}: {err}"
            );
        }
    }

    #[test]
    fn elements_of_lists_are_set_in_toml_and_json() {
        let text = "[d]\nterms = [{ std = 1.0 }, { std = 2.0 }]\nl = [1.0, 2.0, 3.0]\n";
        let mut toml_doc = toml::Value::Table(toml::from_str(text).expect("TOML"));
        let mut json_doc = serde_json::to_value(&toml_doc).expect("JSON");
        let path = |s: &str| s.split('.').map(str::to_owned).collect::<Vec<_>>();
        set(
            &mut toml_doc,
            &path("d.terms[1].std"),
            toml::Value::Float(0.5),
        )
        .expect("set");
        set(&mut toml_doc, &path("d.l[0]"), toml::Value::Float(50.0)).expect("set");
        set(
            &mut json_doc,
            &path("d.terms[1].std"),
            serde_json::json!(0.5),
        )
        .expect("set");
        set(&mut json_doc, &path("d.l[0]"), serde_json::json!(50.0)).expect("set");
        let expected = serde_json::json!({
            "d": { "terms": [{ "std": 1.0 }, { "std": 0.5 }], "l": [50.0, 2.0, 3.0] }
        });
        assert_eq!(serde_json::to_value(&toml_doc).expect("JSON"), expected);
        assert_eq!(json_doc, expected);

        let err = |doc: &mut toml::Value, p: &str| {
            set(doc, &path(p), toml::Value::Float(1.0)).expect_err(p)
        };
        let e = err(&mut toml_doc, "d.terms[2].std");
        assert_eq!(e.path.as_deref(), Some("d.terms"));
        assert!(
            e.message.contains("2 elements, [0] to [1]") && e.message.contains("[2]"),
            "{}",
            e.message
        );
        let e = err(&mut toml_doc, "d.l[0].x");
        assert_eq!(e.path.as_deref(), Some("d.l[0]"));
        assert!(
            e.message.contains("holds a number, not a table"),
            "{}",
            e.message
        );
        let e = err(&mut toml_doc, "d.terms[0].std[1]");
        assert_eq!(e.path.as_deref(), Some("d.terms[0].std"));
        assert!(e.message.contains("not a list"), "{}", e.message);
        let e = err(&mut toml_doc, "d.gone[0]");
        assert_eq!(e.path.as_deref(), Some("d.gone"));
        assert!(e.message.contains("no list here"), "{}", e.message);
        let e = err(&mut toml_doc, "d.l[x]");
        assert!(e.message.contains("index from 0"), "{}", e.message);
    }
}
