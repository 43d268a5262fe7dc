//! A trajectory read from CSV (time, position), interpolated by a clamped cubic spline.

use std::io::Read;
use std::path::Path;

use super::{RefSample, Reference};
use crate::error::{ConfigError, non_negative};

/// The largest CSV reference file read (bytes): 256 MiB, some ten million `time, position`
/// lines. Reading stops there whatever the file is (a regular file, a pipe, a device such as
/// `/dev/zero`), and a longer file is an error that gives this limit.
pub const MAX_CSV_BYTES: u64 = 256 << 20;

/// The most samples a CSV reference may hold: 10 000 000 (100 s at a 100 kHz sample rate).
/// Each takes 24 bytes once read (time, position and the spline's second derivative).
pub const MAX_CSV_SAMPLES: usize = 10_000_000;

/// A trajectory from a CSV file (`kind = "csv"`).
///
/// ```toml
/// [reference]
/// kind = "csv"
/// path = "trajectories/scan.csv"
/// ramp_in = 0.0
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct CsvParams {
    /// Path of the CSV file; see [`CsvTrajectory::parse_str`] for the format.
    pub path: String,
    /// Ramp-in duration (s), finite and `>= 0`; default 0 (none).
    #[cfg_attr(feature = "serde", serde(default))]
    pub ramp_in: f64,
}

/// A field as an error quotes it: whole up to 60 characters, else its start and its length.
fn clipped(field: &str) -> String {
    const QUOTED: usize = 60;
    let n = field.chars().count();
    if n <= QUOTED {
        return field.to_owned();
    }
    let start: String = field.chars().take(QUOTED).collect();
    format!("{start}... ({n} characters)")
}

impl CsvParams {
    /// Reads and parses the file, a relative path taken relative to `base`.
    pub fn build_with_base(&self, base: &Path) -> Result<CsvTrajectory, ConfigError> {
        non_negative("ramp_in", self.ramp_in)?;
        CsvTrajectory::from_path(base.join(&self.path))
    }
}

/// What a file that is not a regular file is, in words.
fn file_kind(kind: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_fifo() {
            return "a named pipe";
        }
        if kind.is_char_device() || kind.is_block_device() {
            return "a device";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    if kind.is_dir() {
        "a directory"
    } else {
        "not a file"
    }
}

/// The bytes of a CSV reference file. The path must name a regular file (or a link to one): a
/// scenario's reference is read when it is checked and again when it runs, which a pipe cannot
/// give twice and a device (`/dev/zero`) never ends. At most [`MAX_CSV_BYTES`] are read: a
/// longer file is an [`ConfigError::Io`] error that says the limit.
pub fn read_csv_file(path: &Path) -> Result<Vec<u8>, ConfigError> {
    let io_error = |message: String| ConfigError::Io {
        path: path.display().to_string(),
        message,
    };
    // before opening it: opening a pipe waits for a writer
    let kind = std::fs::metadata(path)
        .map_err(|e| io_error(e.to_string()))?
        .file_type();
    if !kind.is_file() {
        return Err(io_error(format!(
            "it is {}, not a regular file: expected a regular file of time, position lines \
             (a reference is read when the scenario is checked and again when it runs)",
            file_kind(kind)
        )));
    }
    let file = std::fs::File::open(path).map_err(|e| io_error(e.to_string()))?;
    let mut bytes = Vec::new();
    file.take(MAX_CSV_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io_error(e.to_string()))?;
    if bytes.len() as u64 > MAX_CSV_BYTES {
        return Err(io_error(format!(
            "the file is larger than {} MiB, the most a CSV reference may hold: expected \
             a file of time, position lines of at most {MAX_CSV_BYTES} bytes",
            MAX_CSV_BYTES >> 20
        )));
    }
    Ok(bytes)
}

/// A trajectory through CSV samples `(t_i, x_i)`: the cubic spline through every sample with
/// zero end slopes (clamped, "starts and ends at rest"), so `x_d` is C2 inside the samples'
/// span and `x_d'`, `x_d''` are the spline's exact derivatives.
///
/// On interval `[t_i, t_(i+1)]`, `h = t_(i+1) - t_i`, `A = (t_(i+1) - t) / h`, `B = 1 - A`, with
/// the knot second derivatives `M_i` from the tridiagonal system of the clamped spline:
///
/// ```text
/// x   = A x_i + B x_(i+1) + ((A^3 - A) M_i + (B^3 - B) M_(i+1)) h^2 / 6
/// x'  = (x_(i+1) - x_i) / h - (3A^2 - 1) h M_i / 6 + (3B^2 - 1) h M_(i+1) / 6
/// x'' = A M_i + B M_(i+1)
/// ```
///
/// Before the first sample it holds the first position, after the last the last one, at rest
/// (continuous in `x` and `x'`; `x''` may jump there, as at any start of motion). The spline
/// passes through the samples, so noisy samples give a noisy `x_d''`: smooth them first.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvTrajectory {
    t: Vec<f64>,
    x: Vec<f64>,
    m: Vec<f64>,
}

