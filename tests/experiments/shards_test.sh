#!/usr/bin/env bash
# Campaign shards end to end (pcvpc_experiment --shard I/N, merge, tools/cluster/).
#   shards_test.sh reference|merge|errors|parallel|slurm SOURCE_DIR BINARY_DIR
# Two reduced campaigns: a randomised one (success-rate --quick --trials 2: 4 randomised trials)
# and a deterministic one (gate-reach --quick: the five Table I flights). `reference` runs both
# without shards (the fixture the others compare against); the others rebuild them from shards —
# merged by hand, by tools/cluster/parallel.sh (locally and through an --sshloginfile holding only
# ":", this machine without ssh) and by tools/cluster/slurm.sbatch with the array variables set as
# Slurm sets them — and require summary.json's rows, summary.md's table and a figure's data to be
# byte-identical to the reference. `errors`: a missing or duplicated shard, shards of another
# campaign or experiment, and bad --shard values are refused with the trials, directories or
# option named (exit code 2).
set -euo pipefail
MODE=$1
SRC=$2
BUILD=$3
BIN=$BUILD/bin/pcvpc_experiment
W=$BUILD/tests/shards
RAND=(success-rate --quick --trials 2)
DET=(gate-reach --quick)

fail() { echo "FAIL: $*" >&2; exit 1; }

# What must not depend on how the campaign was run: summary.json from its rows on, summary.md
# without its wall-time line, and the data of one figure.
same_results() {  # ref_dir got_dir figure_data
  local ref=$1 got=$2
  [[ -f $got/summary.json ]] || fail "$got/summary.json missing"
  cmp <(sed 's/^.*"rows": \[/"rows": [/' "$ref/summary.json") \
      <(sed 's/^.*"rows": \[/"rows": [/' "$got/summary.json") ||
    fail "summary.json rows of $got differ from $ref"
  grep -q '"successes"' "$got/summary.json" || fail "$got/summary.json has no rows"
  cmp <(grep -v '^Wall time' "$ref/summary.md") <(grep -v '^Wall time' "$got/summary.md") ||
    fail "summary.md of $got differs from $ref"
  cmp "$ref/data/$3" "$got/data/$3" || fail "figure data $3 of $got differs from $ref"
  echo "ok: $got matches $ref"
}

# Runs `pcvpc_experiment ARGS...`, expecting exit code 2 and stderr matching every pattern after --.
expect_refused() {
  local args=() pats=()
  while [[ $1 != -- ]]; do args+=("$1"); shift; done
  shift
  pats=("$@")
  local rc=0
  "$BIN" "${args[@]}" > "$W/refused.out" 2> "$W/refused.err" || rc=$?
  ((rc == 2)) || fail "'${args[*]}' exited $rc, not 2: $(cat "$W/refused.err")"
  for p in "${pats[@]}"; do
    grep -qF -- "$p" "$W/refused.err" || fail "'${args[*]}': no '$p' in: $(cat "$W/refused.err")"
  done
  echo "ok: refused '${args[*]}': $(head -c 300 "$W/refused.err")"
}

shards() {  # dir N campaign...
  local dir=$1 n=$2
  shift 2
  mkdir -p "$dir"
  for ((i = 0; i < n; ++i)); do
    "$BIN" "$@" --shard "$i/$n" --out "$dir/shard_$i" --jobs 2 2>> "$dir/stderr.txt" ||
      fail "shard $i/$n of $*"
  done
}

