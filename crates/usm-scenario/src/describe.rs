//! What `usm-cli describe` prints and `usm-cli check` annotates, read from the scenario's JSON
//! Schema ([`crate::schema`]): each key's type, unit, default and meaning.

use serde_json::{Map, Value};

use crate::schema::scenario_schema;

/// The schema node at a key path, with its definitions resolved: the node, and the path's
/// name for it.
struct Node<'a> {
    root: &'a Value,
    schema: &'a Value,
    /// The schema as the parent gives it, before [`resolve`]: where a field's own default and
    /// description are.
    raw: &'a Value,
}

impl<'a> Node<'a> {
    fn new(root: &'a Value, schema: &'a Value) -> Self {
        Self {
            root,
            schema: resolve(root, schema),
            raw: schema,
        }
    }

    /// A list's entry, for a list of tables; any other node is itself.
    fn element(&self) -> Node<'a> {
        match self.schema.get("items") {
            Some(items) => Node {
                raw: self.raw,
                ..Node::new(self.root, items)
            },
            None => self.same(),
        }
    }

    fn same(&self) -> Node<'a> {
        Node {
            root: self.root,
            schema: self.schema,
            raw: self.raw,
        }
    }

    /// The node's description: the field's own, else its type's.
    fn description(&self) -> &'a str {
        match description(self.raw) {
            "" => description(self.schema),
            d => d,
        }
    }

    fn properties(&self) -> Option<&'a Map<String, Value>> {
        self.element()
            .schema
            .get("properties")
            .and_then(Value::as_object)
    }

    fn required(&self) -> Vec<&'a str> {
        self.element()
            .schema
            .get("required")
            .and_then(Value::as_array)
            .map(|r| r.iter().filter_map(Value::as_str).collect())
            .unwrap_or_default()
    }

    /// The keys required unless another is given, from an `anyOf` of `required` lists
    /// (`[{"required": ["preset"]}, {"required": ["kp", ...]}]`): each such key and the key
    /// that stands in for it (`preset`).
    fn required_unless(&self) -> Vec<(&'a str, &'a str)> {
        let Some(any) = self.element().schema.get("anyOf").and_then(Value::as_array) else {
            return Vec::new();
        };
        let lists: Vec<Vec<&'a str>> = any
            .iter()
            .filter_map(|s| s.get("required")?.as_array())
            .map(|r| r.iter().filter_map(Value::as_str).collect())
            .collect();
        let Some(instead) = lists.iter().find(|l| l.len() == 1).map(|l| l[0]) else {
            return Vec::new();
        };
        lists
            .iter()
            .filter(|l| l.as_slice() != [instead])
            .flatten()
            .map(|k| (*k, instead))
            .collect()
    }

    /// Whether `key` is required here: `Some("")` always, `Some(other)` unless `other` is
    /// given, `None` if not required.
    fn requirement(&self, key: &str) -> Option<&'a str> {
        if self.required().contains(&key) {
            return Some("");
        }
        self.required_unless()
            .into_iter()
            .find(|(k, _)| *k == key)
            .map(|(_, instead)| instead)
    }

    /// A tagged section's variants: the tag's key and each (name, variant).
    fn variants(&self) -> Option<(&'a str, Vec<(&'a str, &'a Value)>)> {
        let one_of = self.element().schema.get("oneOf")?.as_array()?;
        let mut tag = None;
        let mut out = Vec::new();
        for variant in one_of {
            let (key, name) = variant
                .get("properties")?
                .as_object()?
                .iter()
                .find_map(|(k, v)| v.get("const")?.as_str().map(|c| (k.as_str(), c)))?;
            tag = Some(key);
            out.push((name, variant));
        }
        Some((tag?, out))
    }

    /// The child at `key`: a field, or a variant of a tagged section.
    fn child(&self, key: &str) -> Option<Node<'a>> {
        if let Some(field) = self.properties().and_then(|p| p.get(key)) {
            return Some(Node::new(self.root, field));
        }
        if let Some((_, variants)) = self.variants() {
            return variants
                .into_iter()
                .find(|(name, _)| *name == key)
                .map(|(_, v)| Node::new(self.root, v));
        }
        // a name with settings (`velocity = { estimated = { ... } }`): the key of one of them
        self.schema
            .get("oneOf")?
            .as_array()?
            .iter()
            .find_map(|v| Some((v, v.get("properties")?.get(key)?)))
            .map(|(variant, field)| Node {
                raw: variant,
                ..Node::new(self.root, field)
            })
    }

    /// A key of a tagged section's variants (`alpha0` of `plant.friction`, as `--set` takes
    /// it): its requirement and node in the first variant that has it, and the tag and the
    /// variants that have it.
    #[allow(clippy::type_complexity)]
    fn variant_key(
        &self,
        key: &str,
    ) -> Option<(Option<&'a str>, Node<'a>, Option<(&'a str, Vec<&'a str>)>)> {
        let (tag, variants) = self.variants()?;
        let with: Vec<(&'a str, Node<'a>)> = variants
            .into_iter()
            .map(|(name, v)| (name, Node::new(self.root, v)))
            .filter(|(_, v)| v.properties().is_some_and(|p| p.contains_key(key)))
            .collect();
        let (_, first) = with.first()?;
        let requirement = first.requirement(key);
        let child = first.child(key)?;
        let names = with.iter().map(|(n, _)| *n).collect();
        Some((requirement, child, Some((tag, names))))
    }

    /// The child at `key` of a value `here` of this node: for a tagged section, the field of
    /// the variant that `here`'s tag names.
    fn field(&self, here: Option<&Value>, key: &str) -> Option<Node<'a>> {
        if let Some((tag, variants)) = self.variants() {
            let name = here?.get(tag)?.as_str()?;
            let (_, variant) = variants.into_iter().find(|(n, _)| *n == name)?;
            return Node::new(self.root, variant).child(key);
        }
        self.child(key)
    }

    /// The node a tagged section's value `here` is: its variant; any other node is itself.
    fn settled(&self, here: Option<&Value>) -> Node<'a> {
        if let Some((tag, variants)) = self.variants()
            && let Some(name) = here.and_then(|h| h.get(tag)).and_then(Value::as_str)
            && let Some((_, variant)) = variants.into_iter().find(|(n, _)| *n == name)
        {
            return Node::new(self.root, variant);
        }
        self.same()
    }

    /// The names a path may continue with here.
    fn children(&self) -> Vec<String> {
        if let Some((_, variants)) = self.variants() {
            return variants.iter().map(|(n, _)| (*n).to_owned()).collect();
        }
        if let Some(properties) = self.properties() {
            return properties.keys().cloned().collect();
        }
        self.schema
            .get("oneOf")
            .and_then(Value::as_array)
            .map(|variants| {
                variants
                    .iter()
                    .filter_map(|v| v.get("properties")?.as_object())
                    .flat_map(|p| p.keys().cloned())
                    .collect()
            })
            .unwrap_or_default()
    }
}

