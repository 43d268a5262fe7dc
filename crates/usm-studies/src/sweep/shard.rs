//! A part of a sweep's samples, for a job array: `--shard K/N`, or a Slurm array task's.

use std::ops::Range;

/// Which part of a sweep to run: the `k`-th (0-based) of `n`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This part, `0 <= k < n`.
    pub k: u64,
    /// The number of parts, >= 1.
    pub n: u64,
}

impl Shard {
    /// The samples of this part among `samples`: `k S / n .. (k + 1) S / n`.
    pub fn range(&self, samples: u64) -> Range<u64> {
        let at = |k: u64| (u128::from(k) * u128::from(samples) / u128::from(self.n)) as u64;
        at(self.k)..at(self.k + 1)
    }

    /// A part from `K/N` text, checked; `what` names where it came from, for the message.
    pub(super) fn parse(text: &str, what: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "{what}: found `{text}`, expected K/N with whole numbers 0 <= K < N, such as \
                 0/4 for the first of four parts"
            )
        };
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let k: u64 = k.trim().parse().map_err(|_| bad())?;
        let n: u64 = n.trim().parse().map_err(|_| bad())?;
        if n == 0 || k >= n {
            return Err(bad());
        }
        Ok(Self { k, n })
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        Self::parse(text, "--shard")
    }
}

/// The part a Slurm array task runs, from its environment (`var` reads a variable): none
/// without `SLURM_ARRAY_TASK_COUNT` (an error if `SLURM_ARRAY_TASK_ID` or `_MIN` is set
/// without it); else `K = SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN`
/// (MIN 0 when unset) and `N = SLURM_ARRAY_TASK_COUNT`. A value that is not a whole number,
/// or a K outside `0..N` (an array with gaps or a step), is an error naming the variables.
pub fn shard_from_env(var: impl Fn(&str) -> Option<String>) -> Result<Option<Shard>, String> {
    let Some(count) = var("SLURM_ARRAY_TASK_COUNT") else {
        // The rest of an array's environment without its size: every task would run the
        // whole sweep.
        return match ["SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN"]
            .into_iter()
            .find_map(|name| var(name).map(|v| (name, v)))
        {
            Some((name, value)) => Err(format!(
                "{name} = {value:?} is set, but SLURM_ARRAY_TASK_COUNT is not, so the number \
                 of parts is unknown: give --shard K/N (K the task's part, N the array's size)"
            )),
            None => Ok(None),
        };
    };
    let number = |name: &str, value: Option<String>| -> Result<u64, String> {
        let value = value.ok_or_else(|| {
            format!("{name} is not set, but SLURM_ARRAY_TASK_COUNT = {count} is: --shard K/N says which part to run")
        })?;
        value.trim().parse::<u64>().map_err(|_| {
            format!(
                "{name} = {value:?} is not a whole number >= 0 (from the Slurm array's environment)"
            )
        })
    };
    let n = number("SLURM_ARRAY_TASK_COUNT", Some(count.clone()))?;
    let id = number("SLURM_ARRAY_TASK_ID", var("SLURM_ARRAY_TASK_ID"))?;
    let min = match var("SLURM_ARRAY_TASK_MIN") {
        Some(v) => number("SLURM_ARRAY_TASK_MIN", Some(v))?,
        None => 0,
    };
    match id.checked_sub(min) {
        Some(k) if k < n => Ok(Some(Shard { k, n })),
        _ => Err(format!(
            "the Slurm array's environment gives SLURM_ARRAY_TASK_ID = {id}, \
             SLURM_ARRAY_TASK_MIN = {min}, SLURM_ARRAY_TASK_COUNT = {n}: part K = ID - MIN \
             must be 0 to COUNT - 1 (submit the array as --array=0-(N-1), without gaps or a \
             step, or give --shard K/N)"
        )),
    }
}
