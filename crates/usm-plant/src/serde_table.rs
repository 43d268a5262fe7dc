//! Reading a section that must be a table (`[sensor]`, `[trace]`, `[sensor.faults]`, ...).
//!
//! serde's derived `Deserialize` of a struct also takes a list, as the struct's fields by
//! position; with `#[serde(default)]` on the struct, an empty list is every field at its
//! default. So `sensor = []` or `composite = []` was read as the section with its defaults
//! (the composite law turned on, the plant's parameters replaced) where the JSON Schema refuses
//! it. A field read through [`table`] (or [`optional_table`]) takes a table only, and anything
//! else is refused as "invalid type: ..., expected a table". The schema is the field type's, as
//! before (schemars does not read `deserialize_with`).

use std::fmt;
use std::marker::PhantomData;

use serde::Deserialize;
use serde::de::{DeserializeSeed, Deserializer, MapAccess, Visitor, value::MapAccessDeserializer};

/// Reads `T` from a table only (for `#[serde(deserialize_with = "...")]`).
///
/// # Errors
/// The deserializer's, for anything but a table ("invalid type: sequence, expected a table"),
/// or `T`'s own.
pub fn table<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    deserializer: D,
) -> Result<T, D::Error> {
    deserializer.deserialize_map(TableOnly(PhantomData))
}

/// Reads an optional `T` from a table only: `null` (JSON) is `None`, a table `Some`.
///
/// # Errors
/// As [`table`].
pub fn optional_table<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
    deserializer: D,
) -> Result<Option<T>, D::Error> {
    deserializer.deserialize_option(OptionalTable(PhantomData))
}

/// `T`, read only from a table: a [`DeserializeSeed`] for `MapAccess::next_value_seed`.
pub struct TableOnly<T>(pub PhantomData<T>);

impl<'de, T: Deserialize<'de>> Visitor<'de> for TableOnly<T> {
    type Value = T;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a table")
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
        T::deserialize(MapAccessDeserializer::new(map))
    }
}

impl<'de, T: Deserialize<'de>> DeserializeSeed<'de> for TableOnly<T> {
    type Value = T;

    fn deserialize<D: Deserializer<'de>>(self, deserializer: D) -> Result<T, D::Error> {
        deserializer.deserialize_map(self)
    }
}

/// The visitor of [`optional_table`].
struct OptionalTable<T>(PhantomData<T>);

impl<'de, T: Deserialize<'de>> Visitor<'de> for OptionalTable<T> {
    type Value = Option<T>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a table")
    }

    fn visit_none<E: serde::de::Error>(self) -> Result<Option<T>, E> {
        Ok(None)
    }

    fn visit_unit<E: serde::de::Error>(self) -> Result<Option<T>, E> {
        Ok(None)
    }

    fn visit_some<D: Deserializer<'de>>(self, deserializer: D) -> Result<Option<T>, D::Error> {
        table(deserializer).map(Some)
    }
}