/// Follows `$ref`, a lone `allOf` (schemars' way of giving a reference a description) and an
/// optional value's `anyOf [T, null]` to the schema that says what the value is.
fn resolve<'a>(root: &'a Value, mut schema: &'a Value) -> &'a Value {
    for _ in 0..16 {
        if let Some(r) = schema.get("$ref").and_then(Value::as_str) {
            let pointer = r.trim_start_matches('#');
            match root.pointer(pointer) {
                Some(target) => schema = target,
                None => return schema,
            }
        } else if let Some([only]) = schema
            .get("allOf")
            .and_then(Value::as_array)
            .map(Vec::as_slice)
        {
            schema = only;
        } else if let Some(any) = schema.get("anyOf").and_then(Value::as_array)
            && any.len() == 2
            && any.iter().any(is_null)
            && let Some(non_null) = any.iter().find(|s| !is_null(s))
        {
            schema = non_null;
        } else {
            return schema;
        }
    }
    schema
}

/// Whether a schema node is the `null` type alone (the other half of an optional value).
fn is_null(schema: &Value) -> bool {
    schema.get("type").and_then(Value::as_str) == Some("null")
}

/// The description of a schema node, as written (several lines).
fn description(schema: &Value) -> &str {
    schema
        .get("description")
        .and_then(Value::as_str)
        .unwrap_or("")
}

