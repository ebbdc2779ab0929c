#!/usr/bin/env bash
# tools/local-slurm.sh runs a real single-node Slurm cluster: a job array runs every task, a task
# requeued while it runs runs again, and stop ends the daemons and removes the folder.
# The cluster lives in a fresh temporary folder and is always stopped on exit. Every wait is bounded.
# Usage: bash tests/cli/local_slurm.sh WHITTED_BINARY SOURCE_DIR (the binary is not used).
# shellcheck disable=SC2317  # functions called through wait_until and trap
set -u
root="${2:?usage: local_slurm.sh WHITTED_BINARY SOURCE_DIR}"
script="$root/tools/local-slurm.sh"

# shellcheck source=tests/cli/slurm_cluster.bash
. "$root/tests/cli/slurm_cluster.bash"
runs() { if [ -f "$tmp/out/runs.$1" ]; then wc -l <"$tmp/out/runs.$1"; else echo 0; fi; }
job_gone() { [ -z "$(timeout 15 squeue -h -j "$1" -o %i 2>/dev/null)" ]; }
t_start=$SECONDS

# ---- start (installs slurm-wlm and munge when missing), twice: start is idempotent ----
env_lines="$(timeout 400 bash "$script" start)" || fail "local-slurm.sh start exited $?"
eval "$env_lines"
[ "${SLURM_CONF:-}" = "$WHITTED_SLURM_DIR/slurm.conf" ] || fail "start printed no SLURM_CONF in the folder: $env_lines"
again="$(timeout 60 bash "$script" start 2>/dev/null)" || fail "a second start exited $?"
[ "$again" = "$env_lines" ] || fail "a second start printed something else: $again"
[ "$(timeout 30 bash "$script" env)" = "$env_lines" ] || fail "env differs from start's lines"
timeout 30 bash "$script" status >"$tmp/status.txt" || { cat "$tmp/status.txt"; fail "status exited non-zero on a running cluster"; }
grep -q "idle" "$tmp/status.txt" || { cat "$tmp/status.txt"; fail "status does not show the node idle"; }
echo "cluster up after $((SECONDS - t_start)) s"

# ---- a job array: every task runs once ----
# Each run of a task appends a line (its restart count) to runs.TASK. Task 1 of the second array
# sleeps on its first run, so that it can be requeued while it runs.
cat >"$tmp/task.sh" <<EOF
#!/bin/bash
echo "\${SLURM_RESTART_COUNT:-0}" >>"$tmp/out/runs.\${SLURM_ARRAY_JOB_ID}.\${SLURM_ARRAY_TASK_ID}"
if [ "\${SLEEP_TASK:-}" = "\${SLURM_ARRAY_TASK_ID}" ] && [ "\${SLURM_RESTART_COUNT:-0}" -eq 0 ]; then
  sleep 120
fi
EOF
t0=$SECONDS
array="$(timeout 30 sbatch --parsable --array=0-3 --requeue -o "$tmp/out/slurm-%A_%a.out" "$tmp/task.sh")" \
  || fail "sbatch of the array failed"
array="${array%%;*}"
all_ran() { local t; for t in 0 1 2 3; do [ "$(runs "$array.$t")" -ge 1 ] || return 1; done; }
wait_until 60 "the 4 tasks of array $array" all_ran
wait_until 30 "array $array to leave the queue" job_gone "$array"
for t in 0 1 2 3; do
  [ "$(runs "$array.$t")" -eq 1 ] || fail "task $t of array $array ran $(runs "$array.$t") times, want 1"
done
jobcomp_done() { [ "$(grep "ArrayJobId=$array " "$WHITTED_SLURM_DIR/jobcomp.txt" | grep -c "JobState=COMPLETED")" -eq 4 ]; }
wait_until 10 "4 COMPLETED lines of array $array in jobcomp.txt" jobcomp_done
echo "array of 4 tasks done in $((SECONDS - t0)) s"

# ---- scontrol requeue of a running task: it runs again ----
t0=$SECONDS
job="$(SLEEP_TASK=1 timeout 30 sbatch --parsable --array=0-1 --requeue -o "$tmp/out/slurm-%A_%a.out" "$tmp/task.sh")" \
  || fail "sbatch of the requeue array failed"
job="${job%%;*}"
first_run() { [ "$(runs "$job.1")" -ge 1 ] && timeout 15 squeue -h -j "${job}_1" -t RUNNING -o %i | grep -q .; }
wait_until 60 "task ${job}_1 to run" first_run
timeout 30 scontrol requeue "${job}_1" || fail "scontrol requeue ${job}_1 failed"
second_run() { [ "$(runs "$job.1")" -ge 2 ]; }
# A requeued task may start again only after the credential's lifetime (cred_expire, 10 s here).
wait_until 60 "requeued task ${job}_1 to run again" second_run
wait_until 30 "array $job to leave the queue" job_gone "$job"
[ "$(runs "$job.0")" -eq 1 ] || fail "task 0 of array $job ran $(runs "$job.0") times, want 1"
[ "$(runs "$job.1")" -eq 2 ] || fail "requeued task 1 ran $(runs "$job.1") times, want 2"
[ "$(tail -n 1 "$tmp/out/runs.$job.1")" = "1" ] || fail "the second run's SLURM_RESTART_COUNT is $(tail -n 1 "$tmp/out/runs.$job.1"), want 1"
echo "requeued task ran again; array done in $((SECONDS - t0)) s"

# ---- stop: the daemons end and the folder goes ----
pids=""
for f in "$WHITTED_SLURM_DIR/run/slurmd.pid" "$WHITTED_SLURM_DIR/run/slurmctld.pid" "$WHITTED_SLURM_DIR/munge/munged.pid"; do
  [ -s "$f" ] || fail "no pid file $f"
  pids="$pids $(tr -dc 0-9 <"$f")"
done
timeout 90 bash "$script" stop 2>"$tmp/stop.txt" || { cat "$tmp/stop.txt"; fail "stop exited non-zero"; }
[ ! -e "$WHITTED_SLURM_DIR" ] || fail "stop left $WHITTED_SLURM_DIR"
for p in $pids; do
  kill -0 "$p" 2>/dev/null && fail "daemon pid $p still runs after stop"
done
[ "$(bash "$script" status >/dev/null 2>&1; echo $?)" -eq 3 ] || fail "status after stop does not exit 3"
echo "ok: local Slurm cluster ran an array and a requeue (${SECONDS} s in all)"
exit 0
