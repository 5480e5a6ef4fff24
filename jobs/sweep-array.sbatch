#!/usr/bin/env bash
# A sweep as a job array: task i of n runs rows slice i/n into OUTDIR/slice-i-of-n.h5 (each task
# one MPI job, requeued like jobs/sweep.sbatch). Join the slices afterwards, e.g. as a dependent job:
#
#   jid=$(sbatch --parsable --array=0-3 jobs/sweep-array.sbatch inputs/sweeps/demo.toml outputs/sweep)
#   sbatch --dependency=afterok:$jid --wrap \
#     "build/src/cli/softdeca merge outputs/sweep/slice-*-of-4.h5 --out outputs/sweep/results.h5"
#
#SBATCH --job-name=softdeca-sweep-array
#SBATCH --ntasks=1
#SBATCH --signal=B:USR1@120
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=softdeca-sweep-%A_%a.log
root=${SOFTDECA_ROOT:-${SLURM_SUBMIT_DIR:-$PWD}}
spec=$1
outdir=$2
shift 2
i=${SLURM_ARRAY_TASK_ID:?not an array job (submit with --array=0-N)}
n=${SLURM_ARRAY_TASK_COUNT:-$(( ${SLURM_ARRAY_TASK_MAX:?} - ${SLURM_ARRAY_TASK_MIN:-0} + 1 ))}
mkdir -p "$outdir"
exec bash "$root/jobs/sweep-step.sh" "$spec" "$outdir/slice-$i-of-$n.h5" --slice "$i/$n" "$@"
