//! Simulator of the piezoelectric ultrasonic motor of eq. (1): plant, friction, disturbances,
//! references, sensor and actuator models, and integrators. Filled in by the plant issue.
