#!/usr/bin/env bash
# The merge of a `torpl explore` experiment run as a Slurm job array
# (contrib/slurm/explore.sbatch): submitted with
# --dependency=afterok:<array job id>, so that it starts only once every shard
# succeeded. It joins the shard files into
#
#   $OUT/merged.json   the same JSON as the unsharded `torpl explore --format json`
#                      (byte for byte)
#   $OUT/merged.txt    the human table: variants sorted by the objective, the
#                      best variant, the Pareto front and the factors' effects
#
# `torpl explore merge` fails (exit 2) naming the shard index when a shard is
# missing or given twice; so does this job, leaving no merged.json.
#
# Environment: OUT (the directory of the shard files), TORPL (default: `torpl`
# on the node's PATH). contrib/slurm/submit sets them.
#
#SBATCH --job-name=torpl-explore-merge
#   The name squeue shows.
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#   Merging reads the shards' lines and sorts them: one core is plenty.
#SBATCH --time=00:10:00
#   A short limit, so the scheduler can start it at once (backfill).
#SBATCH --mem-per-cpu=2G
# (As in explore.sbatch, add --partition, --account etc. as the site needs.)
set -euo pipefail

: "${OUT:?set OUT to the directory of the shard files}"
TORPL=${TORPL:-torpl}
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}

shopt -s nullglob
shards=("$OUT"/shard-*.jsonl)
if [ ${#shards[@]} -eq 0 ]; then
  echo "merge.sbatch: no shard files ($OUT/shard-*.jsonl)" >&2
  exit 2
fi
echo "merge.sbatch: merging ${#shards[@]} shard file(s) of $OUT"
# Temporary names, renamed on success: merged.json exists only if the merge
# succeeded.
trap 'rm -f "$OUT/.merged.json.$$" "$OUT/.merged.txt.$$"' EXIT
"$TORPL" explore merge "${shards[@]}" --format json >"$OUT/.merged.json.$$"
NO_COLOR=1 "$TORPL" explore merge "${shards[@]}" --format human >"$OUT/.merged.txt.$$"
mv -f "$OUT/.merged.txt.$$" "$OUT/merged.txt"
mv -f "$OUT/.merged.json.$$" "$OUT/merged.json"
echo "merge.sbatch: wrote $OUT/merged.json and $OUT/merged.txt"
