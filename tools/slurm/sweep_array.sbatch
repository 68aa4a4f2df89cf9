#!/bin/bash
# A sweep as a Slurm job array of N shards, each into its own results file and journal,
# then a merge job (dependency afterany) that joins them into OUT.h5. See docs/cluster.md.
#
#   bash tools/slurm/sweep_array.sbatch CONFIG.json OUT.h5 N [sbatch options...]
#
# submits both (run it with bash, not sbatch: it calls sbatch itself) and prints their ids.
# Shard I (array task I, 1..N) writes OUT.shardIofN.h5 next to OUT.h5. Resubmitting the same
# command resumes every shard; the merge then copies what is new. The merge exits 3 and
# names the missing jobs when a shard did not finish (`vibroshear sweep CONFIG --out OUT.h5`
# then runs just those, or resubmit).
#
# Environment: VIBROSHEAR (default build/vibroshear), WAIT=1 (sbatch --wait on the merge).
#SBATCH --job-name=vibroshear-shard
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=8
#SBATCH --time=24:00:00
#SBATCH --output=%x-%A_%a.out
#SBATCH --signal=TERM@300
set -euo pipefail
config=${1:?usage: bash sweep_array.sbatch CONFIG.json OUT.h5 N [sbatch options]}
out=${2:?usage: bash sweep_array.sbatch CONFIG.json OUT.h5 N [sbatch options]}
shards=${3:?usage: bash sweep_array.sbatch CONFIG.json OUT.h5 N [sbatch options]}
vibroshear=${VIBROSHEAR:-build/vibroshear}
shard_file() { echo "${out%.h5}.shard${1}of${shards}.h5"; }

case "${VIBROSHEAR_STEP:-submit}" in
submit)
  shift 3
  script=$(readlink -f "${BASH_SOURCE[0]}")
  array=$(sbatch --parsable --array="1-$shards" --export=ALL,VIBROSHEAR_STEP=shard "$@" "$script" "$config" "$out" "$shards")
  array=${array%%;*}
  echo "shards: job array $array (1-$shards)"
  wait_flag=()
  if [ "${WAIT:-0}" = 1 ]; then wait_flag=(--wait); fi
  merge=$(sbatch --parsable "${wait_flag[@]}" --dependency="afterany:$array" --job-name=vibroshear-merge \
    --output=%x-%j.out --export=ALL,VIBROSHEAR_STEP=merge "$@" --cpus-per-task=1 "$script" "$config" "$out" "$shards") || {
    rc=$?; echo "merge job ${merge:-?} exited $rc"; exit "$rc"; }
  echo "merge: job ${merge%%;*}"
  ;;
shard)
  i=${SLURM_ARRAY_TASK_ID:?not an array task}
  export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
  echo "vibroshear shard $i/$shards on $(hostname) with ${OMP_NUM_THREADS} threads"
  exec "$vibroshear" sweep "$config" --out "$(shard_file "$i")" --shard "$i/$shards" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --progress never
  ;;
merge)
  files=()
  for i in $(seq 1 "$shards"); do
    f=$(shard_file "$i")
    # A shard that never started has no journal: left out, its jobs are reported missing.
    if [ -d "$f.journal" ]; then files+=("$f"); else echo "merge: shard $i/$shards never ran ($f.journal absent)"; fi
  done
  if [ ${#files[@]} = 0 ]; then echo "merge: no shard has run"; exit 3; fi
  exec "$vibroshear" merge "$out" "${files[@]}"
  ;;
esac
