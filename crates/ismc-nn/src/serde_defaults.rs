//! Defaults of the settings' optional fields when they are read from a scenario file.

use nalgebra::SVector;

use crate::real::{Real, c};

/// The default sample time `Ts` = 1e-4 s (docs/design.md §2).
pub(crate) fn ts<T: Real>() -> T {
    c(1e-4)
}

pub(crate) fn one<T: Real>() -> T {
    T::one()
}

pub(crate) fn zero<T: Real>() -> T {
    T::zero()
}

pub(crate) fn zeros<T: Real, const N: usize>() -> SVector<T, N> {
    SVector::zeros()
}

/// Reads a per-node vector (`l`, `lambda`, `w0`) as a list of exactly `N` numbers. Unlike
/// nalgebra's own reader, a list of the wrong length is reported with its whole length
/// ("invalid length 4, expected a list of 3 numbers, one per node").
#[cfg(feature = "serde")]
pub(crate) fn vector<'de, D, T, const N: usize>(deserializer: D) -> Result<SVector<T, N>, D::Error>
where
    D: serde::Deserializer<'de>,
    T: Real + serde::Deserialize<'de>,
{
    struct ListOf<T, const N: usize>(core::marker::PhantomData<T>);

    impl<'de, T: Real + serde::Deserialize<'de>, const N: usize> serde::de::Visitor<'de>
        for ListOf<T, N>
    {
        type Value = SVector<T, N>;

        fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
            if N == 1 {
                f.write_str("a list of 1 number, one per node")
            } else {
                write!(f, "a list of {N} numbers, one per node")
            }
        }

        fn visit_seq<A: serde::de::SeqAccess<'de>>(
            self,
            mut seq: A,
        ) -> Result<Self::Value, A::Error> {
            let mut out = SVector::<T, N>::zeros();
            let mut len = 0;
            while len < N {
                match seq.next_element()? {
                    Some(x) => out[len] = x,
                    None => return Err(serde::de::Error::invalid_length(len, &self)),
                }
                len += 1;
            }
            // count the rest, so that the message gives the list's length
            while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                len += 1;
            }
            if len != N {
                return Err(serde::de::Error::invalid_length(len, &self));
            }
            Ok(out)
        }
    }

    deserializer.deserialize_seq(ListOf::<T, N>(core::marker::PhantomData))
}

/// The schema of a per-node vector (`l`, `lambda`, `w0`): a list of 1 to 8 numbers. The length
/// of `l` fixes the node count; `lambda` and `w0` must have the same.
#[cfg(feature = "schema")]
pub(crate) fn per_node_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({
        "type": "array",
        "items": { "type": "number" },
        "minItems": 1,
        "maxItems": 8,
    })
}
