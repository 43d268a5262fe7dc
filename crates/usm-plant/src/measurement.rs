//! What the sensor gives the controller at each sample.

/// One measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Measured position (mm).
    pub x: f64,
    /// Measured velocity (mm/s), if the sensor measures it.
    pub v: Option<f64>,
}