/// The first sentence of a description, on one line, without rustdoc's link brackets.
pub fn meaning(description: &str) -> String {
    let paragraph = description.split("\n\n").next().unwrap_or("");
    let line = paragraph.split_whitespace().collect::<Vec<_>>().join(" ");
    let line = line.replace("[`", "`").replace("`]", "`");
    let mut end = line.len();
    let bytes = line.as_bytes();
    let mut depth = 0_i32;
    for (i, &b) in bytes.iter().enumerate() {
        match b {
            b'(' => depth += 1,
            b')' => depth -= 1,
            b'.' if depth <= 0
                && bytes.get(i + 1).is_none_or(|n| *n == b' ')
                && !["eq", "e.g", "i.e", "cf"]
                    .iter()
                    .any(|a| line[..i].to_ascii_lowercase().ends_with(a)) =>
            {
                end = i;
                break;
            }
            _ => {}
        }
    }
    line[..end].trim().to_owned()
}

/// The words a unit is made of, as the settings' doc comments write units.
const UNIT_WORDS: &[&str] = &[
    "s",
    "mm",
    "um",
    "V",
    "mV",
    "Hz",
    "rad",
    "bytes",
    "dimensionless",
    "samples",
    "controller",
    "per",
];

/// The unit a description gives: its first parenthesized group made only of unit words,
/// powers and quotients (`(mm/s^2)`, `(V s/mm)`, `(1/s)`); none if it gives none.
pub fn unit(description: &str) -> Option<String> {
    let text = description.split_whitespace().collect::<Vec<_>>().join(" ");
    let mut rest = text.as_str();
    while let Some(open) = rest.find('(') {
        let after = &rest[open + 1..];
        // the group, with nested parentheses (`mm/(V s^2)`)
        let mut depth = 1;
        let mut close = None;
        for (i, c) in after.char_indices() {
            match c {
                '(' => depth += 1,
                ')' => {
                    depth -= 1;
                    if depth == 0 {
                        close = Some(i);
                        break;
                    }
                }
                _ => {}
            }
        }
        let Some(close) = close else { break };
        // `(1/s^2: W in mm/s^2 per ...)`: the unit, then how to read it
        let group = after[..close].split(':').next().unwrap_or("");
        let words: Vec<&str> = group
            .split(|c: char| " /()*^".contains(c) || c.is_ascii_digit())
            .filter(|w| !w.is_empty())
            .collect();
        let only_units = !words.is_empty() && words.iter().all(|w| UNIT_WORDS.contains(w));
        if only_units {
            return Some(group.to_owned());
        }
        rest = &after[close + 1..];
    }
    None
}

