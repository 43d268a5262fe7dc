#!/usr/bin/env bash
# One shard of a `usm-cli sweep` per task of a Slurm job array.
#
#   sbatch --array=0-(N-1) deploy/slurm/sweep.sbatch SCENARIO OUTDIR [sweep flags...]
#
# Task K of the N tasks runs
#
#   usm-cli sweep SCENARIO --csv OUTDIR/shard-K.csv [sweep flags...]
#
# and `usm-cli sweep` takes its part, K of N, from the array's environment
# (SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN, SLURM_ARRAY_TASK_COUNT), so every task runs the
# same sweep (the same flags, the same --seed) and only its own samples. When all tasks are done,
#
#   usm-cli merge OUTDIR/shard-*.csv -o sweep.csv
#
# writes the file a single `usm-cli sweep SCENARIO --csv sweep.csv [sweep flags...]` would. The
# array must be consecutive from its first index (--array=0-15, or 1-16; not 0-15:2 nor 0,3,7).
#
# usm-cli must be on the PATH of the compute nodes (sbatch passes the submitting shell's
# environment by default: a PATH set before sbatch reaches the job). SCENARIO and OUTDIR, if
# relative, are taken from the folder sbatch was called in, and must be on a file system the
# compute nodes share. The task fails (and sbatch --wait with it) if usm-cli is missing, OUTDIR
# cannot be created or the sweep fails; a failed sweep leaves no shard file.
#
# Each task's log is usm-sweep-<job>_<task>.log in the submission folder (%A_%a below). The
# defaults below are overridden on the command line, e.g. sbatch --cpus-per-task=8 --time=2:00:00.

#SBATCH --job-name=usm-sweep
#SBATCH --ntasks=1
# The sweep runs its samples on this many threads (rayon); 2 fits the smallest nodes.
#SBATCH --cpus-per-task=2
#SBATCH --output=usm-sweep-%A_%a.log

set -euo pipefail

log() { printf 'sweep.sbatch: %s\n' "$*"; }
# die MESSAGE STATUS
die() {
    printf 'sweep.sbatch: error: %s\n' "$1" >&2
    exit "$2"
}

if (($# < 2)); then
    die "usage: sbatch --array=0-(N-1) deploy/slurm/sweep.sbatch SCENARIO OUTDIR [sweep flags...]" 2
fi
scenario=$1
outdir=$2
shift 2
# The script names each task's part and file itself: a --shard among the flags would make
# every task run that one part, a --csv would write every task's file to one name.
for arg in "$@"; do
    case $arg in
    --shard | --shard=* | --csv | --csv=*)
        die "the sweep flags include ${arg%%=*}, which the script sets for each task (its part from the array, OUTDIR/shard-K.csv): leave it out" 2
        ;;
    esac
done

if [[ -z ${SLURM_ARRAY_TASK_ID:-} || -z ${SLURM_ARRAY_TASK_COUNT:-} ]]; then
    die "not a task of a job array (SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT are unset): submit with sbatch --array=0-(N-1) for N shards" 2
fi
for var in SLURM_ARRAY_TASK_ID SLURM_ARRAY_TASK_COUNT SLURM_ARRAY_TASK_MIN SLURM_ARRAY_TASK_MAX; do
    [[ ${!var:-0} =~ ^[0-9]+$ ]] || die "$var is '${!var}', not a whole number" 2
done
shard=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))
count=$SLURM_ARRAY_TASK_COUNT
# Shards are numbered by the index's distance from the first: a gap (--array=0-15:2, 0,3,7)
# would leave shards unwritten and others out of range, so every task of such an array fails.
if [[ -n ${SLURM_ARRAY_TASK_MAX:-} ]] &&
    ((SLURM_ARRAY_TASK_MAX - ${SLURM_ARRAY_TASK_MIN:-0} + 1 != count)); then
    die "the array's $count tasks are not consecutive (indices ${SLURM_ARRAY_TASK_MIN:-0} to $SLURM_ARRAY_TASK_MAX): submit with --array=0-$((count - 1))" 2
fi
if ((shard < 0 || shard >= count)); then
    die "array task $SLURM_ARRAY_TASK_ID is shard $shard, outside 0..$((count - 1)) of the $count tasks: the array's indices must be consecutive (--array=0-$((count - 1)))" 2
fi

if ! usm=$(command -v usm-cli); then
    die "usm-cli is not on the PATH on $(hostname) (PATH=$PATH): install it where the nodes find it (e.g. cargo install --path crates/usm-cli --root /shared/usm, then export PATH=/shared/usm/bin:\$PATH before sbatch)" 127
fi

# rayon sizes its pool from the CPUs the process may run on, which is the whole node when Slurm
# does not bind tasks to CPUs (TaskPlugin=task/none): use what the task was given instead, unless
# the submitter chose a thread count.
export RAYON_NUM_THREADS=${RAYON_NUM_THREADS:-${SLURM_CPUS_PER_TASK:-1}}

mkdir -p -- "$outdir" || die "cannot create the output folder '$outdir'" 1
csv=$outdir/shard-$shard.csv

log "job ${SLURM_ARRAY_JOB_ID:-?} task $SLURM_ARRAY_TASK_ID on $(hostname): shard $shard of $count, $RAYON_NUM_THREADS threads, $usm"
log "running: usm-cli sweep $scenario --csv $csv $*"
status=0
"$usm" sweep "$scenario" --csv "$csv" "$@" || status=$?
if ((status != 0)); then
    die "usm-cli sweep failed with exit status $status: shard $shard of $count not written" "$status"
fi
log "wrote $csv"
