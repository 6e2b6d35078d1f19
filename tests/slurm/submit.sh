#!/bin/sh
# Submits a herd batch to Slurm: one job-array task per shard, then a merge job that runs
# only if every shard succeeded. Results land in OUT (shared storage seen by every node).
#
#   tests/slurm/submit.sh BATCH.toml OUT SHARDS [extra sbatch options...]
#
# Environment: HERD = the herd binary (default: `herd` on PATH); CPUS = cores per shard
# (default 1, passed to --cpus-per-task and to `herd batch -j`).
# Prints "<array job id> <merge job id>". Plain sbatch --array, --dependency=afterok and
# SLURM_ARRAY_TASK_ID only, so it works on Slurm 21.08 to 24.x.
set -eu
if [ "$#" -lt 3 ]; then
  echo "usage: $0 BATCH.toml OUT SHARDS [sbatch options...]" >&2
  exit 2
fi
batch=$(realpath "$1"); out=$2; shards=$3; shift 3
mkdir -p "$out/slurm"
out=$(realpath "$out")
herd=${HERD:-herd}
cpus=${CPUS:-1}

array=$(sbatch --parsable --job-name=herd-shard --array=0-$((shards - 1)) --cpus-per-task="$cpus" \
  --output="$out/slurm/shard-%A_%a.out" "$@" <<SCRIPT
#!/bin/sh
exec "$herd" batch "$batch" --shard "\$SLURM_ARRAY_TASK_ID/$shards" -j "$cpus" -o "$out"
SCRIPT
)
array=${array%%;*}

merge=$(sbatch --parsable --job-name=herd-merge --dependency=afterok:"$array" \
  --output="$out/slurm/merge-%j.out" "$@" <<SCRIPT
#!/bin/sh
exec "$herd" batch "$batch" --merge -o "$out"
SCRIPT
)
merge=${merge%%;*}
echo "$array $merge"
