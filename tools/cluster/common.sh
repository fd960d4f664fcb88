# shellcheck shell=bash
# Shared by the cluster scripts (sourced, not run): where the binary is and how the shards of one
# campaign are laid out. A campaign's merged outputs go to OUT (summaries, figures) and DATA
# (default OUT/data, the data files); its shards to DATA/shards/shard_<I>.

# The pcvpc_experiment binary: $PCVPC_EXPERIMENT, else build/bin/ of $PCVPC_ROOT, of the directory
# sbatch was run from ($SLURM_SUBMIT_DIR: sbatch runs a copy of the script) or of this checkout.
pcvpc_experiment_binary() {
  if [[ -n ${PCVPC_EXPERIMENT:-} ]]; then
    echo "$PCVPC_EXPERIMENT"
    return
  fi
  local here root
  here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
  for root in "${PCVPC_ROOT:-}" "${SLURM_SUBMIT_DIR:-}" "$here/../.."; do
    if [[ -n $root && -x $root/build/bin/pcvpc_experiment ]]; then
      echo "$(cd "$root" && pwd)/build/bin/pcvpc_experiment"
      return
    fi
  done
  echo "no pcvpc_experiment found: build it (./pcvpc build) or set PCVPC_EXPERIMENT" >&2
  return 1
}

# Splits "${@:2}" into OUT, DATA (from --out/--data; OUT defaults to $1) and EXTRA (every other
# argument, passed on to pcvpc_experiment). Sets SHARDS=DATA/shards. Absolute paths: the shards
# may run on other hosts of a shared file system.
split_campaign_args() {
  OUT=$1
  shift
  DATA=""
  EXTRA=()
  while (($#)); do
    case $1 in
      --out) OUT=${2:?--out needs a directory}; shift 2 ;;
      --out=*) OUT=${1#--out=}; shift ;;
      --data) DATA=${2:?--data needs a directory}; shift 2 ;;
      --data=*) DATA=${1#--data=}; shift ;;
      --shard|--shard=*) echo "the script chooses --shard itself" >&2; return 2 ;;
      *) EXTRA+=("$1"); shift ;;
    esac
  done
  [[ -n $OUT ]] || { echo "--out DIR is required (the merged summaries and figures)" >&2; return 2; }
  mkdir -p "$OUT"
  OUT=$(cd "$OUT" && pwd)
  DATA=${DATA:-$OUT/data}
  mkdir -p "$DATA"
  DATA=$(cd "$DATA" && pwd)
  SHARDS=$DATA/shards
  mkdir -p "$SHARDS"
}

# The comment block at the top of script $1 (after the #! line), as usage, and exit 2.
usage_exit() {
  awk 'NR > 1 && /^#( |$)/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$1" >&2
  exit 2
}

# A positive integer, or exit 2 naming what it is.
require_count() {
  if ! [[ $2 =~ ^[0-9]+$ ]] || (($2 < 1)); then
    echo "$1: '$2' is not a number of shards (an integer >= 1)" >&2
    exit 2
  fi
}