impl CsvTrajectory {
    /// Reads and parses a CSV file (see [`CsvTrajectory::parse_str`]), as
    /// [`read_csv_file`] reads it.
    pub fn from_path(path: impl AsRef<Path>) -> Result<Self, ConfigError> {
        Self::parse_bytes(&read_csv_file(path.as_ref())?)
    }

    /// Parses UTF-8 CSV bytes (see [`CsvTrajectory::parse_str`]); invalid UTF-8 is an error on
    /// the line where it occurs.
    pub fn parse_bytes(bytes: &[u8]) -> Result<Self, ConfigError> {
        match std::str::from_utf8(bytes) {
            Ok(text) => Self::parse_str(text),
            Err(e) => {
                let line = 1 + bytes[..e.valid_up_to()]
                    .iter()
                    .filter(|&&b| b == b'\n')
                    .count();
                Err(ConfigError::Csv {
                    line,
                    message: "invalid UTF-8".to_string(),
                })
            }
        }
    }

    /// Parses CSV text: one `time, position` pair per line (s, mm), comma-separated. Blank
    /// lines and lines starting with `#` are skipped; the first other line may be a header
    /// (it is skipped if its first field is not a number). Times must be finite and strictly
    /// increasing, positions finite, and there must be at least two samples. Errors give the
    /// 1-based line number.
    /// At most [`MAX_CSV_SAMPLES`] samples.
    pub fn parse_str(text: &str) -> Result<Self, ConfigError> {
        Self::parse_str_at_most(text, MAX_CSV_SAMPLES)
    }

    fn parse_str_at_most(text: &str, max_samples: usize) -> Result<Self, ConfigError> {
        let mut t = Vec::new();
        let mut x = Vec::new();
        let mut seen_first = false;
        let mut last_line = 0;
        for (idx, raw) in text.lines().enumerate() {
            let line = idx + 1;
            last_line = line;
            let s = raw.trim();
            if s.is_empty() || s.starts_with('#') {
                continue;
            }
            let first = !seen_first;
            seen_first = true;
            let fields: Vec<&str> = s.split(',').map(str::trim).collect();
            let err = |message: String| ConfigError::Csv { line, message };
            if fields.len() != 2 {
                if first && fields[0].parse::<f64>().is_err() {
                    continue;
                }
                return Err(err(format!(
                    "expected 2 comma-separated fields (time, position), found {}",
                    fields.len()
                )));
            }
            let (ti, xi) = match (fields[0].parse::<f64>(), fields[1].parse::<f64>()) {
                (Ok(a), Ok(b)) => (a, b),
                (Err(_), _) if first => continue,
                (Err(_), _) => {
                    return Err(err(format!("cannot parse time `{}`", clipped(fields[0]))));
                }
                (_, Err(_)) => {
                    return Err(err(format!(
                        "cannot parse position `{}`",
                        clipped(fields[1])
                    )));
                }
            };
            if !ti.is_finite() {
                return Err(err(format!("time {ti} is not finite")));
            }
            if !xi.is_finite() {
                return Err(err(format!("position {xi} is not finite")));
            }
            if let Some(&prev) = t.last()
                && ti <= prev
            {
                return Err(err(format!(
                    "time {ti} is not after the previous time {prev}: times must increase"
                )));
            }
            if t.len() == max_samples {
                return Err(err(format!(
                    "more than {max_samples} samples, the most a CSV reference may hold: \
                     expected fewer, e.g. every n-th sample"
                )));
            }
            t.push(ti);
            x.push(xi);
        }
        if t.len() < 2 {
            return Err(ConfigError::Csv {
                line: last_line,
                message: format!("needs at least 2 samples, found {}", t.len()),
            });
        }
        Ok(Self::from_samples_unchecked(t, x))
    }

    /// A trajectory through samples `(t, x)` (s, mm): at least two, `t` finite and strictly
    /// increasing, `x` finite.
    pub fn from_samples(t: Vec<f64>, x: Vec<f64>) -> Result<Self, ConfigError> {
        if t.len() != x.len() {
            return Err(ConfigError::invalid(
                "x",
                format!("{} positions", x.len()),
                format!("as many positions as times ({})", t.len()),
            ));
        }
        if t.len() < 2 {
            return Err(ConfigError::invalid(
                "t",
                format!("{} samples", t.len()),
                "at least 2 samples",
            ));
        }
        for i in 0..t.len() {
            if !t[i].is_finite() || (i > 0 && t[i] <= t[i - 1]) {
                return Err(ConfigError::invalid(
                    format!("t[{i}]"),
                    t[i],
                    "finite times, strictly increasing",
                ));
            }
            if !x[i].is_finite() {
                return Err(ConfigError::invalid(
                    format!("x[{i}]"),
                    x[i],
                    "a finite number",
                ));
            }
        }
        Ok(Self::from_samples_unchecked(t, x))
    }

