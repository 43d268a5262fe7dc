//! The faults of one sample: what the sensor and the actuator suffered (`[sensor.faults]`,
//! `[actuator.faults]`), and whether the controller output its safe value. A trace holds them
//! per sample, the metrics count them.

use serde::Serialize;

/// The faults of one sample, as bits (an integer in the trace, 0 = none): what the sensor and
/// the actuator suffered, and whether the controller output its safe value.
///
/// | bit | value | name | meaning |
/// | --- | --- | --- | --- |
/// | 0 | 1 | `stuck` | the encoder held its last reading (`[sensor.faults] stuck`) |
/// | 1 | 2 | `spike` | a spike was added to the measured position |
/// | 2 | 4 | `sensor_nan` | the measurement arrived as NaN |
/// | 3 | 8 | `sensor_missing` | no measurement arrived |
/// | 4 | 16 | `actuator_saturated` | the applied voltage was stuck at a set value |
/// | 5 | 32 | `actuator_dead` | the applied voltage was 0 V (a dead actuator) |
/// | 6 | 64 | `fault_input` | the controller output its safe value: an input was not finite or missing |
/// | 7 | 128 | `fault_numeric` | the controller output its safe value: a computed value was not finite |
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Faults(pub u8);

impl Faults {
    /// The encoder held its last reading.
    pub const STUCK: Self = Self(1 << 0);
    /// A spike was added to the measured position.
    pub const SPIKE: Self = Self(1 << 1);
    /// The measurement arrived as NaN.
    pub const SENSOR_NAN: Self = Self(1 << 2);
    /// No measurement arrived.
    pub const SENSOR_MISSING: Self = Self(1 << 3);
    /// The applied voltage was stuck at a set value.
    pub const ACTUATOR_SATURATED: Self = Self(1 << 4);
    /// The applied voltage was 0 V.
    pub const ACTUATOR_DEAD: Self = Self(1 << 5);
    /// The controller output its safe value: an input was not finite, or missing.
    pub const FAULT_INPUT: Self = Self(1 << 6);
    /// The controller output its safe value: a computed value was not finite.
    pub const FAULT_NUMERIC: Self = Self(1 << 7);

    /// Whether no fault happened.
    pub fn is_empty(&self) -> bool {
        self.0 == 0
    }

    /// Whether every fault of `other` happened.
    pub fn contains(self, other: Self) -> bool {
        self.0 & other.0 == other.0
    }

    /// `other` added if `on`.
    #[must_use]
    pub fn with(self, other: Self, on: bool) -> Self {
        if on { Self(self.0 | other.0) } else { self }
    }

    /// Whether the controller output its safe value.
    pub fn is_safe_output(self) -> bool {
        self.0 & (Self::FAULT_INPUT.0 | Self::FAULT_NUMERIC.0) != 0
    }
}

impl Serialize for Faults {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_u8(self.0)
    }
}
