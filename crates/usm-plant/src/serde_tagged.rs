//! Reading the tagged sections of a scenario (`[plant.friction]` by `model`, `[disturbance]` and
//! `[reference]` by `kind`) so that an error still names the key it is about.
//!
//! serde's derived internally tagged enums buffer a section before they know its variant and
//! then read the buffer with no record of where they are: an error inside says only the section
//! (`plant.friction: unknown field ...`), and a unit variant (`model = "none"`) ignores every
//! other key. These sections are read here in two steps instead: the section is buffered, its
//! tag read, and the rest deserialized into the variant's settings (each with
//! `deny_unknown_fields`) through a deserializer that records the key path; a unit variant
//! accepts no other key.
//!
//! An error inside a section reaches the caller's deserializer as a custom message that starts
//! with the key path relative to the section, in the form
//! ``at `terms[1].std`: invalid type: ...``; [`split_path`] takes it apart again, so that a
//! caller that knows the section's own path (for example with `serde_path_to_error`) can join
//! the two. Nested sections (a `sum` disturbance's terms) join their paths on the way out.

use std::fmt;

use serde::de::{
    self, DeserializeSeed, Deserializer, EnumAccess, IntoDeserializer, MapAccess, SeqAccess,
    Unexpected, VariantAccess, Visitor,
};

/// Splits a message of the form ``at `PATH`: MESSAGE`` into the key path (relative to the
/// section that produced it, e.g. `terms[1].std`) and the message. A message without that form
/// is returned whole, with no path.
pub fn split_path(message: &str) -> (Option<&str>, &str) {
    if let Some(rest) = message.strip_prefix("at `")
        && let Some((path, tail)) = rest.split_once("`: ")
        && !path.is_empty()
        && path
            .chars()
            .all(|c| c.is_alphanumeric() || "_-.[]".contains(c))
    {
        return (Some(path), tail);
    }
    (None, message)
}

/// One step of a key path: a key or an index into a list.
#[derive(Debug, Clone, PartialEq)]
enum Segment {
    Key(String),
    Index(usize),
}

/// An error while reading a buffered section: the key path inside the section, and the
/// message.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PathError {
    path: Vec<Segment>,
    message: String,
}

impl PathError {
    fn at(key: &str, message: impl Into<String>) -> Self {
        Self {
            path: vec![Segment::Key(key.to_owned())],
            message: message.into(),
        }
    }

    fn within(mut self, segment: Segment) -> Self {
        self.path.insert(0, segment);
        self
    }

    fn path_text(&self) -> String {
        let mut out = String::new();
        for segment in &self.path {
            match segment {
                Segment::Key(k) => {
                    if !out.is_empty() {
                        out.push('.');
                    }
                    out.push_str(k);
                }
                Segment::Index(i) => out.push_str(&format!("[{i}]")),
            }
        }
        out
    }

    /// The message for the caller's deserializer: ``at `PATH`: MESSAGE`` (see [`split_path`]).
    fn into_custom<E: de::Error>(self) -> E {
        if self.path.is_empty() {
            E::custom(self.message)
        } else {
            E::custom(format_args!("at `{}`: {}", self.path_text(), self.message))
        }
    }
}

impl fmt::Display for PathError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            f.write_str(&self.message)
        } else {
            write!(f, "at `{}`: {}", self.path_text(), self.message)
        }
    }
}

impl std::error::Error for PathError {}

impl de::Error for PathError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        // a nested section's error comes back as a message with its own path: keep the path
        let message = msg.to_string();
        match split_path(&message) {
            (Some(path), tail) => Self {
                path: parse_path(path),
                message: tail.to_owned(),
            },
            (None, _) => Self {
                path: Vec::new(),
                message,
            },
        }
    }
}

