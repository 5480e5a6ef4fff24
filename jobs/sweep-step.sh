#!/usr/bin/env bash
# The body of jobs/sweep.sbatch and jobs/sweep-array.sbatch (they exec it, so this shell is the
# batch shell that Slurm signals): run the sweep as one srun step in the background, forward
# SIGUSR1/SIGTERM to it, wait for it, and requeue the job when it exits 75 ("requeue me").
#
#   sweep-step.sh SPEC OUT.h5 [sweep options...]
# Environment: SOFTDECA_SWEEP_CMD  the command before SPEC (default: "$SOFTDECA_ROOT/build/src/cli/softdeca sweep")
#              SOFTDECA_ROOT       the repository (default: the submit directory)
set -uo pipefail
spec=$1
out=$2
shift 2
root=${SOFTDECA_ROOT:-${SLURM_SUBMIT_DIR:-$PWD}}
source "$root/jobs/env.sh"
read -r -a cmd <<< "${SOFTDECA_SWEEP_CMD:-$root/build/src/cli/softdeca sweep}"

extra=()
if [ -e "$out" ]; then
  extra+=(--restart)   # a requeued or resubmitted job continues its file
fi
echo "[sweep] job ${SLURM_JOB_ID:-?} (restart count ${SLURM_RESTART_COUNT:-0}) on $(hostname -s): ${cmd[*]} $spec --out $out ${extra[*]} $*"

srun_pid=
forward() {
  echo "[sweep] SIG$1 received: forwarding to the sweep (it finishes its samples, flushes, exits 75)"
  [ -n "$srun_pid" ] && kill -s "$1" "$srun_pid" 2>/dev/null
}
trap 'forward USR1' USR1
trap 'forward TERM' TERM

srun --mpi=pmix "${cmd[@]}" "$spec" --out "$out" "${extra[@]}" "$@" &
srun_pid=$!
# A trapped signal interrupts `wait` (status > 128): wait again until srun itself has exited.
wait "$srun_pid"
rc=$?
while kill -0 "$srun_pid" 2>/dev/null; do
  wait "$srun_pid"
  rc=$?
done
echo "[sweep] sweep exited $rc"

if [ "$rc" = 75 ] && [ -n "${SLURM_JOB_ID:-}" ]; then
  echo "[sweep] interrupted with rows left: requeueing job $SLURM_JOB_ID"
  scontrol requeue "$SLURM_JOB_ID"
fi
exit "$rc"