/// A value's type in words: `number`, `whole number >= 0`, `"a" | "b"`, `table`, ...
fn type_words(root: &Value, schema: &Value) -> String {
    let optional = schema
        .get("anyOf")
        .and_then(Value::as_array)
        .is_some_and(|a| {
            a.iter()
                .any(|s| s.get("type").and_then(Value::as_str) == Some("null"))
        });
    let schema = resolve(root, schema);
    if let Some(c) = schema.get("const") {
        return c.to_string();
    }
    // one of several forms (`"a, b"` or `["a", "b"]`): each in words; an `anyOf` of
    // `required` lists (a preset or the keys) is one table, not forms
    if let Some(forms) = schema.get("anyOf").and_then(Value::as_array)
        && forms
            .iter()
            .all(|f| !is_null(f) && (f.get("type").is_some() || f.get("$ref").is_some()))
    {
        let words: Vec<String> = forms.iter().map(|f| type_words(root, f)).collect();
        let mut words = words.join(" | ");
        if optional {
            words.push_str(", optional");
        }
        return words;
    }
    if let Some(names) = schema.get("enum").and_then(Value::as_array) {
        let names: Vec<String> = names.iter().map(Value::to_string).collect();
        return names.join(" | ");
    }
    if let Some((tag, variants)) = Node::new(root, schema).variants() {
        let names: Vec<String> = variants.iter().map(|(n, _)| format!("\"{n}\"")).collect();
        return format!("table by {tag} = {}", names.join(" | "));
    }
    let mut words = if let Some(variants) = schema.get("oneOf").and_then(Value::as_array) {
        let names: Vec<String> = variants
            .iter()
            .map(|v| {
                if let Some(c) = v.get("const") {
                    c.to_string()
                } else if let Some((key, _)) = v
                    .get("properties")
                    .and_then(Value::as_object)
                    .and_then(|p| p.iter().next())
                    .filter(|_| v.get("required").is_some())
                {
                    match v
                        .get("properties")
                        .and_then(|p| p.get(key))
                        .and_then(|k| k.get("const"))
                    {
                        Some(c) => format!("{{ {key} = {c}, ... }}"),
                        None => format!("{{ {key} = {{ ... }} }}"),
                    }
                } else {
                    "table".to_owned()
                }
            })
            .collect();
        names.join(" | ")
    } else {
        let ty = match schema.get("type") {
            Some(Value::Array(types)) => types
                .iter()
                .filter_map(Value::as_str)
                .find(|t| *t != "null")
                .unwrap_or("value")
                .to_owned(),
            Some(Value::String(t)) => t.clone(),
            _ => "value".to_owned(),
        };
        match ty.as_str() {
            "number" => "number".to_owned(),
            "integer" => format!(
                "whole number >= {}",
                schema.get("minimum").and_then(Value::as_u64).unwrap_or(0)
            ),
            "string" => "text".to_owned(),
            "boolean" => "true | false".to_owned(),
            "object" => "table".to_owned(),
            "array" => {
                let items = schema
                    .get("items")
                    .map(|i| type_words(root, i))
                    .unwrap_or_else(|| "value".to_owned());
                let min = schema.get("minItems").and_then(Value::as_u64);
                let max = schema.get("maxItems").and_then(Value::as_u64);
                match (min, max) {
                    _ if items.contains(' ') => format!("list, each a {items}"),
                    (Some(a), Some(b)) => format!("list of {a} to {b} {items}s"),
                    _ => format!("list of {items}s"),
                }
            }
            other => other.to_owned(),
        }
    };
    if optional {
        words.push_str(", optional");
    }
    words
}

/// A field's default in words: its value, `unset` (an optional value whose default is none),
/// `required`, `required unless preset` (`required` names the key that stands in for it), or
/// `-` (a section that may be left out).
fn default_words(schema: &Value, required: Option<&str>) -> String {
    match schema.get("default") {
        Some(Value::Null) => "unset".to_owned(),
        Some(Value::Object(_)) => "(see its fields)".to_owned(),
        Some(Value::Array(a)) if a.is_empty() => "[] (none)".to_owned(),
        // a per-node vector: the same value for each node, however many there are
        Some(Value::Array(a)) if a.iter().all(|x| Some(x) == a.first()) && a.len() > 1 => {
            format!("{} for each node", a[0])
        }
        Some(v) => v.to_string(),
        None if required == Some("") => "required".to_owned(),
        None if required.is_some() => {
            format!("required unless {}", required.unwrap_or_default())
        }
        // an optional setting whose default depends on others (`h_min`: `Ts / 1000`): what
        // its description says it takes
        None => match unset_words(description(schema)).strip_prefix("unset: default ") {
            Some(default) => default.to_owned(),
            // "Default none (...)": a setting that may be left unset
            None if description(schema)
                .to_ascii_lowercase()
                .contains("default none") =>
            {
                "unset".to_owned()
            }
            None => "-".to_owned(),
        },
    }
}

/// The schema's `minimum` of the setting at the key path `path` (`sim.substeps`), if it gives
/// one: for a message to say the least value the setting takes, not its type's.
pub fn minimum(path: &str) -> Option<f64> {
    let schema = scenario_schema();
    let mut node = Node::new(&schema, &schema);
    for key in path.split('.') {
        node = node.field(None, key)?;
    }
    node.schema.get("minimum")?.as_f64()
}