/// `terms[1].std` -> [Key(terms), Index(1), Key(std)].
fn parse_path(path: &str) -> Vec<Segment> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let mut pieces = part.split('[');
        if let Some(key) = pieces.next()
            && !key.is_empty()
        {
            out.push(Segment::Key(key.to_owned()));
        }
        for index in pieces {
            if let Ok(i) = index.trim_end_matches(']').parse() {
                out.push(Segment::Index(i));
            }
        }
    }
    out
}

/// A buffered value of a scenario file: what TOML and JSON can hold.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Content {
    Unit,
    Bool(bool),
    U64(u64),
    I64(i64),
    F64(f64),
    Str(String),
    Seq(Vec<Content>),
    Map(Vec<(String, Content)>),
}

impl Content {
    fn unexpected(&self) -> Unexpected<'_> {
        match self {
            Content::Unit => Unexpected::Unit,
            Content::Bool(b) => Unexpected::Bool(*b),
            Content::U64(u) => Unexpected::Unsigned(*u),
            Content::I64(i) => Unexpected::Signed(*i),
            Content::F64(x) => Unexpected::Float(*x),
            Content::Str(s) => Unexpected::Str(s),
            Content::Seq(_) => Unexpected::Seq,
            Content::Map(_) => Unexpected::Map,
        }
    }
}

impl<'de> de::Deserialize<'de> for Content {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_any(ContentVisitor)
    }
}

struct ContentVisitor;

