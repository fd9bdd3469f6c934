#!/bin/bash
# A Slurm job array running one sweep case per task (data_samples/dem/sweep_reference.toml has
# 8 cases: indices 0-7; `splash dem sweep FILE --list` prints them). Each task resumes its case
# from the last checkpoint when resubmitted, and finished cases are skipped. When all tasks are
# done, write the summary table with:
#   splash dem sweep data_samples/dem/sweep_reference.toml --summary-only
#SBATCH --job-name=splash-sweep
#SBATCH --array=0-7
#SBATCH --cpus-per-task=1
#SBATCH --time=24:00:00
#SBATCH --output=sweep_%A_%a.log
set -euo pipefail
export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=PASSIVE
splash dem sweep data_samples/dem/sweep_reference.toml --task-index "$SLURM_ARRAY_TASK_ID" --jobs 1
