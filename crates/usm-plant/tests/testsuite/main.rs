//! The integration tests of `usm-plant`, one test binary with a module per topic.

mod bounded;
mod dopri_order;
mod friction;
mod linear;
mod lugre_breakaway;
mod random;
mod reference;
mod sensor_actuator;
mod serde_shapes;
mod validation;
