#!/usr/bin/env bash
# Submits a drumdrive study as a Slurm job array of N shards (deploy/slurm/study.sbatch) and a
# `drumdrive summarize OUT` job that starts once every task of the array has exited 0, prints
# both job ids and returns.
#
#   deploy/slurm/submit.sh SCENARIO OUT N [SBATCH_OPTION ...]
#
# SBATCH_OPTIONs (e.g. --partition=long --time=12:00:00 --cpus-per-task=16) go to both sbatch
# calls; the summarize job then asks for 1 CPU. Environment:
#   DRUMDRIVE  the binary (default: `drumdrive` from PATH), resolved here to an absolute path
#   BACKEND    cpu (default) or gpu (adds --gres=gpu:1 to the array)
#   ARRAY      the task indices to submit (default 0-(N-1)); ARRAY=3,6 redoes shards 3 and 6
# Logs: OUT/logs/drumdrive-study-<array id>_<K>.out and OUT/logs/drumdrive-summarize-<id>.out.
set -euo pipefail

usage() {
    echo "usage: $0 SCENARIO OUT N [SBATCH_OPTION ...]" >&2
    echo "  submits N array tasks (shards 0..N-1 of SCENARIO into OUT) and a summarize job" >&2
    exit 2
}
[[ $# -ge 3 ]] || usage
[[ -f $1 ]] || { echo "$0: no scenario file $1" >&2; usage; }
[[ $3 =~ ^[1-9][0-9]*$ ]] || { echo "$0: N must be a positive integer, not '$3'" >&2; usage; }
SCENARIO=$(realpath -e "$1")
OUT=$(realpath -m "$2")
SHARDS=$3
shift 3
DRUMDRIVE=$(command -v "${DRUMDRIVE:-drumdrive}") ||
    { echo "$0: drumdrive not found: put it on PATH or set DRUMDRIVE" >&2; exit 2; }
DRUMDRIVE=$(realpath -e "$DRUMDRIVE")
BACKEND=${BACKEND:-cpu}
export SCENARIO OUT SHARDS DRUMDRIVE BACKEND

gres=()
[[ $BACKEND == gpu ]] && gres=(--gres=gpu:1)
mkdir -p "$OUT/logs"   # Slurm does not create the directory of --output
vars=ALL,SCENARIO,OUT,SHARDS,DRUMDRIVE,BACKEND

study=$(sbatch --parsable --array="${ARRAY:-0-$((SHARDS - 1))}" --export="$vars" \
    --output="$OUT/logs/%x-%A_%a.out" ${gres[@]+"${gres[@]}"} "$@" \
    "$(dirname "$(realpath -e "${BASH_SOURCE[0]}")")/study.sbatch")
study=${study%%;*}   # --parsable prints "id" or "id;cluster"

# shellcheck disable=SC2016  # $DRUMDRIVE and $OUT expand in the job, from --export
summarize=$(sbatch --parsable --job-name=drumdrive-summarize --export="$vars" \
    --output="$OUT/logs/%x-%j.out" "$@" --ntasks=1 --cpus-per-task=1 \
    --dependency="afterok:$study" --kill-on-invalid-dep=yes \
    --wrap='exec "$DRUMDRIVE" summarize "$OUT"')
summarize=${summarize%%;*}

echo "study job $study (array ${ARRAY:-0-$((SHARDS - 1))} of $SHARDS shards)"
echo "summarize job $summarize (after every task of $study exits 0)"
