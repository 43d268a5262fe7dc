//! The learned state of a controller as bytes (`ismc_nn3_save`, `ismc_nn3_restore`): a format
//! of its own, versioned and checked, so that state saved by one version of the library can be
//! restored by another (a byte copy of the storage cannot: its layout may differ).
//!
//! All little-endian:
//!
//! | bytes            | what                                                    |
//! |------------------|---------------------------------------------------------|
//! | 0..4             | `"INNW"`                                                |
//! | 4..6             | the format's version, 1 (u16)                           |
//! | 6..8             | the node count `N` (u16)                                |
//! | 8..8 + 4N        | the weights `W` (mm/s^2), f32 each                      |
//! | then 4           | the robust gain `km` (mm/s^2), f32                      |
//! | then 4           | the error integral `z` (mm s), f32                      |
//! | the last 4       | FNV-1a (32 bits) of every byte before it (u32)          |

use ismc_nn::IsmcNnState;

use crate::types::{FNV1A32_BASIS, Status, fnv1a32_byte};

/// The first bytes of saved state.
const MARKER: [u8; 4] = *b"INNW";

/// The format's version.
const FORMAT: u16 = 1;

/// Bytes of the saved state of `n` nodes.
pub(crate) const fn saved_size(n: usize) -> usize {
    8 + 4 * n + 8 + 4
}

/// FNV-1a (32 bits) of `bytes`.
fn checksum(bytes: impl Iterator<Item = u8>) -> u32 {
    bytes.fold(FNV1A32_BASIS, fnv1a32_byte)
}

/// Four bytes from `it`, if it has them.
fn four(it: &mut impl Iterator<Item = u8>) -> Option<[u8; 4]> {
    Some([it.next()?, it.next()?, it.next()?, it.next()?])
}

/// Writes the learned state of `state` into `out` (at least [`saved_size`] bytes); returns the
/// bytes written. Written without indexing, as the rest of the library: no panic can be
/// reached (`make no-panic` in firmware/c-demo).
pub(crate) fn save<const N: usize>(
    state: &IsmcNnState<f32, N>,
    out: &mut [u8],
) -> Result<usize, Status> {
    let size = saved_size(N);
    if out.len() < size {
        return Err(Status::BufferTooSmall);
    }
    let values = state.w.iter().chain([&state.km, &state.z]);
    let body = MARKER
        .into_iter()
        .chain(FORMAT.to_le_bytes())
        .chain((N as u16).to_le_bytes())
        .chain(values.flat_map(|v| v.to_le_bytes()));
    let check = checksum(body.clone());
    let mut written = 0;
    for (dst, b) in out.iter_mut().zip(body.chain(check.to_le_bytes())) {
        *dst = b;
        written += 1;
    }
    Ok(written)
}

/// Reads saved state of `N` nodes from `bytes` into `state` (its `W`, `km`, `z`), or leaves
/// `state` as it is and says why not.
pub(crate) fn restore<const N: usize>(
    bytes: &[u8],
    state: &mut IsmcNnState<f32, N>,
) -> Result<(), Status> {
    let size = saved_size(N);
    if bytes.len() != size {
        return Err(Status::BadSavedState);
    }
    let bad = Status::BadSavedState;
    let mut it = bytes.iter().copied();
    let head = four(&mut it).ok_or(bad)?;
    let kind = four(&mut it).ok_or(bad)?;
    let mut expected_kind = [0u8; 4];
    for (dst, b) in expected_kind.iter_mut().zip(
        FORMAT
            .to_le_bytes()
            .into_iter()
            .chain((N as u16).to_le_bytes()),
    ) {
        *dst = b;
    }
    if head != MARKER || kind != expected_kind {
        return Err(bad);
    }
    let body = checksum(bytes.iter().copied().take(size - 4));
    let mut values = [0f32; 10];
    for value in values.iter_mut().take(N + 2) {
        *value = f32::from_le_bytes(four(&mut it).ok_or(bad)?);
    }
    if u32::from_le_bytes(four(&mut it).ok_or(bad)?) != body {
        return Err(bad);
    }
    let (w, rest) = values.split_at(N.min(values.len()));
    let (km, z) = match rest {
        [km, z, ..] => (*km, *z),
        _ => return Err(bad),
    };
    if w.iter().chain([&km, &z]).any(|v| !v.is_finite()) || km < 0.0 {
        return Err(bad);
    }
    for (dst, v) in state.w.iter_mut().zip(w) {
        *dst = *v;
    }
    state.km = km;
    state.z = z;
    Ok(())
}
