#!/bin/bash
# A study too large for one machine, as a Slurm job array: one task per
# shard, each solving its deterministic slice of the study on the cores
# Slurm gives it, into STUDY_sweep/shard-i-of-n/ beside the study (a shared
# file system), then one job that merges the slices.
#
#   sbatch --array=1-16 studies/sweep.slurm studies/corner90_mass_gear.toml
#   sbatch --dependency=afterok:JOBID --wrap \
#     "vdm sweep merge studies/corner90_mass_gear_sweep/shard-*-of-16 --out studies/corner90_mass_gear_sweep"
#
# A task that is killed (time limit, preemption) is resumed by submitting
# it again: the points its folder already holds are not solved again.
# `vdm` must be on PATH (`cargo install --path .` in the repository).
#SBATCH --job-name=vdm-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=vdm-sweep-%A_%a.log
#SBATCH --requeue
set -euo pipefail
study="${1:?usage: sbatch --array=1-N studies/sweep.slurm STUDY.toml}"
count="${SLURM_ARRAY_TASK_COUNT:?submit as a job array: sbatch --array=1-N}"
# Shards count from 1, whatever the array's first index.
index=$(( SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-1} + 1 ))
exec vdm sweep "$study" --shard "$index/$count" --threads "${SLURM_CPUS_PER_TASK:-1}" --quiet