    fn from_samples_unchecked(t: Vec<f64>, x: Vec<f64>) -> Self {
        let m = clamped_spline(&t, &x);
        Self { t, x, m }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Always false: a trajectory has at least two samples.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// Time span `(t_first, t_last)` (s).
    pub fn span(&self) -> (f64, f64) {
        (self.t[0], self.t[self.t.len() - 1])
    }
}

/// Second derivatives `M_i` of the cubic spline through `(t_i, x_i)` with zero end slopes,
/// by the Thomas algorithm on the (diagonally dominant) tridiagonal system
/// `h_(i-1) M_(i-1) + 2 (h_(i-1) + h_i) M_i + h_i M_(i+1) = 6 (s_i - s_(i-1))`,
/// `s_i = (x_(i+1) - x_i) / h_i`, with end rows `2 h_0 M_0 + h_0 M_1 = 6 s_0` and
/// `h_(n-2) M_(n-2) + 2 h_(n-2) M_(n-1) = -6 s_(n-2)`.
fn clamped_spline(t: &[f64], x: &[f64]) -> Vec<f64> {
    let n = t.len();
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let s: Vec<f64> = (0..n - 1).map(|i| (x[i + 1] - x[i]) / h[i]).collect();
    // rows: sub[i] M_(i-1) + diag[i] M_i + sup[i] M_(i+1) = rhs[i]
    let mut sub = vec![0.0; n];
    let mut diag = vec![0.0; n];
    let mut sup = vec![0.0; n];
    let mut rhs = vec![0.0; n];
    diag[0] = 2.0 * h[0];
    sup[0] = h[0];
    rhs[0] = 6.0 * s[0];
    for i in 1..n - 1 {
        sub[i] = h[i - 1];
        diag[i] = 2.0 * (h[i - 1] + h[i]);
        sup[i] = h[i];
        rhs[i] = 6.0 * (s[i] - s[i - 1]);
    }
    sub[n - 1] = h[n - 2];
    diag[n - 1] = 2.0 * h[n - 2];
    rhs[n - 1] = -6.0 * s[n - 2];
    // forward sweep
    for i in 1..n {
        let w = sub[i] / diag[i - 1];
        diag[i] -= w * sup[i - 1];
        rhs[i] -= w * rhs[i - 1];
    }
    // back substitution
    let mut m = vec![0.0; n];
    m[n - 1] = rhs[n - 1] / diag[n - 1];
    for i in (0..n - 1).rev() {
        m[i] = (rhs[i] - sup[i] * m[i + 1]) / diag[i];
    }
    m
}

impl Reference for CsvTrajectory {
    fn sample(&self, t: f64) -> RefSample {
        let n = self.t.len();
        if t <= self.t[0] {
            return RefSample {
                x: self.x[0],
                v: 0.0,
                a: 0.0,
            };
        }
        if t >= self.t[n - 1] {
            return RefSample {
                x: self.x[n - 1],
                v: 0.0,
                a: 0.0,
            };
        }
        // interval i with t_i <= t < t_(i+1)
        let i = self
            .t
            .partition_point(|&ti| ti <= t)
            .saturating_sub(1)
            .min(n - 2);
        let h = self.t[i + 1] - self.t[i];
        let a = (self.t[i + 1] - t) / h;
        let b = 1.0 - a;
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        let (x0, x1) = (self.x[i], self.x[i + 1]);
        RefSample {
            x: a * x0 + b * x1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0,
            v: (x1 - x0) / h - (3.0 * a * a - 1.0) * h * m0 / 6.0
                + (3.0 * b * b - 1.0) * h * m1 / 6.0,
            a: a * m0 + b * m1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_past_the_limit_are_an_error_on_their_line() {
        let text = "t, x\n0, 0\n1, 1\n2, 0\n";
        assert_eq!(
            CsvTrajectory::parse_str_at_most(text, 3).map(|c| c.len()),
            Ok(3)
        );
        match CsvTrajectory::parse_str_at_most(text, 2) {
            Err(ConfigError::Csv { line, message }) => {
                assert_eq!(line, 4, "the third sample is on line 4");
                assert!(message.contains("more than 2 samples"), "{message}");
            }
            other => panic!("expected a CSV error, found {other:?}"),
        }
    }

    #[test]
    fn spline_reproduces_a_cubic_with_zero_end_slopes() {
        // x = 3 t^2 - 2 t^3 on [0, 1] has x'(0) = x'(1) = 0: the clamped spline is exact.
        let t: Vec<f64> = (0..=10).map(|k| k as f64 / 10.0).collect();
        let x: Vec<f64> = t.iter().map(|&t| 3.0 * t * t - 2.0 * t * t * t).collect();
        let tr = CsvTrajectory::from_samples(t, x).expect("valid samples");
        for k in 0..=97 {
            let t = 0.005 + k as f64 * 0.01;
            let r = tr.sample(t);
            assert!((r.x - (3.0 * t * t - 2.0 * t * t * t)).abs() < 1e-12);
            assert!((r.v - (6.0 * t - 6.0 * t * t)).abs() < 1e-11);
            assert!((r.a - (6.0 - 12.0 * t)).abs() < 1e-10);
        }
    }
}
