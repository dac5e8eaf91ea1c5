#!/usr/bin/env bash
# One shard of a drumdrive study per task of a Slurm job array: task K writes
# $OUT/instances/part-K-of-$SHARDS.parquet. Submit it with deploy/slurm/submit.sh, which also
# queues `drumdrive summarize` after the whole array. By hand (Slurm does not create the
# directory of --output):
#
#   mkdir -p seam/logs && SCENARIO=$PWD/seam.toml OUT=$PWD/seam SHARDS=64 \
#       sbatch --array=0-63 --output="$PWD/seam/logs/%x-%A_%a.out" deploy/slurm/study.sbatch
#
# Environment (exported to the job):
#   SCENARIO   scenario TOML, a path every node can read (required)
#   OUT        output directory on a shared file system (required)
#   SHARDS     N, the number of shards of the whole study (required). It is not the array's
#              size: `--array=3,6` with SHARDS=64 redoes exactly shards 3 and 6 of 64.
#   DRUMDRIVE  the binary (default: `drumdrive` from PATH)
#   BACKEND    cpu (default) or gpu. For gpu, also request a GPU:
#              `sbatch --gres=gpu:1 ...` (submit.sh does this for BACKEND=gpu).
#
# --resume makes a task idempotent: a shard whose part is already complete for the same
# study exits 0 without integrating and without touching the part, so requeued tasks
# (--requeue: node failure, preemption, `scontrol requeue`) and resubmitted arrays are safe.
#SBATCH --job-name=drumdrive-study
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=8
#SBATCH --requeue
#SBATCH --open-mode=append
set -euo pipefail
: "${SCENARIO:?set SCENARIO to the scenario TOML}"
: "${OUT:?set OUT to the output directory}"
: "${SHARDS:?set SHARDS to the number of shards N}"

exec "${DRUMDRIVE:-drumdrive}" study "$SCENARIO" --out "$OUT" \
    --shard auto --shards "$SHARDS" --resume \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --backend "${BACKEND:-cpu}"