case $MODE in
  reference)
    rm -rf "$W" && mkdir -p "$W"
    "$BIN" "${RAND[@]}" --out "$W/ref_rand" --jobs 2 2> "$W/ref_rand.err" || [[ $? == 1 ]] ||
      fail "unsharded ${RAND[*]}: $(tail -3 "$W/ref_rand.err")"
    "$BIN" "${DET[@]}" --out "$W/ref_det" --jobs 2 2> "$W/ref_det.err" ||
      fail "unsharded ${DET[*]}: $(tail -3 "$W/ref_det.err")"
    ;;
  merge)
    d=$W/merge && rm -rf "$d" && mkdir -p "$d"
    shards "$d/rand" 3 "${RAND[@]}"
    shards "$d/det" 3 "${DET[@]}"
    [[ ! -e $d/det/shard_0/summary.json ]] || fail "a shard wrote a summary"
    [[ -f $d/det/shard_2/trials/000002.trial ]] || fail "shard 2/3 does not hold trial 2"
    for c in rand det; do
      "$BIN" merge "$d/$c"/shard_{0,1,2} --out "$d/$c/merged" 2>> "$d/stderr.txt" ||
        [[ $? == 1 ]] || fail "merge of $c"
    done
    same_results "$W/ref_rand" "$d/rand/merged" features_v8_with.dat
    same_results "$W/ref_det" "$d/det/merged" track_start3.dat
    ;;
  errors)
    d=$W/errors && rm -rf "$d" && mkdir -p "$d"
    shards "$d/det" 3 "${DET[@]}"
    expect_refused merge "$d/det/shard_0" "$d/det/shard_2" --out "$d/x" -- \
      "trials 1, 4" "missing" "shard 1/3"
    cp -r "$d/det/shard_1" "$d/det/shard_1_again"
    expect_refused merge "$d/det"/shard_{0,1,2} "$d/det/shard_1_again" --out "$d/x" -- \
      "trials 1, 4" "more than once" "$d/det/shard_1/" "$d/det/shard_1_again/"
    "$BIN" "${DET[@]}" --seed 2 --shard 1/3 --out "$d/seed2" --jobs 2 2>> "$d/stderr.txt"
    expect_refused merge "$d/det/shard_0" "$d/seed2" "$d/det/shard_2" --out "$d/x" -- \
      "different gate-reach campaigns" "$d/seed2"
    "$BIN" "${RAND[@]}" --shard 1/3 --out "$d/other" --jobs 2 2>> "$d/stderr.txt"
    expect_refused merge "$d/det/shard_0" "$d/other" --out "$d/x" -- "different experiments"
    for bad in 3/3 0/0 -1/2 a/b 2 1/2/3 "1/ 2"; do
      expect_refused "${DET[@]}" --shard "$bad" --out "$d/x" -- "--shard" "0 <= I < N"
    done
    [[ ! -e $d/x/summary.json ]] || fail "a refused run wrote a summary"
    ;;
  parallel)
    d=$W/parallel && rm -rf "$d" && mkdir -p "$d"
    export PCVPC_EXPERIMENT=$BIN
    "$SRC/tools/cluster/parallel.sh" "${DET[0]}" 2 --out "$d/local" "${DET[@]:1}" --jobs 2 \
      2> "$d/local.err" || fail "parallel.sh locally: $(tail -5 "$d/local.err")"
    same_results "$W/ref_det" "$d/local" track_start3.dat
    [[ $(grep -c . "$d/local/data/shards/joblog.txt") == 3 ]] ||
      fail "joblog: not a header and two shards: $(cat "$d/local/data/shards/joblog.txt")"
    echo ":" > "$d/sshloginfile"
    "$SRC/tools/cluster/parallel.sh" "${DET[0]}" 3 --sshloginfile "$d/sshloginfile" \
      --out "$d/ssh" "${DET[@]:1}" --jobs 2 2> "$d/ssh.err" ||
      fail "parallel.sh --sshloginfile: $(tail -5 "$d/ssh.err")"
    same_results "$W/ref_det" "$d/ssh" track_start3.dat
    ;;
  slurm)
    d=$W/slurm && rm -rf "$d" && mkdir -p "$d"
    export PCVPC_EXPERIMENT=$BIN
    for i in 0 1 2; do
      SLURM_ARRAY_TASK_ID=$i SLURM_ARRAY_TASK_COUNT=3 SLURM_CPUS_PER_TASK=2 \
        bash "$SRC/tools/cluster/slurm.sbatch" "${RAND[0]}" --out "$d/out" "${RAND[@]:1}" \
        2>> "$d/tasks.err" || fail "slurm.sbatch task $i: $(tail -5 "$d/tasks.err")"
    done
    n_dirs=("$d/out/data/shards"/shard_*)
    ((${#n_dirs[@]} == 3)) || fail "not three shard directories: ${n_dirs[*]}"
    bash "$SRC/tools/cluster/slurm_merge.sh" --out "$d/out" 2> "$d/merge.err" || [[ $? == 1 ]] ||
      fail "slurm_merge.sh: $(tail -5 "$d/merge.err")"
    same_results "$W/ref_rand" "$d/out" features_v8_with.dat
    ;;
  *) fail "unknown mode $MODE" ;;
esac
