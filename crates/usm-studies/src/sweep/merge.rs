//! `usm-cli merge`: the CSV files of a sweep's shards joined into the file the whole sweep
//! writes, byte for byte.
//!
//! Every file must be a shard (`# shard K/N samples A..B`) of the same sweep: the same lines
//! before the shard line (the sweep's identity and description, [`super::csv`]) and the same
//! header; together the files must hold each part `0..N` exactly once, each part the rows of
//! its samples `A..B` in order. The result is those first lines, the header and the parts'
//! rows in order, without the shard lines.

use std::io::Read;
use std::path::Path;

use super::csv::{METRICS, cell};
use super::error::SweepError;
use super::shard::Shard;

/// The largest shard file `merge` reads (bytes): 1 GiB, some 1.5 million rows of three
/// controllers.
pub const MAX_SHARD_BYTES: u64 = 1 << 30;

/// The longest line of a shard file (bytes): 1 MiB, far more than a row of a sweep (about
/// 100 bytes a controller and a varied setting).
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// Reads the shard file at `path`: a regular file (or a link to one) of at most
/// [`MAX_SHARD_BYTES`], in UTF-8. A pipe, a device or a folder is refused before it is opened
/// (a pipe would wait for a writer, `/dev/zero` never ends).
///
/// # Errors
/// [`SweepError::Usage`] for a file that cannot be a shard (not a regular file, too large,
/// not UTF-8); [`SweepError::Io`] for one that cannot be read.
pub fn read_shard(path: &Path) -> Result<String, SweepError> {
    let shown = path.display();
    let meta =
        std::fs::metadata(path).map_err(|e| SweepError::Io(format!("cannot read {shown}: {e}")))?;
    if !meta.is_file() {
        return Err(SweepError::Usage(format!(
            "{shown}: it is not a regular file (a folder, a pipe or a device): merge reads the \
             CSV files that `sweep --shard K/N --csv FILE` wrote"
        )));
    }
    let too_large = || {
        SweepError::Usage(format!(
            "{shown}: the file is larger than {} MiB, the most a shard file may hold: it is \
             not the CSV file of a shard (split the sweep into more shards if it is)",
            MAX_SHARD_BYTES >> 20
        ))
    };
    if meta.len() > MAX_SHARD_BYTES {
        return Err(too_large());
    }
    let file = std::fs::File::open(path)
        .map_err(|e| SweepError::Io(format!("cannot read {shown}: {e}")))?;
    let mut bytes = Vec::new();
    file.take(MAX_SHARD_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| SweepError::Io(format!("cannot read {shown}: {e}")))?;
    if bytes.len() as u64 > MAX_SHARD_BYTES {
        return Err(too_large());
    }
    String::from_utf8(bytes).map_err(|_| {
        SweepError::Usage(format!(
            "{shown}: not a sweep's CSV file (it is not UTF-8 text)"
        ))
    })
}

/// One shard file, read.
struct Part<'a> {
    name: &'a str,
    identity: Vec<&'a str>,
    shard: Shard,
    range: std::ops::Range<u64>,
    header: &'a str,
    rows: Vec<&'a str>,
}

impl Part<'_> {
    fn described(&self) -> String {
        format!(
            "{} (shard {}/{}, samples {}..{})",
            self.name, self.shard.k, self.shard.n, self.range.start, self.range.end
        )
    }
}

fn bad(name: &str, what: impl std::fmt::Display) -> SweepError {
    SweepError::Usage(format!("{name}: {what}"))
}

/// The cells of a CSV line as written (each in its raw, possibly quoted, form), or why it is
/// not a line `sweep` writes: a quote inside an unquoted cell, or a quoted cell not closed or
/// followed by more than a comma.
fn split_cells(line: &str) -> Result<Vec<&str>, String> {
    let mut cells = Vec::new();
    let bytes = line.as_bytes();
    let mut start = 0;
    loop {
        let mut end = start;
        if bytes.get(start) == Some(&b'"') {
            end += 1;
            loop {
                match bytes.get(end) {
                    None => return Err(format!("a quoted cell from byte {start} is not closed")),
                    Some(b'"') if bytes.get(end + 1) == Some(&b'"') => end += 2,
                    Some(b'"') => {
                        end += 1;
                        break;
                    }
                    Some(_) => end += 1,
                }
            }
            if !matches!(bytes.get(end), None | Some(b',')) {
                return Err(format!(
                    "a quoted cell from byte {start} is followed by more text"
                ));
            }
        } else {
            while let Some(&b) = bytes.get(end) {
                if b == b',' {
                    break;
                }
                if b == b'"' {
                    return Err(format!("a quote inside the unquoted cell at byte {start}"));
                }
                end += 1;
            }
        }
        cells.push(&line[start..end]);
        if end >= bytes.len() {
            return Ok(cells);
        }
        start = end + 1;
    }
}

