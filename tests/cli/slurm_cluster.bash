# Sourced by the tests that need a Slurm cluster (tests/cli/local_slurm.sh, tests/cli/farm.sh):
# with `script` set to tools/local-slurm.sh, it leaves the test in a fresh folder $tmp with its
# cluster's folder WHITTED_SLURM_DIR=$tmp/cluster (not started), an EXIT trap that stops the
# cluster and removes $tmp, `fail MESSAGE` (prints the queue and the logs, exits 1) and
# `wait_until SECONDS WHAT COMMAND...`. Not root: prints SKIP and exits 0.
# shellcheck disable=SC2317  # functions called through wait_until and trap
if [ "$(id -u)" -ne 0 ]; then
  echo "SKIP: $(basename "$0") needs root (slurmd, munged and the package install)"
  exit 0
fi

# The caller's Slurm settings (a partition, a cluster's ports, running inside a job) must not
# reach the test's cluster or its sbatch.
for v in $(compgen -e | grep -E '^(SBATCH|SLURM|SQUEUE|SINFO|SCANCEL|SCONTROL|WHITTED_SLURM)_'); do
  unset "$v"
done

# A run killed outright (SIGKILL, a ctest timeout) cannot stop its cluster: the next run does,
# for every test folder whose owning process is gone.
for old in /tmp/whitted-slurm-test.*; do
  [ -f "$old/owner" ] || continue
  owner="$(tr -dc 0-9 <"$old/owner")"
  [ -n "$owner" ] && kill -0 "$owner" 2>/dev/null && continue
  echo "note: stopping the cluster a dead run left in $old"
  WHITTED_SLURM_DIR="$old/cluster" timeout 60 bash "$script" stop >/dev/null 2>&1
  rm -rf "$old"
done

tmp="$(mktemp -d /tmp/whitted-slurm-test.XXXXXX)" || { echo "FAIL: mktemp"; exit 1; }
chmod 0755 "$tmp"   # the munge user must reach the cluster's folder inside
echo "$$" >"$tmp/owner"
export WHITTED_SLURM_DIR="$tmp/cluster"
mkdir -p "$tmp/out"

cleanup() {
  if [ -d "$WHITTED_SLURM_DIR" ]; then
    timeout 60 bash "$script" stop >/dev/null 2>&1 || echo "FAIL: cleanup: local-slurm.sh stop failed"
  fi
  rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM HUP

diagnose() {
  echo "---- squeue ----"; timeout 10 squeue 2>&1
  echo "---- sinfo ----"; timeout 10 sinfo 2>&1
  local f
  for f in "$WHITTED_SLURM_DIR"/log/slurmctld.log "$WHITTED_SLURM_DIR"/log/slurmd.log \
           "$WHITTED_SLURM_DIR"/jobcomp.txt; do
    [ -s "$f" ] && { echo "---- tail of $f ----"; tail -n 20 "$f"; }
  done
  ls -l "$tmp/out"
}
fail() { echo "FAIL: $*"; diagnose; exit 1; }

# wait_until SECONDS WHAT COMMAND...: poll COMMAND every 0.2 s; fail naming WHAT after SECONDS.
wait_until() {
  local secs="$1" what="$2" i=0; shift 2
  until "$@"; do
    i=$((i + 1))
    [ "$i" -ge $((secs * 5)) ] && fail "timed out after ${secs}s waiting for $what"
    sleep 0.2
  done
}
