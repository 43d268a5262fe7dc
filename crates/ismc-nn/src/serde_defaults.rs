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