impl<'de> Visitor<'de> for ContentVisitor {
    type Value = Content;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a value")
    }
    fn visit_unit<E>(self) -> Result<Content, E> {
        Ok(Content::Unit)
    }
    fn visit_none<E>(self) -> Result<Content, E> {
        Ok(Content::Unit)
    }
    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Content, D::Error> {
        Content::deserialize_from(d)
    }
    fn visit_bool<E>(self, v: bool) -> Result<Content, E> {
        Ok(Content::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Content, E> {
        Ok(Content::I64(v))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Content, E> {
        Ok(Content::U64(v))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Content, E> {
        Ok(Content::F64(v))
    }
    fn visit_str<E>(self, v: &str) -> Result<Content, E> {
        Ok(Content::Str(v.to_owned()))
    }
    fn visit_string<E>(self, v: String) -> Result<Content, E> {
        Ok(Content::Str(v))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Content, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element()? {
            items.push(item);
        }
        Ok(Content::Seq(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Content, A::Error> {
        let mut entries: Vec<(String, Content)> = Vec::new();
        while let Some(key) = map.next_key::<String>()? {
            let value = map.next_value()?;
            entries.push((key, value));
        }
        Ok(Content::Map(entries))
    }
}

impl Content {
    fn deserialize_from<'de, D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        de::Deserialize::deserialize(d)
    }
}

impl<'de> Deserializer<'de> for Content {
    type Error = PathError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, PathError> {
        match self {
            Content::Unit => visitor.visit_unit(),
            Content::Bool(b) => visitor.visit_bool(b),
            Content::U64(u) => visitor.visit_u64(u),
            Content::I64(i) => visitor.visit_i64(i),
            Content::F64(x) => visitor.visit_f64(x),
            Content::Str(s) => visitor.visit_string(s),
            Content::Seq(items) => visitor.visit_seq(SeqReader {
                items: items.into_iter(),
                index: 0,
            }),
            Content::Map(entries) => visitor.visit_map(MapReader {
                entries: entries.into_iter(),
                pending: None,
            }),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, PathError> {
        match self {
            Content::Unit => visitor.visit_none(),
            other => visitor.visit_some(other),
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, PathError> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, PathError> {
        match self {
            Content::Str(s) => visitor.visit_enum(s.into_deserializer()),
            Content::Map(mut entries) if entries.len() == 1 => {
                let (variant, value) = entries.remove(0);
                visitor.visit_enum(EnumReader { variant, value })
            }
            other => Err(de::Error::invalid_type(
                other.unexpected(),
                &"a name in quotes, or a table with one key",
            )),
        }
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit unit_struct seq tuple tuple_struct map struct identifier ignored_any
    }
}

impl IntoDeserializer<'_, PathError> for Content {
    type Deserializer = Self;
    fn into_deserializer(self) -> Self {
        self
    }
}

struct SeqReader {
    items: std::vec::IntoIter<Content>,
    index: usize,
}

impl<'de> SeqAccess<'de> for SeqReader {
    type Error = PathError;

    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, PathError> {
        let Some(item) = self.items.next() else {
            return Ok(None);
        };
        let index = self.index;
        self.index += 1;
        seed.deserialize(item)
            .map(Some)
            .map_err(|e| e.within(Segment::Index(index)))
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.items.len())
    }
}

struct MapReader {
    entries: std::vec::IntoIter<(String, Content)>,
    pending: Option<(String, Content)>,
}

impl<'de> MapAccess<'de> for MapReader {
    type Error = PathError;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, PathError> {
        let Some((key, value)) = self.entries.next() else {
            return Ok(None);
        };
        let read = seed
            .deserialize(Content::Str(key.clone()))
            .map_err(|e| e.within(Segment::Key(key.clone())))?;
        self.pending = Some((key, value));
        Ok(Some(read))
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, PathError> {
        let (key, value) = self
            .pending
            .take()
            .ok_or_else(|| <PathError as de::Error>::custom("a value without its key"))?;
        seed.deserialize(value)
            .map_err(|e| e.within(Segment::Key(key)))
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.entries.len())
    }
}

struct EnumReader {
    variant: String,
    value: Content,
}

impl<'de> EnumAccess<'de> for EnumReader {
    type Error = PathError;
    type Variant = VariantReader;

    fn variant_seed<V: DeserializeSeed<'de>>(
        self,
        seed: V,
    ) -> Result<(V::Value, VariantReader), PathError> {
        let key = self.variant.clone();
        let read = seed
            .deserialize(Content::Str(self.variant))
            .map_err(|e| e.within(Segment::Key(key.clone())))?;
        Ok((
            read,
            VariantReader {
                key,
                value: self.value,
            },
        ))
    }
}

struct VariantReader {
    key: String,
    value: Content,
}

impl<'de> VariantAccess<'de> for VariantReader {
    type Error = PathError;

    fn unit_variant(self) -> Result<(), PathError> {
        match self.value {
            Content::Unit => Ok(()),
            other => Err(PathError::at(
                &self.key,
                format!("invalid type: {}, expected nothing", other.unexpected()),
            )),
        }
    }

    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, seed: T) -> Result<T::Value, PathError> {
        let key = self.key;
        seed.deserialize(self.value)
            .map_err(|e| e.within(Segment::Key(key)))
    }

    fn tuple_variant<V: Visitor<'de>>(
        self,
        _len: usize,
        visitor: V,
    ) -> Result<V::Value, PathError> {
        let key = self.key;
        self.value
            .deserialize_seq(visitor)
            .map_err(|e| e.within(Segment::Key(key)))
    }

    fn struct_variant<V: Visitor<'de>>(
        self,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, PathError> {
        let key = self.key;
        self.value
            .deserialize_map(visitor)
            .map_err(|e| e.within(Segment::Key(key)))
    }
}

/// The settings of one variant of a tagged section, still to be read.
pub(crate) struct Body {
    tag: &'static str,
    name: String,
    entries: Vec<(String, Content)>,
}

impl Body {
    /// Reads the section's other keys into the variant's settings `T`.
    pub(crate) fn settings<'de, T: de::Deserialize<'de>>(self) -> Result<T, PathError> {
        T::deserialize(Content::Map(self.entries))
    }

    /// The error for a name that is not one of `variants`.
    pub(crate) fn unknown(self, variants: &'static [&'static str]) -> PathError {
        PathError::at(
            self.tag,
            <PathError as de::Error>::unknown_variant(&self.name, variants).message,
        )
    }

    /// Reads the section's other keys into `T`, as [`Body::settings`]; when one of `required` is
    /// missing, every missing one is named in one error (see [`missing_keys_message`]), `hint`
    /// saying what would be right. Other errors (an unknown key, a wrong type) come first, as
    /// `T`'s reader finds them.
    pub(crate) fn settings_requiring<'de, T: de::Deserialize<'de>>(
        self,
        required: &[&'static str],
        hint: &str,
    ) -> Result<T, PathError> {
        let missing: Vec<&str> = required
            .iter()
            .copied()
            .filter(|r| !self.entries.iter().any(|(e, _)| e == r))
            .collect();
        match self.settings() {
            Err(e) if e.path.is_empty() && e.message.starts_with("missing field `") => {
                Err(PathError {
                    path: Vec::new(),
                    message: missing_keys_message(&missing, hint).unwrap_or(e.message),
                })
            }
            other => other,
        }
    }

    /// A variant without settings: any other key is an error.
    pub(crate) fn none(self) -> Result<(), PathError> {
        match self.entries.first() {
            None => Ok(()),
            Some((key, _)) => Err(PathError::at(
                key,
                format!(
                    "unknown field `{key}`: {} = \"{}\" takes no other keys",
                    self.tag, self.name
                ),
            )),
        }
    }
}

/// Reads a section tagged by key `tag` whose value is one of `variants`, then its settings by
/// `read` (given the variant's name and the rest of the section). Every error names the key
/// inside the section (see the module's documentation).
pub(crate) fn deserialize_tagged<'de, D, T>(
    deserializer: D,
    tag: &'static str,
    variants: &'static [&'static str],
    read: impl FnOnce(&str, Body) -> Result<T, PathError>,
) -> Result<T, D::Error>
where
    D: Deserializer<'de>,
{
    let content = Content::deserialize_from(deserializer)?;
    let entries = match content {
        Content::Map(entries) => entries,
        other => {
            return Err(de::Error::invalid_type(
                other.unexpected(),
                &format!("a table with `{tag}` = one of: {}", variants.join(", ")).as_str(),
            ));
        }
    };
    let mut name = None;
    let mut rest = Vec::with_capacity(entries.len());
    for (key, value) in entries {
        if key == tag {
            if name.is_some() {
                // JSON allows a key twice; the derived readers refuse it, and so does this one
                return Err(PathError::at(tag, format!("duplicate field `{tag}`")).into_custom());
            }
            name = Some(value);
        } else {
            rest.push((key, value));
        }
    }
    let missing = || {
        let names: Vec<String> = variants.iter().map(|v| format!("`{v}`")).collect();
        PathError::at(
            tag,
            format!(
                "missing field `{tag}`, expected one of {}",
                names.join(", ")
            ),
        )
    };
    let name = match name.ok_or_else(missing) {
        Ok(Content::Str(name)) if variants.contains(&name.as_str()) => name,
        Ok(Content::Str(name)) => {
            return Err(PathError::at(
                tag,
                <PathError as de::Error>::unknown_variant(&name, variants).message,
            )
            .into_custom());
        }
        Ok(other) => {
            return Err(PathError::at(
                tag,
                <PathError as de::Error>::invalid_type(
                    other.unexpected(),
                    &format!("one of: {}", variants.join(", ")).as_str(),
                )
                .message,
            )
            .into_custom());
        }
        Err(e) => return Err(e.into_custom()),
    };
    let body = Body {
        tag,
        name: name.clone(),
        entries: rest,
    };
    read(&name, body).map_err(PathError::into_custom)
}

/// The error for required keys that a section lacks, all named at once, or none when `missing`
/// is empty: "missing keys `a`, `b`: each is required here; give them, HINT".
pub fn missing_keys_message(missing: &[&str], hint: &str) -> Option<String> {
    let list: Vec<String> = missing.iter().map(|m| format!("`{m}`")).collect();
    let (noun, verb, them) = match list.len() {
        0 => return None,
        1 => ("key", "it is", "it"),
        _ => ("keys", "each is", "them"),
    };
    Some(format!(
        "missing {noun} {}: {verb} required here; give {them}, {hint}",
        list.join(", ")
    ))
}

/// One variant of a tagged section, for [`tagged_schema`].
#[cfg(feature = "schema")]
pub(crate) struct SchemaVariant {
    /// The tag's value that selects it (`"karnopp"`).
    pub(crate) name: &'static str,
    /// One line of meaning.
    pub(crate) description: &'static str,
    /// The schema of its settings (an object of its other keys); none: it takes no other key.
    pub(crate) settings: Option<schemars::Schema>,
}

#[cfg(feature = "schema")]
impl SchemaVariant {
    /// A variant whose other keys are the fields of `T`.
    pub(crate) fn with<T: schemars::JsonSchema>(
        generator: &mut schemars::SchemaGenerator,
        name: &'static str,
        description: &'static str,
    ) -> Self {
        Self {
            name,
            description,
            settings: Some(T::json_schema(generator)),
        }
    }

    /// A variant that takes no key but the tag.
    pub(crate) fn bare(name: &'static str, description: &'static str) -> Self {
        Self {
            name,
            description,
            settings: None,
        }
    }
}

/// The JSON Schema of a section that [`deserialize_tagged`] reads: one object per variant
/// (`oneOf`), each with the tag as a `const`, the tag required, and no key but the tag and the
/// variant's own settings (`additionalProperties: false`), as the reader accepts.
#[cfg(feature = "schema")]
pub(crate) fn tagged_schema(
    tag: &'static str,
    description: &'static str,
    variants: Vec<SchemaVariant>,
) -> schemars::Schema {
    use serde_json::{Map, Value, json};
    let one_of: Vec<Value> = variants
        .into_iter()
        .map(|variant| {
            let mut object = variant
                .settings
                .and_then(|s| s.as_object().cloned())
                .unwrap_or_default();
            let mut properties = Map::new();
            properties.insert(
                tag.to_owned(),
                // `enum` beside `const`: editors that read only draft 4 still see the name
                json!({
                    "const": variant.name,
                    "enum": [variant.name],
                    "description": variant.description,
                }),
            );
            if let Some(Value::Object(fields)) = object.remove("properties") {
                properties.extend(fields);
            }
            let mut required = vec![Value::String(tag.to_owned())];
            if let Some(Value::Array(fields)) = object.remove("required") {
                required.extend(fields);
            }
            // the settings type's own title and description name the Rust type: the variant's
            // line says what it is
            object.remove("title");
            object.insert("title".to_owned(), Value::String(variant.name.to_owned()));
            object.insert(
                "description".to_owned(),
                Value::String(variant.description.to_owned()),
            );
            object.insert("type".to_owned(), json!("object"));
            object.insert("properties".to_owned(), Value::Object(properties));
            object.insert("required".to_owned(), Value::Array(required));
            object.insert("additionalProperties".to_owned(), Value::Bool(false));
            Value::Object(object)
        })
        .collect();
    let schema = json!({
        "description": description,
        "type": "object",
        "oneOf": one_of,
    });
    schemars::Schema::try_from(schema).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_split_and_join() {
        assert_eq!(
            split_path("at `terms[1].std`: invalid type"),
            (Some("terms[1].std"), "invalid type")
        );
        assert_eq!(split_path("missing field `x`"), (None, "missing field `x`"));
        let e = <PathError as de::Error>::custom("at `terms[1].std`: bad")
            .within(Segment::Index(0))
            .within(Segment::Key("terms".into()));
        assert_eq!(e.to_string(), "at `terms[0].terms[1].std`: bad");
    }
}
