//! `usm-cli merge`: the CSV files of a sweep's shards joined into the file the whole sweep
//! writes, byte for byte.
//!
//! Every file must be a shard (`# shard K/N samples A..B`) of the same sweep: the same lines
//! before the shard line (the sweep's identity and description, [`super::csv`]) and the same
//! header; together the files must hold each part `0..N` exactly once, each part the rows of
//! its samples `A..B` in order. The result is those first lines, the header and the parts'
//! rows in order, without the shard lines.

use super::error::SweepError;
use super::shard::Shard;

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

/// The number of cells of a CSV line, commas inside quotes not counting (RFC 4180, as
/// [`super::csv::cell`] quotes them).
fn cells(line: &str) -> usize {
    let mut quoted = false;
    1 + line
        .chars()
        .filter(|&c| {
            if c == '"' {
                quoted = !quoted;
            }
            c == ',' && !quoted
        })
        .count()
}

/// `# shard K/N samples A..B`, read.
fn shard_line(name: &str, line: &str) -> Result<(Shard, std::ops::Range<u64>), SweepError> {
    let wrong = || {
        bad(
            name,
            format!("`{line}` is not a shard line: expected `# shard K/N samples A..B`"),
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
                    "not the CSV file of a sweep: its first line is `{first}`, expected \
                     `# usm-cli sweep ID samples=N` (as `usm-cli sweep --csv FILE` writes it)"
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
    let columns = cells(part.header);
    for (row, sample) in part.rows.iter().zip(part.range.clone()) {
        let first = row.split(',').next().unwrap_or("");
        if first.parse::<u64>().ok() != Some(sample) {
            return Err(bad(
                &part.described(),
                format!("a row starts with sample `{first}` where sample {sample} was expected"),
            ));
        }
        let found = cells(row);
        if found != columns {
            return Err(bad(
                &part.described(),
                format!(
                    "the row of sample {sample} has {found} cells where the header has \
                     {columns}: the file was edited or damaged"
                ),
            ));
        }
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
                 sample count, controllers, reference data or tool version differ): `{a}` \
                 against `{b}`",
                first.described(),
                other.described()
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
    use super::cells;

    /// Cells counted by hand: commas inside quotes (and doubled quotes) do not split a cell.
    #[test]
    fn cells_of_quoted_lines() {
        assert_eq!(cells("0"), 1);
        assert_eq!(cells("0,1.5,ok,,"), 5);
        assert_eq!(cells("3,\"[1, 2]\",ok"), 3);
        assert_eq!(cells("3,\"\"\"pid\"\"\",\"a,\"\"b\"\",c\",x"), 4);
    }
}
