#!/usr/bin/env bash
# Runs an ensemble plan on a Slurm cluster: an array job of LEIDENFROST_SHARDS tasks, each running
# its share of the members (`leidenfrost ensemble` reads its shard from SLURM_ARRAY_TASK_ID and
# SLURM_ARRAY_TASK_COUNT), then a merge job that starts only once every task has succeeded.
#
#   sbatch contrib/slurm/ensemble.sbatch PLAN.toml DIR     # from anywhere, as a tiny job
#   bash   contrib/slurm/ensemble.sbatch PLAN.toml DIR     # or directly, on a login node
#
# sbatch options cannot depend on the script's arguments (the array size, the log paths under
# DIR), so this script does no simulation itself: run either way, it only submits the two jobs
# and prints their ids. Both ways behave the same; under sbatch it is a one-CPU job of seconds.
#
# Environment:
#   LEIDENFROST                  the binary (default: `leidenfrost` on PATH), resolved here to
#                                an absolute path so the jobs do not depend on their PATH
#   LEIDENFROST_SHARDS           number of array tasks (default 4)
#   LEIDENFROST_SBATCH_ARGS      extra sbatch options for both jobs, split on spaces, e.g.
#                                "--partition=long --time=04:00:00 --account=me"; each task
#                                asks for one CPU unless this says otherwise (--cpus-per-task)
#   LEIDENFROST_MERGE_SBATCH_ARGS  extra sbatch options for the merge job only (after the above)
#   LEIDENFROST_SIGNAL_SECONDS   seconds before a task's time limit at which Slurm signals it
#                                (--signal=B:TERM@..., default 120): the member running stops
#                                with its checkpoint, the task is requeued (--requeue) and its
#                                next run resumes the member where it stopped
#   LEIDENFROST_CHECKPOINT_EVERY  simulated seconds between members' checkpoints (optional; a
#                                node that dies then costs at most this much of a member)
# Slurm's own SBATCH_PARTITION, SBATCH_ACCOUNT, SBATCH_TIMELIMIT... apply to all three jobs.
# Logs: DIR/slurm/ensemble-ARRAYID_TASK.out and DIR/slurm/merge-JOBID.out.
#
#SBATCH --job-name=leidenfrost-submit
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --time=00:05:00
set -euo pipefail

if [ "$#" -ne 2 ]; then
    echo "usage: sbatch contrib/slurm/ensemble.sbatch PLAN.toml DIR (or bash instead of sbatch)" >&2
    exit 2
fi
shards="${LEIDENFROST_SHARDS:-4}"
case "$shards" in
    '' | *[!0-9]* | 0*) echo "LEIDENFROST_SHARDS must be a positive integer, not '$shards'" >&2; exit 2 ;;
esac
# Absolute paths: the jobs may start in another directory (or on a node where the relative
# path means something else). Under sbatch, relative paths are relative to where sbatch was run.
bin="$(command -v "${LEIDENFROST:-leidenfrost}")" || {
    echo "leidenfrost binary '${LEIDENFROST:-leidenfrost}' not found (set LEIDENFROST)" >&2; exit 2; }
bin="$(realpath -e "$bin")"
plan="$(realpath -e "$1")" || { echo "plan $1 not found" >&2; exit 2; }
mkdir -p "$2/slurm"
dir="$(realpath -e "$2")"
# A plan the binary rejects fails here, before anything is queued.
"$bin" ensemble "$plan" --out "$dir" --list >/dev/null

signal_seconds="${LEIDENFROST_SIGNAL_SECONDS:-120}"
case "$signal_seconds" in
    '' | *[!0-9]*) echo "LEIDENFROST_SIGNAL_SECONDS must be a whole number of seconds, not '$signal_seconds'" >&2; exit 2 ;;
esac
ensemble_args=(ensemble "$plan" --out "$dir")
if [ -n "${LEIDENFROST_CHECKPOINT_EVERY:-}" ]; then
    ensemble_args+=(--checkpoint-every "$LEIDENFROST_CHECKPOINT_EVERY")
fi
read -ra extra <<<"${LEIDENFROST_SBATCH_ARGS:-}"
read -ra merge_extra <<<"${LEIDENFROST_MERGE_SBATCH_ARGS:-}"
# ${a[@]+"${a[@]}"}: an empty array under set -u is an error in bash < 4.4 (e.g. RHEL 7).
# The jobs' scripts carry the resolved values themselves (printf %q), so they do not depend on
# how a site exports the environment to jobs (--export, SBATCH_EXPORT).
q() { printf '%q ' "$@"; }

# --parsable prints "jobid" or "jobid;cluster". A task signalled before its time limit (or
# pre-empted) stops its member with a checkpoint (exit 143) and requeues itself: its next run
# skips the complete members and resumes that one. The log is appended to across requeues.
array_id="$(sbatch --parsable --job-name=leidenfrost-ensemble --array="0-$((shards - 1))" \
    --ntasks=1 --output="$dir/slurm/ensemble-%A_%a.out" --open-mode=append \
    --signal="B:TERM@$signal_seconds" --requeue ${extra[@]+"${extra[@]}"} <<JOB
#!/usr/bin/env bash
$(q "$bin" "${ensemble_args[@]}") &
child=\$!
stopped=0
trap 'stopped=1; kill -TERM \$child 2>/dev/null' TERM
wait \$child; rc=\$?
# A trapped signal ends the first wait early: wait for the member's checkpoint.
if [ \$stopped = 1 ]; then wait \$child; rc=\$?; fi
if [ \$stopped = 1 ] && [ \$rc = 143 ]; then
    echo "signalled: requeueing task \$SLURM_JOB_ID to resume from its checkpoint"
    scontrol requeue "\$SLURM_JOB_ID" && exit 0
    echo "scontrol requeue failed: run the array task again to resume" >&2
fi
exit \$rc
JOB
)"
array_id="${array_id%%;*}"
# afterok on an array waits for all its tasks and needs each to succeed; without
# --kill-on-invalid-dep a failed task would leave the merge job pending forever.
merge_id="$(sbatch --parsable --job-name=leidenfrost-merge --dependency="afterok:$array_id" \
    --kill-on-invalid-dep=yes --ntasks=1 --output="$dir/slurm/merge-%j.out" \
    ${extra[@]+"${extra[@]}"} ${merge_extra[@]+"${merge_extra[@]}"} <<JOB
#!/usr/bin/env bash
exec $(q "$bin" merge "$dir")
JOB
)"
merge_id="${merge_id%%;*}"
echo "array job $array_id: $shards shards of $plan, logs in $dir/slurm/"
echo "merge job $merge_id: after array job $array_id succeeds, writes $dir/merged.csv"
