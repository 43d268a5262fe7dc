//! What the controller costs in RAM: its settings and its state, by hand from their fields
//! (f32 and u32 take 4 bytes, a bool 1, padded to the 4-byte alignment of the struct).

use core::mem::size_of;
use ismc_nn::{IsmcNn, IsmcNnState};

/// The state of eq. (8) and (20)-(21): z, e_prev, W (N words), km, the estimator's x_prev, v
/// and primed flag (a word with its padding), u_prev, missed, and started (a word with its
/// padding): 9 + N words, 48 bytes in f32 with 3 nodes and 56 with 5. In f64 the words are 8
/// bytes and missed (4) and started (1) share one: 8 + N words. It is all a step reads and
/// writes besides the settings.
#[test]
fn state_is_nine_words_plus_the_weights() {
    for (bytes, n) in [
        (size_of::<IsmcNnState<f32, 3>>(), 3),
        (size_of::<IsmcNnState<f32, 5>>(), 5),
    ] {
        assert_eq!(bytes, 4 * (9 + n), "f32, {n} nodes");
    }
    assert_eq!(size_of::<IsmcNnState<f32, 3>>(), 48);
    assert_eq!(size_of::<IsmcNnState<f64, 3>>(), 8 * (8 + 3));
}

/// The built settings (read only in a step: they can be a `static`): under 300 bytes for f32
/// with 3 nodes, 40 more with 5 (the settings hold L, Lambda and W(0), and the adaptation its
/// precomputed Ts L and decay factors: 5 vectors of N).
#[test]
fn settings_fit_in_a_few_hundred_bytes() {
    let three = size_of::<IsmcNn<f32, 3>>();
    let five = size_of::<IsmcNn<f32, 5>>();
    eprintln!("settings in f32: {three} B with 3 nodes, {five} B with 5");
    assert!(three < 300, "{three} B");
    assert_eq!(five - three, 5 * 2 * 4, "5 vectors of 2 more f32");
}

/// The composite law's memory: Q (N^2), r and phi_f (N each), y_f, and the last two samples of
/// x, v, u and x_d' (8), 9 + 2 N + N^2 words, and the history count (a word with its padding):
/// 100 bytes in f32 with 3 nodes.
#[test]
fn composite_memory_is_a_few_dozen_words() {
    use ismc_nn::CompositeMemory;
    assert_eq!(
        size_of::<CompositeMemory<f32, 3>>(),
        4 * (9 + 2 * 3 + 9 + 1)
    );
    assert_eq!(
        size_of::<CompositeMemory<f32, 5>>(),
        4 * (9 + 2 * 5 + 25 + 1)
    );
}
