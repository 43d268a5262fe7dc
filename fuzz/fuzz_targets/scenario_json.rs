//! Any bytes as a JSON scenario file: parsed, then every part built for each controller, as
//! `usm-cli check` does. No panic; a checked scenario survives its JSON round trip.
#![no_main]

use libfuzzer_sys::fuzz_target;
use usm_scenario::parse::Format;

fuzz_target!(|bytes: &[u8]| {
    ismc_usm_fuzz::check_bytes(bytes, Format::Json, &[]);
});
