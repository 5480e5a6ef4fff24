#!/usr/bin/env bash
# One sweep as one MPI job. Slurm sends USR1 120 s before the time limit or on preemption; the
# sweep then flushes and exits 75 and the job requeues itself; the next run resumes the file.
#
#   sbatch -n 4 jobs/sweep.sbatch inputs/sweeps/demo.toml outputs/sweep/results.h5 [--ranks-per-sample 2]
#
# Submit from the repository (or set SOFTDECA_ROOT). Logs append across requeues.
#SBATCH --job-name=softdeca-sweep
#SBATCH --ntasks=2
#SBATCH --signal=B:USR1@120
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=softdeca-sweep-%j.log
root=${SOFTDECA_ROOT:-${SLURM_SUBMIT_DIR:-$PWD}}
exec bash "$root/jobs/sweep-step.sh" "$@"