/// The header `sweep` writes for the identity lines `identity` (its `# scenario ..., controllers
/// LIST` line and its `# vary KEY = DIST` lines), or `None` if they do not say.
fn expected_header(identity: &[&str]) -> Option<String> {
    let controllers = identity
        .get(1)?
        .rsplit_once(", controllers ")
        .map(|(_, list)| list.split(',').collect::<Vec<_>>())?;
    let mut cells = vec!["sample".to_owned()];
    for line in identity {
        if let Some(rest) = line.strip_prefix("# vary ") {
            cells.push(cell(rest.split_once(" = ")?.0));
        }
    }
    for c in controllers {
        cells.push(format!("{c}.status"));
        cells.extend(METRICS.iter().map(|m| format!("{c}.{m}")));
    }
    Some(cells.join(","))
}

/// Checks that `row` (of sample `sample`, `keys` varied settings, `columns` cells in the
/// header) holds exactly the cells `sweep` writes: the sample's index, each value as [`cell`]
/// writes it, and per controller a status (`ok`, `diverged`, `failed`) and its metrics as
/// Rust's shortest `f64` text, `faults` as a count (empty for a run that did not end, and
/// `e_ss` may be empty for one that did).
fn check_row(row: &str, sample: u64, keys: usize, columns: usize) -> Result<(), String> {
    let cells = split_cells(row)?;
    if cells[0] != sample.to_string() {
        return Err(format!(
            "a row starts with sample `{}` where sample {sample} was expected",
            clip(cells[0])
        ));
    }
    if cells.len() != columns {
        return Err(format!(
            "the row of sample {sample} has {} cells where the header has {columns}",
            cells.len()
        ));
    }
    for value in &cells[1..=keys.min(cells.len() - 1)] {
        let unquoted = match value.strip_prefix('"').and_then(|v| v.strip_suffix('"')) {
            Some(inner) => inner.replace("\"\"", "\""),
            None => (*value).to_owned(),
        };
        if cell(&unquoted) != *value || unquoted.chars().any(char::is_control) {
            return Err(format!(
                "the value `{}` of sample {sample} is not a value as sweep writes it",
                clip(value)
            ));
        }
    }
    for run in cells
        .get(1 + keys..)
        .unwrap_or_default()
        .chunks(1 + METRICS.len())
    {
        let (status, metrics) = (run[0], &run[1..]);
        let ended = match status {
            "ok" => true,
            "diverged" | "failed" => false,
            other => {
                return Err(format!(
                    "sample {sample} has the status `{}`: expected ok, diverged or failed",
                    clip(other)
                ));
            }
        };
        for (metric, text) in METRICS.iter().zip(metrics) {
            let fine = if text.is_empty() {
                !ended || *metric == "e_ss"
            } else if *metric == "faults" {
                // a count
                ended && text.parse::<u64>().is_ok_and(|n| n.to_string() == *text)
            } else {
                ended && text.parse::<f64>().is_ok_and(|x| format!("{x:?}") == *text)
            };
            if !fine {
                return Err(format!(
                    "sample {sample}'s {metric} is `{}`, not what sweep writes for a run \
                     that {}",
                    clip(text),
                    if ended {
                        "ended (a number)"
                    } else {
                        "did not end (nothing)"
                    }
                ));
            }
        }
    }
    Ok(())
}

/// A cell as a message quotes it: at most 40 characters.
fn clip(text: &str) -> String {
    quote(text, 40)
}

/// `text` as a message quotes it: its first `most` characters, and its length when it is
/// longer.
fn quote(text: &str, most: usize) -> String {
    let n = text.chars().count();
    if n <= most {
        text.to_owned()
    } else {
        format!(
            "{}... ({n} characters)",
            text.chars().take(most).collect::<String>()
        )
    }
}

