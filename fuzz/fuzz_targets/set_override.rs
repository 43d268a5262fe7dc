//! `--set` strings: the input's first byte picks a shipped scenario (TOML, or its JSON form),
//! each following line is one `--set key.path=value` (lines that are not one are refused by
//! the parser, as the command line would), and the overridden scenario is checked. No panic.
#![no_main]

use std::sync::LazyLock;

use libfuzzer_sys::fuzz_target;
use usm_scenario::parse::{self, Format, Override};

const PAPER: &[u8] = include_bytes!("../../configs/paper.toml");
const REALISTIC: &[u8] = include_bytes!("../../configs/realistic.toml");

static JSON: LazyLock<[String; 2]> = LazyLock::new(|| {
    [PAPER, REALISTIC].map(|bytes| {
        let parsed = parse::parse(bytes, Format::Toml, &[]).expect("a shipped scenario parses");
        serde_json::to_string_pretty(&parsed.scenario).expect("a shipped scenario serializes")
    })
});

fuzz_target!(|bytes: &[u8]| {
    let Some((&pick, rest)) = bytes.split_first() else {
        return;
    };
    let text = String::from_utf8_lossy(rest);
    let mut overrides = Vec::new();
    for line in text.lines().take(8) {
        match line.parse::<Override>() {
            Ok(o) => overrides.push(o),
            Err(message) => assert!(!message.trim().is_empty()),
        }
    }
    let (base, format): (&[u8], Format) = match pick % 4 {
        0 => (PAPER, Format::Toml),
        1 => (REALISTIC, Format::Toml),
        2 => (JSON[0].as_bytes(), Format::Json),
        _ => (JSON[1].as_bytes(), Format::Json),
    };
    ismc_usm_fuzz::check_bytes(base, format, &overrides);
});
