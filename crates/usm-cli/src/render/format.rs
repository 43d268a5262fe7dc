//! What a figure file is: its image format and size, and why one cannot be drawn or written.

use std::path::{Path, PathBuf};

/// The size of a figure unless another is asked for: width and height (pixels; for an SVG, its
/// user units).
pub const DEFAULT_SIZE: (u32, u32) = (900, 500);

/// The smallest and largest width or height of a figure (pixels; a PNG of the largest is drawn
/// in 48 MB of memory).
pub const SIZE_LIMITS: (u32, u32) = (200, 4000);

/// The image format of a figure file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum ImageFormat {
    /// Scalable vector graphics (text stays text).
    #[default]
    Svg,
    /// A PNG bitmap, 8-bit RGB.
    Png,
}

impl ImageFormat {
    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Svg => "svg",
            Self::Png => "png",
        }
    }

    /// The format a file name asks for by its extension (`.svg` or `.png`, in any case).
    pub fn from_path(path: &Path) -> Result<Self, PlotError> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("svg") => Ok(Self::Svg),
            Some("png") => Ok(Self::Png),
            _ => Err(PlotError::Format {
                path: path.to_owned(),
            }),
        }
    }
}

/// Why a figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The file name does not end in .svg or .png.
    #[error(
        "cannot tell the image format of {}: expected a file name ending in .svg or .png",
        path.display()
    )]
    Format {
        /// The file asked for.
        path: PathBuf,
    },
    /// A width or height outside [`SIZE_LIMITS`].
    #[error(
        "a figure of {width} x {height} pixels: expected a width and a height from {} to {} \
         pixels, such as 900x500",
        SIZE_LIMITS.0,
        SIZE_LIMITS.1
    )]
    Size {
        /// The width asked for (pixels).
        width: u32,
        /// The height asked for (pixels).
        height: u32,
    },
    /// Nothing finite to draw.
    #[error("the figure \"{title}\" has nothing to draw: {reason}")]
    Empty {
        /// The figure's title.
        title: String,
        /// What is missing.
        reason: String,
    },
    /// A figure asked for that the trace's controller does not have (W of a PID run).
    #[error("the figure `{figure}` cannot be drawn from this trace: {reason}")]
    Unavailable {
        /// The figure's name.
        figure: String,
        /// Why, e.g. "pid has no network weights W".
        reason: String,
    },
    /// A figure would overwrite one of the command's inputs.
    #[error("the figure {} would overwrite {what} {}: give another folder", path.display(), input.display())]
    Overwrite {
        /// The figure file.
        path: PathBuf,
        /// What the input is, e.g. "the trace".
        what: String,
        /// The input file.
        input: PathBuf,
    },
    /// The file cannot be created there (its folder is missing, it is a folder...).
    #[error("cannot write the figure {}: {reason}", path.display())]
    Target {
        /// The figure file.
        path: PathBuf,
        /// Why, in words.
        reason: String,
    },
    /// Writing or renaming the file failed.
    #[error("cannot write the figure {}: {source}", path.display())]
    Io {
        /// The figure file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The drawing library failed.
    #[error("cannot draw the figure \"{title}\": {message}")]
    Draw {
        /// The figure's title.
        title: String,
        /// What the drawing library said.
        message: String,
    },
}

impl PlotError {
    /// Whether the error is in what was asked (a usage error, exit status 2) rather than in
    /// writing the file (exit status 1).
    pub fn is_usage(&self) -> bool {
        matches!(
            self,
            Self::Format { .. }
                | Self::Size { .. }
                | Self::Empty { .. }
                | Self::Unavailable { .. }
                | Self::Overwrite { .. }
        )
    }
}

/// Parses `WIDTHxHEIGHT` (pixels), for `--size`.
pub fn parse_size(text: &str) -> Result<(u32, u32), String> {
    let bad = || {
        format!(
            "expected WIDTHxHEIGHT in pixels, each from {} to {}, such as 900x500",
            SIZE_LIMITS.0, SIZE_LIMITS.1
        )
    };
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    check_size((w, h)).map_err(|_| bad())?;
    Ok((w, h))
}

/// Checks a figure size against [`SIZE_LIMITS`].
pub fn check_size((width, height): (u32, u32)) -> Result<(), PlotError> {
    let ok = |n: u32| (SIZE_LIMITS.0..=SIZE_LIMITS.1).contains(&n);
    if ok(width) && ok(height) {
        Ok(())
    } else {
        Err(PlotError::Size { width, height })
    }
}
