#!/usr/bin/env bash
# The Slurm job scripts on a real local Slurm (jobs/slurm-local.sh): jobs/sweep.sbatch on the
# tiny spec, preempted midway with SIGUSR1 to the batch shell (as --signal=B:USR1@120 would),
# requeues itself and completes with --restart; jobs/sweep-array.sbatch as a 2-task array whose
# slices `softdeca merge` joins. Both final files must equal a direct mpirun run. Only daemons
# this test started are stopped. Exit 77 (skipped) when not root.
set -euo pipefail
source "$(dirname "$0")/lib.sh" "$@"
[ "$(id -u)" = 0 ] || { echo "SKIP: needs root to run slurmctld/slurmd"; exit 77; }

export SOFTDECA_SLURM_DIR=$work/slurm
started=0
jobs_submitted=()
cleanup() {
  for j in "${jobs_submitted[@]}"; do scancel "$j" 2>/dev/null || true; done
  if [ "$started" = 1 ]; then "$src/jobs/slurm-local.sh" stop || true; fi
}
trap cleanup EXIT
"$src/jobs/slurm-local.sh" start
started=1
eval "$("$src/jobs/slurm-local.sh" env)"

reference

export SOFTDECA_ROOT=$src
export SOFTDECA_SWEEP_CMD="$analytic ${knobs[*]}"

job_state() { scontrol show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1; }
# Wait until every job of `$1` (an id or an array's id) has left the queue; fail on timeout.
wait_gone() {
  local waited=0
  for _ in $(seq 1 600); do
    [ -z "$(squeue -h -j "$1" 2>/dev/null)" ] && return 0
    # Slurm holds requeued jobs back about two minutes (BeginTime). Release them after a few
    # seconds (sooner, slurmd still holds the revoked credential and kills the new start).
    if [ -n "$(squeue -h -j "$1" -t PD -o %i 2>/dev/null)" ]; then
      waited=$((waited + 1))
      if [ "$waited" -ge 10 ]; then
        for p in $(squeue -h -j "$1" -t PD -o %i); do scontrol update JobId="$p" StartTime=now 2>/dev/null || true; done
        waited=0
      fi
    fi
    sleep 0.5
  done
  fail "jobs $1 did not finish"
}

# ---- one MPI job, preempted midway ----
jid=$(sbatch --parsable -n 2 -D "$work" -o "$work/sweep-%j.log" "$src/jobs/sweep.sbatch" "$spec" "$work/job.h5")
jobs_submitted+=("$jid")
wait_rows "$work/job.h5" 6
scancel --signal=USR1 --batch "$jid"
wait_gone "$jid"
[ "$(job_state "$jid")" = COMPLETED ] || fail "job $jid ended $(job_state "$jid")"
restarts=$(scontrol show job "$jid" | sed -n 's/.*Restarts=\([0-9]*\).*/\1/p')
[ "${restarts:-0}" -ge 1 ] || fail "job $jid was never requeued"
grep -q "requeueing job $jid" "$work/sweep-$jid.log" || fail "no requeue in the job log"
grep -q -- "--restart" "$work/sweep-$jid.log" || fail "the requeued job did not restart the file"
"$softdeca" sweep-status "$work/job.h5" --same-as "$work/ref.h5" || fail "preempted+requeued job's file differs from the direct run"
echo "sweep.sbatch: preempted, requeued ($restarts restart), file equals the direct run"

# ---- job array of slices, then merge ----
aid=$(sbatch --parsable --array=0-1 -n 1 -D "$work" -o "$work/array-%A_%a.log" "$src/jobs/sweep-array.sbatch" "$spec" "$work/array")
jobs_submitted+=("$aid")
wait_gone "$aid"
for i in 0 1; do
  [ -f "$work/array/slice-$i-of-2.h5" ] || fail "slice $i missing"
done
"$softdeca" merge "$work/array/slice-0-of-2.h5" "$work/array/slice-1-of-2.h5" --out "$work/array/merged.h5"
"$softdeca" sweep-status "$work/array/merged.h5" --same-as "$work/ref.h5" || fail "merged array slices differ from the direct run"
[ -f "$work/array/merged.xmf" ] || fail "merge wrote no XDMF"
echo "PASS"