/// `# shard K/N samples A..B`, read.
fn shard_line(name: &str, line: &str) -> Result<(Shard, std::ops::Range<u64>), SweepError> {
    let wrong = || {
        bad(
            name,
            format!(
                "`{}` is not a shard line: expected `# shard K/N samples A..B`",
                quote(line, 80)
            ),
        )
    };
    let rest = line.strip_prefix("# shard ").ok_or_else(wrong)?;
    let (kn, range) = rest.split_once(" samples ").ok_or_else(wrong)?;
    let shard = Shard::parse(kn, name).map_err(|_| wrong())?;
    let (a, b) = range.split_once("..").ok_or_else(wrong)?;
    let a: u64 = a.trim().parse().map_err(|_| wrong())?;
    let b: u64 = b.trim().parse().map_err(|_| wrong())?;
    Ok((shard, a..b))
}

/// A shard file's parts, checked against its own lines.
fn read<'a>(name: &'a str, text: &'a str) -> Result<Part<'a>, SweepError> {
    if !text.is_empty() && !text.ends_with('\n') {
        return Err(bad(
            name,
            "the file ends in the middle of a line: it is incomplete (a shard that was \
             stopped, or a copy cut short)",
        ));
    }
    if let Some((n, line)) = text
        .lines()
        .enumerate()
        .find(|(_, l)| l.len() > MAX_LINE_BYTES)
    {
        return Err(bad(
            name,
            format!(
                "line {} is {} bytes long, more than the {} KiB a line of a sweep's CSV file \
                 may have: it is not a shard file",
                n + 1,
                line.len(),
                MAX_LINE_BYTES >> 10
            ),
        ));
    }
    let mut lines = text.lines();
    let first = lines.next().unwrap_or("");
    let samples: u64 = first
        .strip_prefix("# usm-cli sweep ")
        .and_then(|rest| rest.split_once(" samples="))
        .and_then(|(_, n)| n.trim().parse().ok())
        .ok_or_else(|| {
            bad(
                name,
                format!(
                    "not the CSV file of a sweep: its first line is `{}`, expected \
                     `# usm-cli sweep ID samples=N` (as `usm-cli sweep --csv FILE` writes it)",
                    quote(first, 80)
                ),
            )
        })?;
    let mut identity = vec![first];
    let mut shard = None;
    let mut header = None;
    for line in lines.by_ref() {
        if line.starts_with("# shard ") {
            shard = Some(shard_line(name, line)?);
        } else if line.starts_with('#') && shard.is_none() {
            identity.push(line);
        } else {
            header = Some(line);
            break;
        }
    }
    let Some((shard, range)) = shard else {
        return Err(bad(
            name,
            "the file of a whole sweep, not of a shard (it has no `# shard K/N` line): \
             merge joins the files of `sweep --shard K/N`",
        ));
    };
    let header = header.ok_or_else(|| bad(name, "the file has no header row: it is incomplete"))?;
    let expected = shard.range(samples);
    if range != expected {
        return Err(bad(
            name,
            format!(
                "it says shard {}/{} holds samples {}..{}, but shard {}/{} of {samples} \
                 samples is {}..{}",
                shard.k,
                shard.n,
                range.start,
                range.end,
                shard.k,
                shard.n,
                expected.start,
                expected.end
            ),
        ));
    }
    let rows: Vec<&str> = lines.collect();
    let part = Part {
        name,
        identity,
        shard,
        range,
        header,
        rows,
    };
    let want = (part.range.end - part.range.start) as usize;
    if part.rows.len() != want {
        return Err(bad(
            &part.described(),
            format!(
                "it holds {} rows, expected {want}: the file is incomplete or was edited",
                part.rows.len()
            ),
        ));
    }
    if expected_header(&part.identity).as_deref() != Some(part.header) {
        return Err(bad(
            &part.described(),
            format!(
                "its header `{}` is not the one its identity lines give (sample, the varied \
                 settings, then each controller's status and metrics): the file was edited",
                clip(part.header)
            ),
        ));
    }
    let columns = split_cells(part.header).map_or(0, |c| c.len());
    let keys = part
        .identity
        .iter()
        .filter(|l| l.starts_with("# vary "))
        .count();
    for (row, sample) in part.rows.iter().zip(part.range.clone()) {
        check_row(row, sample, keys, columns).map_err(|e| {
            bad(
                &part.described(),
                format!("{e}: the file was edited or damaged"),
            )
        })?;
    }
    Ok(part)
}

