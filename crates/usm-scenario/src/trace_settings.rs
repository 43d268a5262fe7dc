//! `[trace]`: what a trace keeps and how its MCAP file is written (docs/design.md §5). The
//! settings are here, with the scenario; the writer that uses them is `usm_sim::trace`.

use serde::{Deserialize, Serialize};

/// `[trace]`: what the trace keeps, and how the MCAP file is written.
///
/// ```toml
/// [trace]
/// every = 1                 # keep every sample
/// compression = "zstd"      # or "lz4" (faster to compress, 70 % larger), "none"
/// level = 1                 # zstd: 1..=22; lz4: 0 (fast) or 1..=12 (high compression)
/// chunk_size = 1048576      # bytes of messages per MCAP chunk, before compression
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct TraceConfig {
    /// Keep every `every`-th controller sample (>= 1); default 1 (all). The metrics always use
    /// every sample.
    pub every: u64,
    /// Compression of the MCAP file's chunks; default `"zstd"`.
    pub compression: Compression,
    /// Compression level: zstd 1 to 22, lz4 0 (fast mode) to 12; default zstd 1, lz4 0. Not
    /// with `compression = "none"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub level: Option<u32>,
    /// Uncompressed size of an MCAP chunk (bytes), 1 KiB to 256 MiB; default 1 MiB.
    pub chunk_size: u64,
}

impl Default for TraceConfig {
    fn default() -> Self {
        Self {
            every: 1,
            compression: Compression::default(),
            level: None,
            chunk_size: DEFAULT_CHUNK_SIZE,
        }
    }
}

impl TraceConfig {
    /// The MCAP writer's settings, after checking them; errors name the key in `[trace]` and
    /// the range it takes.
    pub fn mcap_options(&self) -> Result<McapOptions, (&'static str, String)> {
        let level = self
            .level
            .unwrap_or_else(|| self.compression.default_level());
        let range = match self.compression {
            Compression::Zstd => Some(1..=22),
            Compression::Lz4 => Some(0..=12),
            Compression::None => None,
        };
        match (range, self.level) {
            (Some(range), _) if !range.contains(&level) => {
                return Err((
                    "level",
                    format!(
                        "found {level}, expected {} to {} for compression = \"{}\"",
                        range.start(),
                        range.end(),
                        self.compression.name()
                    ),
                ));
            }
            (None, Some(level)) => {
                return Err((
                    "level",
                    format!("found {level}, but compression = \"none\" has no level"),
                ));
            }
            _ => {}
        }
        if !(1 << 10..=256 << 20).contains(&self.chunk_size) {
            return Err((
                "chunk_size",
                format!(
                    "found {}, expected 1024 to 268435456 bytes (1 KiB to 256 MiB)",
                    self.chunk_size
                ),
            ));
        }
        Ok(McapOptions {
            compression: self.compression,
            level,
            chunk_size: self.chunk_size,
        })
    }
}

/// How the MCAP trace's chunks are compressed, `[trace] compression`.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum Compression {
    /// Zstandard (`"zstd"`, the default, at level 1): files about 40 % smaller than LZ4's, as
    /// fast to write beside the simulation.
    #[default]
    Zstd,
    /// LZ4 (`"lz4"`): the fastest to compress and to read.
    Lz4,
    /// None (`"none"`): the largest files.
    None,
}

impl Compression {
    /// The name scenario files use.
    pub fn name(self) -> &'static str {
        match self {
            Compression::Zstd => "zstd",
            Compression::Lz4 => "lz4",
            Compression::None => "none",
        }
    }

    /// The level a trace uses when the scenario gives none: zstd's 1 (its fastest level that
    /// the MCAP writer can ask for) and LZ4's 0 (fast mode; higher levels are LZ4-HC).
    pub fn default_level(self) -> u32 {
        match self {
            Compression::Zstd => 1,
            Compression::Lz4 | Compression::None => 0,
        }
    }
}

/// The MCAP writer's settings: chunk compression, its level, and the chunk size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct McapOptions {
    /// Chunk compression.
    pub compression: Compression,
    /// Compression level (zstd 1..=22; LZ4 0 fast, 1..=12 high compression; ignored for none).
    pub level: u32,
    /// Target uncompressed size of a chunk (bytes).
    pub chunk_size: u64,
}

/// The default chunk size: 1 MiB (uncompressed), the `mcap` writer's own. Larger chunks
/// compress no better with LZ4 (its blocks are 64 KiB) and make seeking coarser.
pub const DEFAULT_CHUNK_SIZE: u64 = 1 << 20;

impl Default for McapOptions {
    fn default() -> Self {
        let compression = Compression::default();
        Self {
            compression,
            level: compression.default_level(),
            chunk_size: DEFAULT_CHUNK_SIZE,
        }
    }
}
