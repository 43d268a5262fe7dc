//! The sweep's plan and results.

use super::plan::{fnv1a, lookup};
use super::shard::{Shard, shard_from_env};

/// The N parts of S samples are disjoint, contiguous, in order and cover 0..S, and their
/// sizes differ by at most one (S = 7, N = 3: 0..2, 2..4, 4..7).
#[test]
fn shards_partition_the_samples() {
    assert_eq!(
        (0..3)
            .map(|k| Shard { k, n: 3 }.range(7))
            .collect::<Vec<_>>(),
        [0..2, 2..4, 4..7]
    );
    for samples in 0..40 {
        for n in 1..12 {
            let mut next = 0;
            for k in 0..n {
                let r = Shard { k, n }.range(samples);
                assert_eq!(r.start, next, "{samples} {k}/{n}");
                assert!(r.end - r.start <= samples / n + 1);
                next = r.end;
            }
            assert_eq!(next, samples);
        }
    }
    assert_eq!("2/4".parse(), Ok(Shard { k: 2, n: 4 }));
    for bad in ["4/4", "1/0", "-1/4", "1", "a/b", "1/2/3"] {
        assert!(bad.parse::<Shard>().is_err(), "{bad}");
    }
}

/// The Slurm array's environment: K = ID - MIN, N = COUNT; none without any of them; a value
/// that is not a whole number, a missing ID, an ID or MIN without COUNT or a K outside 0..N
/// is an error naming the variable.
#[test]
fn the_slurm_environment_gives_the_part() {
    let env = |pairs: &'static [(&'static str, &'static str)]| {
        move |name: &str| {
            pairs
                .iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| (*v).to_owned())
        }
    };
    assert_eq!(shard_from_env(env(&[])), Ok(None));
    assert_eq!(
        shard_from_env(env(&[
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_ID", "3")
        ])),
        Ok(Some(Shard { k: 3, n: 4 }))
    );
    assert_eq!(
        shard_from_env(env(&[
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_ID", "12"),
            ("SLURM_ARRAY_TASK_MIN", "10")
        ])),
        Ok(Some(Shard { k: 2, n: 4 }))
    );
    for (pairs, says) in [
        (
            &[("SLURM_ARRAY_TASK_COUNT", "4")][..],
            "SLURM_ARRAY_TASK_ID is not set",
        ),
        (
            &[("SLURM_ARRAY_TASK_ID", "1")][..],
            "SLURM_ARRAY_TASK_ID = \"1\" is set, but SLURM_ARRAY_TASK_COUNT is not",
        ),
        (
            &[("SLURM_ARRAY_TASK_MIN", "0")][..],
            "SLURM_ARRAY_TASK_MIN = \"0\" is set, but SLURM_ARRAY_TASK_COUNT is not",
        ),
        (
            &[
                ("SLURM_ARRAY_TASK_COUNT", "four"),
                ("SLURM_ARRAY_TASK_ID", "0"),
            ][..],
            "SLURM_ARRAY_TASK_COUNT = \"four\"",
        ),
        (
            &[
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_ID", "4"),
            ][..],
            "must be 0 to COUNT - 1",
        ),
        (
            &[
                ("SLURM_ARRAY_TASK_COUNT", "4"),
                ("SLURM_ARRAY_TASK_ID", "1"),
                ("SLURM_ARRAY_TASK_MIN", "2"),
            ][..],
            "must be 0 to COUNT - 1",
        ),
    ] {
        let pairs: &'static [(&str, &str)] = pairs;
        let err = shard_from_env(env(pairs)).expect_err(says);
        assert!(err.contains(says), "{err}");
    }
}

/// Key paths into the scenario's JSON form, with list elements.
#[test]
fn lookup_follows_key_paths() {
    let doc =
        serde_json::json!({"plant": {"b0": 4940.0}, "d": {"terms": [{"std": 1.0}, {"std": 2.0}]}});
    assert_eq!(lookup(&doc, "plant.b0"), Some(&serde_json::json!(4940.0)));
    assert_eq!(
        lookup(&doc, "d.terms[1].std"),
        Some(&serde_json::json!(2.0))
    );
    assert_eq!(lookup(&doc, "d.terms[2].std"), None);
    assert_eq!(lookup(&doc, "plant.b00"), None);
}

/// FNV-1a's published test values.
#[test]
fn fnv1a_matches_its_test_values() {
    assert_eq!(fnv1a(b""), 0xCBF2_9CE4_8422_2325);
    assert_eq!(fnv1a(b"a"), 0xAF63_DC4C_8601_EC8C);
    assert_eq!(fnv1a(b"foobar"), 0x8594_4171_F739_67E8);
}
