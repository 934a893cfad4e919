#!/usr/bin/env bash
# A sharded impactcert run as a Slurm job array: task I of N proves shard I/N of the request's
# top parameter tiles and writes a partial certificate; a dependent job merges the parts into
# the certificate the unsharded run writes, byte for byte.
#
#   sbatch --array=1-4 examples/slurm.sbatch            # the shards
#   sbatch --dependency=afterok:JOBID --wrap 'impactcert merge parts/*.json --out .'
#
# Tested without a Slurm cluster by running it with SLURM_ARRAY_TASK_ID=1..4 and
# SLURM_ARRAY_TASK_COUNT=4 set by hand (what sbatch sets for each array task), then merging:
#   for i in 1 2 3 4; do SLURM_ARRAY_TASK_ID=$i SLURM_ARRAY_TASK_COUNT=4 bash examples/slurm.sbatch; done
#SBATCH --job-name=impactcert
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?run as a job array (sbatch --array=1-N)}"
: "${SLURM_ARRAY_TASK_COUNT:?run as a job array (sbatch --array=1-N)}"
prover=${IMPACTCERT:-impactcert}
"$prover" verify --alpha-range 0,0.3333333324 --quiet \
  --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --out parts