/// Joins the shard files `files` (each its name, for messages, and its text) into the text of
/// the whole sweep's CSV file; errors name the files and their parts' samples.
pub fn merge(files: &[(String, String)]) -> Result<String, SweepError> {
    if files.is_empty() {
        return Err(SweepError::Usage(
            "merge: no files given; expected the CSV files of every shard of one sweep".to_owned(),
        ));
    }
    let parts = files
        .iter()
        .map(|(name, text)| read(name, text))
        .collect::<Result<Vec<_>, _>>()?;
    let first = &parts[0];
    for other in &parts[1..] {
        if other.identity != first.identity || other.header != first.header {
            // The lines in words first: the first line differs too (its hash covers them all),
            // but says less.
            let words = |p: &Part| -> Vec<String> {
                let lines = p.identity[1..].iter().chain([&p.header]);
                lines.map(|l| (*l).to_owned()).collect()
            };
            let (a, b) = words(first)
                .into_iter()
                .zip(words(other))
                .chain([(first.identity[0].to_owned(), other.identity[0].to_owned())])
                .find(|(a, b)| a != b)
                .unwrap_or_else(|| {
                    (
                        format!("{} lines", first.identity.len()),
                        format!("{} lines", other.identity.len()),
                    )
                });
            return Err(SweepError::Usage(format!(
                "{} and {} are shards of different sweeps (their scenario, variations, seed, \
                 sample count, controllers, reference data or tool version differ): `{}` \
                 against `{}`",
                first.described(),
                other.described(),
                quote(&a, 120),
                quote(&b, 120)
            )));
        }
        if other.shard.n != first.shard.n {
            return Err(SweepError::Usage(format!(
                "{} and {} split the sweep into different numbers of parts",
                first.described(),
                other.described()
            )));
        }
    }
    let n = first.shard.n;
    if n > files.len() as u64 {
        // some part is missing: find the first, for the message
        let missing = (0..n)
            .find(|k| !parts.iter().any(|p| p.shard.k == *k))
            .unwrap_or(0);
        let samples: u64 = first
            .identity
            .first()
            .and_then(|l| l.rsplit_once("samples="))
            .and_then(|(_, n)| n.parse().ok())
            .unwrap_or(0);
        let r = Shard { k: missing, n }.range(samples);
        return Err(SweepError::Usage(format!(
            "shard {missing}/{n} (samples {}..{}) is missing: given {} of {n} parts, {}",
            r.start,
            r.end,
            files.len(),
            parts
                .iter()
                .map(Part::described)
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    // n <= the number of files here
    let mut by_k: Vec<Option<&Part>> = vec![None; n as usize];
    for part in &parts {
        let slot = &mut by_k[part.shard.k as usize];
        if let Some(before) = slot {
            return Err(SweepError::Usage(format!(
                "{} and {} are the same part: give each shard once",
                before.described(),
                part.described()
            )));
        }
        *slot = Some(part);
    }
    let mut text = String::new();
    for line in &first.identity {
        text.push_str(line);
        text.push('\n');
    }
    text.push_str(first.header);
    text.push('\n');
    for part in by_k.into_iter().flatten() {
        for row in &part.rows {
            text.push_str(row);
            text.push('\n');
        }
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::split_cells;

    /// Cells split by hand: commas inside quotes (and doubled quotes) do not split a cell; a
    /// quote inside an unquoted cell, an unclosed quote or text after a closing one is refused.
    #[test]
    fn cells_of_quoted_lines() {
        assert_eq!(split_cells("0"), Ok(vec!["0"]));
        assert_eq!(
            split_cells("0,1.5,ok,,"),
            Ok(vec!["0", "1.5", "ok", "", ""])
        );
        assert_eq!(
            split_cells("3,\"[1, 2]\",ok"),
            Ok(vec!["3", "\"[1, 2]\"", "ok"])
        );
        assert_eq!(
            split_cells("3,\"\"\"pid\"\"\",\"a,\"\"b\"\",c\",x").map(|c| c.len()),
            Ok(4)
        );
        assert!(split_cells("3,a\"b").is_err());
        assert!(split_cells("3,\"ab").is_err());
        assert!(split_cells("3,\"a\"b").is_err());
    }
}