/// The reference of the section, variant or key at `path` (`plant.friction.karnopp`); empty:
/// the top-level sections. An unknown path is an error that lists what exists at that level.
pub fn describe(path: &str) -> Result<String, String> {
    let schema = scenario_schema();
    let root = Node::new(&schema, &schema);
    let mut node = Node::new(&schema, &schema);
    let mut walked: Vec<&str> = Vec::new();
    let parts = if path.trim().is_empty() {
        Vec::new()
    } else {
        crate::parse::key_path(path).map_err(|e| format!("describe: {e}"))?
    };
    // whether the node is required by the table it is in (see `Node::requirement`)
    let mut requirement = None;
    // for a key of some variants of a tagged section only: the tag and those variants
    let mut only_in = None;
    // for an element of a list: the list's path and meaning
    let mut element_of = None;
    // the path whose variants are `NAME` in `describe PATH.NAME` (a tag's own key is its section)
    let mut section = String::new();
    for part in &parts {
        let segment = crate::parse::keypath::segment(part).map_err(|e| format!("describe: {e}"))?;
        let key = segment.key;
        if node.variants().is_some_and(|(tag, _)| tag == key) && segment.indexes.is_empty() {
            walked.push(part);
            continue;
        }
        let found = match node.child(key) {
            Some(child) => Some((node.requirement(key), child, None)),
            None => node.variant_key(key),
        };
        let Some((required, child, variants)) = found else {
            let here = if walked.is_empty() {
                "the top level".to_owned()
            } else {
                format!("`{}`", walked.join("."))
            };
            let children = node.children();
            let expected = if children.is_empty() {
                format!("{here} is a value and has nothing under it")
            } else {
                format!("expected one of: {}", children.join(", "))
            };
            return Err(format!(
                "describe: `{path}`: no key or variant `{key}` in {here}; {expected}"
            ));
        };
        (requirement, node, only_in, element_of) = (required, child, variants, None);
        let list = walked
            .iter()
            .copied()
            .chain([key])
            .collect::<Vec<_>>()
            .join(".");
        walked.push(part);
        for _ in &segment.indexes {
            let Some(items) = node.schema.get("items") else {
                return Err(format!(
                    "describe: `{path}`: `{list}` is not a list, so it has no element `{part}`"
                ));
            };
            element_of = Some((list.clone(), node.description()));
            (requirement, node, only_in) = (None, Node::new(&schema, items), None);
        }
        section = walked.join(".");
    }
    let _ = root;
    let title = if path.is_empty() {
        "scenario file".to_owned()
    } else {
        path.to_owned()
    };
    // an element has its list's meaning and unit
    let about = element_of.as_ref().map_or(node.description(), |(_, d)| *d);
    let mut out = match &element_of {
        Some((list, _)) => format!(
            "{title}: an element of the list `{list}`: {}\n",
            meaning(about)
        ),
        None => format!("{title}: {}\n", meaning(about)),
    };
    if let Some((tag, names)) = only_in {
        out.push_str(&format!("(a key of `{tag}` = {})\n", names.join(", ")));
    }
    if let Some((tag, variants)) = node.variants() {
        let list = if node.schema.get("items").is_some() {
            "a list ([[...]] in TOML); each entry "
        } else {
            ""
        };
        out.push_str(&format!(
            "\n{list}chosen by `{tag}` = one of (then `usm-cli describe {section}.NAME`):\n"
        ));
        let width = variants.iter().map(|(n, _)| n.len()).max().unwrap_or(0);
        for (name, variant) in variants {
            out.push_str(&format!(
                "  {name:width$}  {}\n",
                meaning(description(variant))
            ));
        }
        return Ok(out);
    }
    let Some(properties) = node.properties() else {
        // a single value
        out.push_str(&format!(
            "\ntype: {}\nunit: {}\ndefault: {}\n",
            type_words(&schema, node.raw),
            unit(about).unwrap_or_else(|| "-".to_owned()),
            default_words(node.raw, requirement)
        ));
        return Ok(out);
    };
    if node.schema.get("items").is_some() {
        out.push_str("\na list ([[...]] in TOML); each entry:\n");
    }
    let rows: Vec<[String; 5]> = properties
        .iter()
        .map(|(key, field)| {
            let d = description(field);
            [
                key.clone(),
                type_words(&schema, field),
                unit(d).unwrap_or_else(|| "-".to_owned()),
                default_words(field, node.requirement(key)),
                meaning(d),
            ]
        })
        .collect();
    let header = ["key", "type", "unit", "default", "meaning"].map(str::to_owned);
    let widths: Vec<usize> = (0..4)
        .map(|i| {
            rows.iter()
                .chain([&header])
                .map(|r| r[i].chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    out.push('\n');
    for row in [&header].into_iter().chain(rows.iter()) {
        let mut line = String::from("  ");
        for (i, width) in widths.iter().enumerate() {
            line.push_str(&format!("{:width$}  ", row[i], width = width));
        }
        line.push_str(&row[4]);
        out.push_str(line.trim_end());
        out.push('\n');
    }
    if path.is_empty() {
        out.push_str(
            "\nEach section: `usm-cli describe SECTION` (e.g. `usm-cli describe reference`).\n",
        );
    }
    Ok(out)
}

/// The text of `after_open` (what follows a `(`) up to its matching `)`, parentheses inside it
/// counted: `eq. (20) alone) ...` gives `eq. (20) alone`.
fn parenthesised(after_open: &str) -> Option<&str> {
    let mut depth = 0usize;
    for (i, c) in after_open.char_indices() {
        match c {
            '(' => depth += 1,
            ')' if depth == 0 => return Some(&after_open[..i]),
            ')' => depth -= 1,
            _ => {}
        }
    }
    None
}

/// `line` (`key = value`) with a floating-point value of more than 24 characters written in
/// Rust's shortest form with an exponent (`1e-300` for the 300-digit decimal the TOML writer
/// gives): the same number, readable.
fn short_float(line: &str) -> std::borrow::Cow<'_, str> {
    if let Some((key, value)) = line.split_once(" = ")
        && value.len() > 24
        && value
            .bytes()
            .all(|b| b.is_ascii_digit() || b == b'.' || b == b'-')
        && let Ok(x) = value.parse::<f64>()
        && x.is_finite()
    {
        return std::borrow::Cow::Owned(format!("{key} = {x:?}"));
    }
    std::borrow::Cow::Borrowed(line)
}

/// What an unset optional setting means, from its description's "default none ..." or
/// "absent = ..." clause: `unset: no derivative filter`; `unset` when it says no more.
pub fn unset_words(description: &str) -> String {
    let text = description.split_whitespace().collect::<Vec<_>>().join(" ");
    let lower = text.to_ascii_lowercase();
    for marker in ["default none", "absent ="] {
        if let Some(i) = lower.find(marker) {
            let rest = text[i + marker.len()..]
                .trim_start_matches([':', ' ', ','])
                .to_owned();
            let rest = rest
                .strip_prefix('(')
                .and_then(parenthesised)
                .map(str::to_owned)
                .unwrap_or_else(|| meaning(&rest));
            let rest = rest
                .trim()
                .trim_end_matches('.')
                .replace("[`", "`")
                .replace("`]", "`");
            if rest.is_empty() {
                return "unset: none".to_owned();
            }
            return format!("unset: {rest}");
        }
    }
    // "default 1e-10", "default `Ts / 1000`": the value it then takes
    if let Some(i) = lower.find("default ").or_else(|| lower.find("default:")) {
        // "default: 1 % of the move's length" reads as "default 1 % of ..."
        let value = text[i + "default".len()..].trim_start_matches([':', ' ']);
        let rest = format!("default {value}");
        let rest = rest.as_str();
        // the clause ends at a `.` or `;` before a space or the end: a decimal point
        // (`1e-3.5`) or a dotted key (`controller.kind`) does not end it
        let end = rest.char_indices().find_map(|(e, c)| {
            let at_end = rest[e + 1..].chars().next().is_none_or(char::is_whitespace);
            (matches!(c, '.' | ';') && at_end).then_some(e)
        });
        let clause = &rest[..end.unwrap_or(rest.len())];
        return format!("unset: {}", clause.trim());
    }
    "unset".to_owned()
}

/// A resolved scenario's TOML (as `check` prints it) with the schema's words as comments: each
/// setting's unit at the end of its line (`ts = 0.0001  # s`), and after each table every
/// setting it leaves unset (`# derivative_cutoff_hz = (unset: ...)`). `value` is the same
/// scenario as JSON, which says which variant each tagged section is.
pub fn annotate_toml(text: &str, value: &Value) -> String {
    let schema = scenario_schema();
    let root = Node::new(&schema, &schema);
    let mut out = String::new();
    // the table the lines belong to: its schema node and its value
    let mut table: Option<(Node<'_>, Option<&Value>)> =
        Some((root.settled(Some(value)), Some(value)));
    let mut pending_blank = 0;
    let mut counts: std::collections::HashMap<String, usize> = Default::default();
    let flush_unset = |out: &mut String, table: &Option<(Node<'_>, Option<&Value>)>| {
        let Some((node, here)) = table else { return };
        let Some(properties) = node.properties() else {
            return;
        };
        for (key, field) in properties {
            let present = here.and_then(|h| h.get(key)).is_some_and(|v| !v.is_null());
            // a preset is resolved while the file is read: the scenario printed holds its
            // values, never the key
            if !present && key != crate::preset::PRESET_KEY {
                out.push_str(&format!(
                    "# {key} = ({})\n",
                    unset_words(description(field))
                ));
            }
        }
    };
    let mut in_multiline_string = false;
    for line in text.lines() {
        let trimmed = line.trim();
        // inside a multi-line string every line is text: pass it as it is
        let quotes = line.matches("\"\"\"").count() + line.matches("\'\'\'").count();
        if in_multiline_string || quotes % 2 == 1 {
            for _ in 0..pending_blank {
                out.push('\n');
            }
            pending_blank = 0;
            out.push_str(line);
            out.push('\n');
            if quotes % 2 == 1 {
                in_multiline_string = !in_multiline_string;
            }
            continue;
        }
        if trimmed.is_empty() {
            pending_blank += 1;
            continue;
        }
        if trimmed.starts_with('[') {
            flush_unset(&mut out, &table);
            let array = trimmed.starts_with("[[");
            let name = trimmed.trim_matches(['[', ']']).trim();
            let index = if array {
                let n = counts.entry(name.to_owned()).or_insert(0);
                *n += 1;
                Some(*n - 1)
            } else {
                None
            };
            table = locate(&root, value, name, index);
        }
        for _ in 0..pending_blank {
            out.push('\n');
        }
        pending_blank = 0;
        out.push_str(&short_float(line));
        if !trimmed.starts_with('[')
            && let Some((key, _)) = trimmed.split_once('=')
            && let Some((node, here)) = &table
            && let Some(field) = node.field(*here, key.trim())
            && let Some(unit) = unit(description(field.schema))
        {
            out.push_str(&format!("  # {unit}"));
        }
        out.push('\n');
    }
    flush_unset(&mut out, &table);
    out
}

/// The schema node and value of the table `name` (`controller.ismc-nn.model`; `index`: the
/// entry of an array of tables).
fn locate<'a>(
    root: &Node<'a>,
    value: &'a Value,
    name: &str,
    index: Option<usize>,
) -> Option<(Node<'a>, Option<&'a Value>)> {
    let mut node = root.same();
    let mut here = Some(value);
    let keys: Vec<&str> = name
        .split('.')
        .map(|k| k.trim().trim_matches('"'))
        .collect();
    for (i, key) in keys.iter().enumerate() {
        let child = node.field(here, key)?;
        here = here.and_then(|h| h.get(key));
        node = child;
        if i + 1 == keys.len()
            && let Some(index) = index
        {
            let items = node.schema.get("items")?;
            node = Node::new(node.root, items);
            here = here.and_then(|h| h.get(index));
        }
    }
    Some((node.settled(here), here))
}
