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
# Costs: 48 samples of at least 60 ms sleep + some compute on 2 ranks: about 2 s per run.
knobs=(--sleep-ms 60 --cost-ms 5 --retry-every 5 --fail-every 11 --checkpoint-every 4 --progress-seconds 0.5)

fail() { echo "FAIL: $*" >&2; exit 1; }

# JSON field of `softdeca sweep-status FILE` (empty if the file is not readable yet).
status_field() { "$softdeca" sweep-status "$1" 2>/dev/null | sed -n "s/.*\"$2\":\([0-9]*\).*/\1/p"; }

# Wait (up to ~30 s) until FILE has at least N rows done or failed.
wait_rows() {
  local file=$1 n=$2 d f
  for _ in $(seq 1 300); do
    d=$(status_field "$file" done)
    f=$(status_field "$file" failed)
    if [ -n "$d" ] && [ $((d + f)) -ge "$n" ]; then return 0; fi
    sleep 0.1
  done
  fail "$file never reached $n finished rows"
}

reference() {
  mpirun -n 2 "$analytic" "$spec" --out "$work/ref.h5" "${knobs[@]}" || fail "reference run failed"
}
