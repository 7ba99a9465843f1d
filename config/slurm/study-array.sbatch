#!/bin/bash
# SPDX-License-Identifier: GPL-3.0-or-later
# A MORE-pucks study as a Slurm job array: task K of N runs shard K/N into OUT/shard-K.
#
#   sbatch --array=1-N config/slurm/study-array.sbatch OUT STUDY-OPTIONS...
#   morepucks-cli study merge OUT/shard-* --out OUT/merged
#
# STUDY-OPTIONS are those of `morepucks-cli study` without --shard and --out (--scenario, --seeds,
# --set, --compare). MOREPUCKS_CLI names the executable (default: morepucks-cli on the PATH); give
# each task the cores it may use with --cpus-per-task (its --jobs). See docs/studies.md.
#SBATCH --job-name=morepucks-study
#SBATCH --output=morepucks-study-%A_%a.out
set -euo pipefail
out="$1"
shift
cli="${MOREPUCKS_CLI:-morepucks-cli}"
exec "$cli" study "$@" --no-progress --jobs "${SLURM_CPUS_PER_TASK:-1}" \
  --shard "${SLURM_ARRAY_TASK_ID}/${SLURM_ARRAY_TASK_COUNT}" --out "$out/shard-${SLURM_ARRAY_TASK_ID}"
