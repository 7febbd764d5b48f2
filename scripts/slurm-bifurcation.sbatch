#!/bin/bash
# Example Slurm job array for a bifurcation sweep: one shard per array task, then a merge.
#
#   sbatch --array=1-8 scripts/slurm-bifurcation.sbatch sweeps/cases/my_case.ini
#   # after all tasks have finished (or as a dependent job):
#   tether merge fig14.h5 fig14-*-of-8.h5
#
# Each task computes shard K/N of the grid (units dealt round-robin, so every shard gets a
# share of the expensive high-eccentricity points) on all the cores Slurm gives it, and
# writes fig14-K-of-N.h5. The shards merge into the file an unsharded run would write,
# bit for bit. A task that is preempted or hits its time limit keeps its finished points
# in fig14-K-of-N.h5.checkpoint; resubmitting the same array resumes it (--resume is a
# no-op when there is no checkpoint).
#
# Alternatively, one MPI job over several nodes, with rank 0 writing one file:
#   srun --ntasks=16 --cpus-per-task=4 tether bifurcation case.ini -o fig14.h5 --threads 4
#SBATCH --job-name=tether-bifurcation
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=8
#SBATCH --time=02:00:00
#SBATCH --signal=B:TERM@120
#SBATCH --requeue
#SBATCH --output=tether-bifurcation-%A_%a.log
set -euo pipefail

CASE=${1:?usage: sbatch --array=1-N slurm-bifurcation.sbatch CASE.ini [--section.key=value ...]}
shift
TETHER=${TETHER:-tether}
PREFIX=${PREFIX:-fig14}
K=${SLURM_ARRAY_TASK_ID:?submit as an array, e.g. --array=1-8}
N=${SLURM_ARRAY_TASK_COUNT:?submit as an array, e.g. --array=1-8}
# Array indices must run 1..N (K/N is 1-based).

export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
# --signal=B:TERM@120 gives the sweep two minutes to stop cleanly before the time limit;
# exec so that the signal reaches tether itself.
exec "$TETHER" bifurcation "$CASE" "$@" --shard "$K/$N" --threads "$OMP_NUM_THREADS" \
  --resume -o "$PREFIX-$K-of-$N.h5"
