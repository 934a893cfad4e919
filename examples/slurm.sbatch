#!/usr/bin/env bash
# A sharded impactcert run as a Slurm job array: task I of N proves shard I/N of the request's
# top parameter tiles and writes a partial certificate; a dependent job merges the parts into
# the certificate the unsharded run writes, byte for byte.
#
#   sbatch --array=1-4 examples/slurm.sbatch            # the shards
#   sbatch --dependency=afterok:JOBID --kill-on-invalid-dep=yes --wrap 'impactcert merge parts/*.json --out .'
#
# Tested on a real one-node Slurm 22.05.8 cluster (Debian's slurm-wlm) by
# examples/slurm-single-node.sh, which starts munged, slurmctld and slurmd, submits this array
# and the merge, and compares the merge with the committed certificate byte for byte.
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
