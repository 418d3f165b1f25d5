#!/usr/bin/env bash
# One shard of a `torpl explore` experiment, as a task of a Slurm job array
# (issue 14, "Beyond one machine: Slurm"). Task K of an array of N runs
#
#   torpl explore "$EXPERIMENT" --shard K/N --format jsonl > "$OUT/shard-K.jsonl"
#
# Shards are 0-based, as array ids are: submit the array as --array=0-(N-1).
# torpl deals the variants out to the shards deterministically, and each line
# of a shard file is one variant, self-describing, so that
# `torpl explore merge` (contrib/slurm/merge.sbatch, a job that depends on this
# array) can join them in any order and check that no shard is missing or
# duplicated.
#
# Normally submitted by contrib/slurm/submit, which sets the variables below.
# By hand, from a directory that every node sees:
#
#   sbatch --array=0-3 --export=ALL,EXPERIMENT=$PWD/x.explore.toml,SHARDS=4,OUT=$PWD/out \
#     --output=out/logs/explore-%A_%a.out contrib/slurm/explore.sbatch
#
# Environment:
#   EXPERIMENT  the *.explore.toml file (an absolute path, or relative to the
#               directory the job was submitted from, which is where it runs)
#   SHARDS      N, the number of shards (the array must be 0-(N-1))
#   OUT         the directory the shard files go to (shared by every node)
#   TORPL       the torpl binary (default: `torpl` on the node's PATH)
#   TORPL_CACHE_DIR  optional: torpl's plan cache. On the shared file system,
#               the shards reuse each other's plans (its files are written
#               atomically, so concurrent shards may share it); unset, each
#               node uses ~/.cache/torpl of the job's user.
#
# Adapting to a real cluster: the #SBATCH lines below are defaults, and any
# option given to sbatch on its command line (or through contrib/slurm/submit's
# `--` options) overrides them. Most sites want at least --partition (or
# --qos / --account) and a --time that fits their limits.
#
#SBATCH --job-name=torpl-explore
#   The name squeue shows; the merge job is torpl-explore-merge.
#SBATCH --ntasks=1
#   One process per array task: torpl explore is one program, parallel inside.
#SBATCH --cpus-per-task=1
#   The cores each shard gets. torpl runs a shard's variants in parallel with
#   rayon, which is told below to use exactly these cores
#   (RAYON_NUM_THREADS=$SLURM_CPUS_PER_TASK), never the whole node's. On a
#   real cluster raise it (e.g. --cpus-per-task=8) and use fewer, larger
#   shards: variants that share plans share them only within one process.
#SBATCH --time=01:00:00
#   A wall-time limit per shard (HH:MM:SS). Ask for what a shard needs: the
#   scheduler starts short jobs sooner (backfill).
#SBATCH --mem-per-cpu=2G
#   Memory per allocated core (a shard holds its plans and its variants'
#   results). A cluster that does not treat memory as a consumable resource
#   ignores it; one that does kills a task that goes over.
# (--partition is left to the site: the default partition is used. Add e.g.
#  `#SBATCH --partition=compute` here, or pass it to sbatch.)
set -euo pipefail

: "${EXPERIMENT:?set EXPERIMENT to the *.explore.toml file}"
: "${SHARDS:?set SHARDS to the number of shards N}"
: "${OUT:?set OUT to the output directory}"
TORPL=${TORPL:-torpl}

if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "explore.sbatch: not a task of a job array: submit with --array=0-$((SHARDS - 1))" >&2
  exit 2
fi
k=$SLURM_ARRAY_TASK_ID
if [ "$k" -ge "$SHARDS" ]; then
  echo "explore.sbatch: array task $k is not a shard of $SHARDS (0-based: submit --array=0-$((SHARDS - 1)))" >&2
  exit 2
fi

# rayon's threads on the cores Slurm allocated to this task.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}

echo "explore.sbatch: shard $k/$SHARDS of $EXPERIMENT on $(hostname -s)," \
  "$RAYON_NUM_THREADS thread(s), job ${SLURM_ARRAY_JOB_ID:-?}_$k"
mkdir -p "$OUT"
# Written under a temporary name, renamed when torpl succeeded: a task that
# fails or is killed leaves no truncated shard behind, and the merge then
# names the shard as missing.
part="$OUT/.shard-$k.jsonl.$$"
trap 'rm -f "$part"' EXIT
"$TORPL" explore "$EXPERIMENT" --shard "$k/$SHARDS" --format jsonl >"$part"
mv -f "$part" "$OUT/shard-$k.jsonl"
echo "explore.sbatch: shard $k wrote $(wc -l <"$OUT/shard-$k.jsonl") variant(s) to $OUT/shard-$k.jsonl"
