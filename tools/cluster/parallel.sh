#!/usr/bin/env bash
# tools/cluster/parallel.sh EXPERIMENT N [--out DIR] [--data DIR] [--sshloginfile FILE]
#                           [--retries R] [--jobs-per-host J] [pcvpc_experiment options...]
# Runs the N shards of a campaign with GNU parallel (locally, or on the hosts of an
# --sshloginfile: one host per line, ":" is this machine; the hosts must see this checkout and
# DIR at the same paths), each shard retried up to R times (default 2), the job log in
# DATA/shards/joblog.txt, then merges them into DIR (default runs/EXPERIMENT). J shards run at once per host (default 1: a
# shard flies its trials on all the host's cores, or on --jobs of them). Exit code: parallel's
# when a shard failed for good, else the merge's (0, 1 when the experiment's check failed, 2 when
# the shards do not make one campaign).
set -euo pipefail
source "$(dirname "$(readlink -f "$0")")/common.sh"

(($# >= 2)) || usage_exit "$0"
EXPERIMENT=$1
N=$2
shift 2
require_count N "$N"
SSH=()
RETRIES=2
PER_HOST=1
ARGS=()
while (($#)); do
  case $1 in
    --sshloginfile) SSH=(--sshloginfile "$(readlink -f "${2:?--sshloginfile needs a file}")"); shift 2 ;;
    --retries) RETRIES=${2:?}; shift 2 ;;
    --jobs-per-host) PER_HOST=${2:?}; shift 2 ;;
    *) ARGS+=("$1"); shift ;;
  esac
done
split_campaign_args "runs/$EXPERIMENT" "${ARGS[@]}"
command -v parallel >/dev/null ||
  { echo "GNU parallel is not installed (Debian package parallel)" >&2; exit 2; }
BIN=$(pcvpc_experiment_binary)

echo "[cluster] $EXPERIMENT: $N shards with GNU parallel into $SHARDS" >&2
# -q: the command's words reach each shard as they are (no shell word splitting, here or over
# ssh); --will-cite: no citation prompt in a batch run.
parallel --will-cite -q --joblog "$SHARDS/joblog.txt" --retries "$RETRIES" --halt now,fail=1 \
  -j "$PER_HOST" "${SSH[@]}" \
  "$BIN" "$EXPERIMENT" --shard {}/"$N" --out "$SHARDS/shard_{}" "${EXTRA[@]}" \
  ::: $(seq 0 $((N - 1)))

DIRS=()
for ((i = 0; i < N; ++i)); do DIRS+=("$SHARDS/shard_$i"); done
exec "$BIN" merge "${DIRS[@]}" --out "$OUT" --data "$DATA"
