# Shared helpers of the sweep shell tests. Usage: source lib.sh ANALYTIC SOFTDECA SRC WORK
analytic=$1
softdeca=$2
src=$3
work=$4
spec=$src/inputs/sweeps/tiny.toml
# Serial readers (sweep-status) look at files that MPI-IO writers hold open.
export HDF5_USE_FILE_LOCKING=FALSE
source "$src/jobs/env.sh"
rm -rf "$work"
mkdir -p "$work"
# Costs: 48 samples of at least 120 ms sleep + some compute on 2 ranks: about 3-4 s per run.
knobs=(--sleep-ms 120 --cost-ms 5 --retry-every 5 --fail-every 11 --checkpoint-every 4 --progress-seconds 0.5 --allow-failures)

fail() { echo "FAIL: $*" >&2; exit 1; }

# JSON field of `softdeca sweep-status FILE` (empty if the file is not readable yet).
status_field() { "$softdeca" sweep-status "$1" 2>/dev/null | sed -n "s/.*\"$2\":\([0-9]*\).*/\1/p"; }

# Rows of FILE with status done or failed, read with h5dump (fast: no MPI start-up).
finished_rows() {
  [ -f "$1" ] || { echo 0; return; }
  h5dump -d /samples/status -y -w 0 -o "$work/status.txt" "$1" >/dev/null 2>&1 || { echo 0; return; }
  tr -c '0-9\n' ' ' < "$work/status.txt" | tr ' ' '\n' | grep -c '^[12]$' || true
}

# Wait (up to ~30 s) until FILE has at least N rows done or failed.
wait_rows() {
  local file=$1 n=$2
  for _ in $(seq 1 600); do
    if [ "$(finished_rows "$file")" -ge "$n" ]; then return 0; fi
    sleep 0.05
  done
  fail "$file never reached $n finished rows"
}

# A --restart of FILE by the analytic sweep with SPEC that must be refused: exit 2, FILE
# byte-identical, and the message matching each extended regex PATTERN. The analytic program
# gets the options in the array restart_args too (default none).
restart_args=()
#   refused_restart SPEC FILE PATTERN...
refused_restart() {
  local spec_file=$1 file=$2 sum out rc
  shift 2
  sum=$(md5sum < "$file")
  set +e
  out=$(mpirun -n 2 "$analytic" "$spec_file" --out "$file" --restart "${restart_args[@]}" 2>&1); rc=$?
  set -e
  [ "$rc" = 2 ] || fail "restart of $file with $spec_file: exit $rc, expected 2 ($out)"
  local pattern
  for pattern in "$@"; do
    echo "$out" | grep -Eq "$pattern" || fail "the refusal does not say '$pattern': $out"
  done
  [ "$(md5sum < "$file")" = "$sum" ] || fail "$file modified by the refused restart"
}

reference() {
  mpirun -n 2 "$analytic" "$spec" --out "$work/ref.h5" "${knobs[@]}" || fail "reference run failed"
}
