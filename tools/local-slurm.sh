#!/usr/bin/env bash
# A single-node Slurm cluster on this machine, for the render farm's tests and for trying the
# farm by hand. No systemd is needed: munged, slurmctld and slurmd are started directly.
#
#   tools/local-slurm.sh start    install slurm-wlm and munge if missing, start the daemons, wait
#                                 until the node is idle, then print the lines to eval:
#                                   eval "$(tools/local-slurm.sh start)"
#   tools/local-slurm.sh env      print those lines again (export SLURM_CONF=...)
#   tools/local-slurm.sh status   report the daemons, the node and the queue
#                                 (exit 0 when all three daemons run, 3 when none does, 1 otherwise)
#   tools/local-slurm.sh stop     cancel the jobs, stop the daemons by their pid files, remove the folder
#
# Everything lives in one folder, WHITTED_SLURM_DIR (default ${TMPDIR:-/tmp}/whitted-slurm-UID):
# slurm.conf, state, spool, pid and log files, and munged's own key, socket, pid, seed and log.
# Clusters in different folders therefore do not share a daemon, a socket or a key; each picks
# its own ports (below). Nothing is written to /etc/slurm or /etc/munge, and no daemon is ever
# stopped by name: only the pid in its pid file, after checking that the process is the one this
# folder started.
#
# Settings (environment):
#   WHITTED_SLURM_DIR         the folder (must be reachable by the munge user: not under a 0700 folder)
#   WHITTED_SLURM_CTLD_PORT   SlurmctldPort; WHITTED_SLURM_SLURMD_PORT  SlurmdPort. Unset, the
#                             script takes the first free pair from a base derived from the folder's
#                             name, in 17000-18999, away from a system cluster's 6817/6818.
#   WHITTED_SLURM_PARTITION   the partition's name (default: local)
#   WHITTED_SLURM_CRED_EXPIRE credential lifetime in s (default 10); a requeued job waits this long
#                             plus 1 s before it starts again (Slurm's default is 120)
#   WHITTED_SLURM_GPUS        number of GPUs to declare as gres; default: count of /dev/nvidia[0-9]*
#   WHITTED_SLURM_TIMEOUT     seconds to wait for each daemon and for the idle node (default 60)
set -uo pipefail

prog="local-slurm"
die() { echo "$prog: error: $*" >&2; exit 1; }
note() { echo "$prog: $*" >&2; }

dir="${WHITTED_SLURM_DIR:-${TMPDIR:-/tmp}/whitted-slurm-$(id -u)}"
case "$dir" in /*) ;; *) dir="$(pwd)/$dir" ;; esac
dir="${dir%/}"
if [ -z "$dir" ] || [ "$dir" = "/" ]; then die "WHITTED_SLURM_DIR must not be /"; fi
conf="$dir/slurm.conf"
mdir="$dir/munge"
msock="$mdir/munge.socket"
marker="$dir/.whitted-slurm"        # present only in folders this script made: stop removes only those
partition="${WHITTED_SLURM_PARTITION:-local}"
timeout="${WHITTED_SLURM_TIMEOUT:-60}"
cred_expire="${WHITTED_SLURM_CRED_EXPIRE:-10}"
host="$(hostname -s)"
export SLURM_CONF="$conf"

# ---- processes -------------------------------------------------------------------------------

# pid_of NAME: the pid in NAME's pid file when that process runs and is ours (its command line names
# this folder); empty otherwise. A stale file, or a pid reused by another program, gives nothing.
pid_of() {
  local f pid
  case "$1" in
    munged) f="$mdir/munged.pid" ;;
    *) f="$dir/run/$1.pid" ;;
  esac
  [ -r "$f" ] || return 0
  pid="$(tr -dc 0-9 <"$f")"
  [ -n "$pid" ] && [ -r "/proc/$pid/cmdline" ] || return 0
  [ "$(cat "/proc/$pid/comm" 2>/dev/null)" = "$1" ] || return 0
  tr '\0' ' ' <"/proc/$pid/cmdline" | grep -qF -- "$dir/" || return 0
  echo "$pid"
}

# wait_for SECONDS COMMAND...: poll COMMAND every 0.2 s until it succeeds; 1 on timeout.
wait_for() {
  local limit=$(( $1 * 5 )) i=0; shift
  until "$@" >/dev/null 2>&1; do
    i=$((i + 1)); [ "$i" -ge "$limit" ] && return 1
    sleep 0.2
  done
}

# fail_with_log LOG MESSAGE [MORE_LOGS...]: the one-line error, then the logs' tails for the reason.
fail_with_log() {
  local log="$1" msg="$2" f; shift 2
  echo "$prog: error: $msg (log: $log; \"$0 stop\" ends what did start)" >&2
  for f in "$log" "$@"; do
    [ -s "$f" ] || continue
    echo "---- last lines of $f ----" >&2
    tail -n 15 "$f" >&2
  done
  exit 1
}

# Slurm's and munge's clients, bounded: a daemon that hangs must not hang this script.
cli() { timeout 15 "$@"; }
not_alive() { ! kill -0 "$1" 2>/dev/null; }

# A step that outlived its slurmd (slurmstepd, reparented to init) is ours when its working folder
# or an open file (slurmd's log) lies in this folder. Its environment cannot tell: slurmstepd
# writes its process title over it.
stray_steps() {
  local p l
  for p in /proc/[0-9]*; do
    [ "$(cat "$p/comm" 2>/dev/null)" = slurmstepd ] || continue
    for l in "$p/cwd" "$p"/fd/*; do
      case "$(readlink "$l" 2>/dev/null)" in
        "$dir"/*) echo "${p#/proc/}"; break ;;
      esac
    done
  done
}
descendants() {  # descendants PID: its children, grandchildren, ...
  local kids k
  kids="$(ps -e -o pid=,ppid= | awk -v p="$1" '$2 == p { print $1 }')"
  for k in $kids; do echo "$k"; descendants "$k"; done
}

# ---- installation ----------------------------------------------------------------------------

installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }

install_packages() {
  local missing=() p
  for p in slurm-wlm slurmctld slurmd slurm-client munge; do installed "$p" || missing+=("$p"); done
  [ "${#missing[@]}" -eq 0 ] && return 0
  [ "$(id -u)" -eq 0 ] || die "slurm-wlm and munge are missing and installing them needs root"
  local log="$dir/install.log"
  note "installing slurm-wlm munge (log: $log)"
  export DEBIAN_FRONTEND=noninteractive
  local apt=(apt-get -q -o DPkg::Lock::Timeout=300 -o Dpkg::Options::=--force-confold)
  { "${apt[@]}" update && "${apt[@]}" install -y --no-install-recommends slurm-wlm munge; } \
    >"$log" 2>&1 || fail_with_log "$log" "apt-get could not install slurm-wlm munge"
  for p in slurm-wlm munge; do installed "$p" || fail_with_log "$log" "$p is still not installed"; done
}

# ---- configuration ---------------------------------------------------------------------------

port_busy() {  # port_busy PORT: something listens on PORT (IPv4 or IPv6)
  local hex; hex="$(printf '%04X' "$1")"
  awk -v h="$hex" 'NR > 1 && $4 == "0A" { n = split($2, a, ":"); if (a[n] == h) found = 1 }
                   END { exit !found }' /proc/net/tcp /proc/net/tcp6 2>/dev/null
}

choose_ports() {
  if [ -n "${WHITTED_SLURM_CTLD_PORT:-}${WHITTED_SLURM_SLURMD_PORT:-}" ]; then
    ctld_port="${WHITTED_SLURM_CTLD_PORT:-17817}"
    slurmd_port="${WHITTED_SLURM_SLURMD_PORT:-$((ctld_port + 1))}"
    for p in "$ctld_port" "$slurmd_port"; do
      port_busy "$p" && die "port $p (WHITTED_SLURM_*_PORT) is in use"
    done
    return 0
  fi
  # A base from the folder's name, so that two folders seldom even try the same pair.
  local sum base i
  sum="$(printf '%s' "$dir" | cksum | cut -d' ' -f1)"
  base=$(( 17000 + (sum % 1000) * 2 ))
  for i in $(seq 0 199); do
    ctld_port=$(( 17000 + (base - 17000 + 2 * i) % 2000 ))
    slurmd_port=$((ctld_port + 1))
    port_busy "$ctld_port" || port_busy "$slurmd_port" || return 0
  done
  die "no free port pair in 17000-18999; set WHITTED_SLURM_CTLD_PORT and WHITTED_SLURM_SLURMD_PORT"
}

write_conf() {
  local cpus mem_mb gpus devices gres_line="" gres_types=""
  cpus="$(nproc)"
  # RealMemory a little below the total, so that slurmd's own count is never below it.
  mem_mb="$(awk '/^MemTotal:/ { print int($2 / 1024 * 0.95) }' /proc/meminfo)"
  gpus="${WHITTED_SLURM_GPUS:-$(find /dev -maxdepth 1 -name 'nvidia[0-9]*' 2>/dev/null | wc -l)}"
  if [ "$gpus" -gt 0 ] 2>/dev/null; then
    gres_types="GresTypes=gpu"
    gres_line=" Gres=gpu:$gpus"
    # gres.conf sits beside slurm.conf; the device files are named, so NVML is not needed.
    if [ "$gpus" -eq 1 ]; then devices=/dev/nvidia0; else devices="/dev/nvidia[0-$((gpus - 1))]"; fi
    echo "Name=gpu File=$devices" >"$dir/gres.conf"
  else
    rm -f "$dir/gres.conf"
  fi
  choose_ports
  : >"$dir/plugstack.conf"
  cat >"$conf.tmp" <<EOF
# Written by tools/local-slurm.sh for a single-node cluster in $dir; rewritten on each start
# that finds no daemon running. Not for a real cluster: see docs/farm-cluster.md.
ClusterName=whitted
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
# Our own munged. cred_expire is also how long a requeued job waits before it may start again.
AuthInfo=socket=$msock,cred_expire=$cred_expire
# No cgroups here (no systemd, no cgroup mount): track processes by their parents.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
SwitchType=switch/none
PlugStackConfig=$dir/plugstack.conf
MailProg=/bin/true
# Each task gets whole cores: two single-core tasks run side by side on two cores.
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
# The main scheduling loop every second (Slurm's default: 60 s), so that a requeued task starts as
# soon as it is eligible again, not up to a minute later. Cheap on one node.
SchedulerParameters=sched_interval=1
ReturnToService=2
JobRequeue=1
KillWait=5
MinJobAge=300
# No slurmdbd (it needs a database server): sacct has nothing, finished jobs go to one text file.
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/jobcomp.txt
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
$gres_types
# A real cluster declares GPUs the same way (Gres=gpu:N here, Name=gpu lines in gres.conf, often
# AutoDetect=nvml) on every GPU node, and the farm asks for one with --gres=gpu:1.
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb$gres_line State=UNKNOWN
PartitionName=$partition Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  mv "$conf.tmp" "$conf"
}

conf_port() { sed -n "s/^$1=//p" "$conf" 2>/dev/null; }

# ---- start -----------------------------------------------------------------------------------

make_folder() {
  if [ -e "$dir" ] || [ -L "$dir" ]; then
    if [ ! -d "$dir" ] || [ -L "$dir" ] || [ ! -O "$dir" ]; then
      die "$dir exists and is not a folder of ours"
    fi
  else
    mkdir -p "$dir" || die "cannot create $dir"
  fi
  touch "$marker"
  # Readable by all: the munge user must reach its folder, and any user may submit jobs.
  chmod 0755 "$dir"
  mkdir -p "$dir/state" "$dir/spool" "$dir/run" "$dir/log" "$mdir"
}

start_munged() {
  [ -n "$(pid_of munged)" ] && return 0
  if ! chown munge:munge "$mdir" || ! chmod 0755 "$mdir"; then die "cannot give $mdir to the munge user"; fi
  runuser -u munge -- test -x "$mdir" \
    || die "the munge user cannot reach $mdir: choose a WHITTED_SLURM_DIR outside private folders"
  if [ ! -s "$mdir/munge.key" ]; then
    runuser -u munge -- mungekey --create --keyfile="$mdir/munge.key" >/dev/null 2>&1 \
      || die "mungekey could not create $mdir/munge.key"
  fi
  # munged's own log must belong to the munge user: its early messages go to a file of ours.
  local log="$mdir/munged.log" out="$dir/log/munged.out"
  runuser -u munge -- munged --socket="$msock" --key-file="$mdir/munge.key" \
    --pid-file="$mdir/munged.pid" --log-file="$log" --seed-file="$mdir/munged.seed" \
    </dev/null >>"$out" 2>&1 || fail_with_log "$log" "munged did not start" "$out"
  wait_for "$timeout" munge_works || fail_with_log "$log" "munged does not answer on $msock" "$out"
}
munge_works() { cli munge -n -S "$msock" | cli unmunge -S "$msock" | grep -q "STATUS: *Success"; }

start_slurmctld() {
  [ -n "$(pid_of slurmctld)" ] && return 0
  local log="$dir/log/slurmctld.log"
  slurmctld -f "$conf" </dev/null >>"$log" 2>&1 \
    || fail_with_log "$log" "slurmctld did not start"
  wait_for "$timeout" ctld_up || fail_with_log "$log" "slurmctld does not answer (port $(conf_port SlurmctldPort))"
}
ctld_up() { [ -n "$(pid_of slurmctld)" ] && cli scontrol ping | grep -q "is UP"; }

slurmd_since=0   # when this run started slurmd: the node is ready once slurmd has registered since
start_slurmd() {
  [ -n "$(pid_of slurmd)" ] && return 0
  local log="$dir/log/slurmd.log"
  slurmd_since=$(( $(date +%s) - 1 ))
  slurmd -f "$conf" </dev/null >>"$log" 2>&1 \
    || fail_with_log "$log" "slurmd did not start"
  wait_for 10 pid_of_nonempty slurmd || fail_with_log "$log" "slurmd exited"
}
pid_of_nonempty() { [ -n "$(pid_of "$1")" ]; }

node_state() { cli sinfo -h -N -n "$host" -o %T 2>/dev/null | head -n 1; }
node_ready() {
  case "$(node_state)" in idle|mixed|allocated|completing) ;; *) return 1 ;; esac
  [ "$slurmd_since" -eq 0 ] && return 0
  # After a restart, the node may still show the old slurmd's state: wait for the new one's start.
  local t
  t="$(cli scontrol show node "$host" 2>/dev/null | grep -o 'SlurmdStartTime=[^ ]*' | cut -d= -f2)"
  [ -n "$t" ] && [ "$(date -d "$t" +%s 2>/dev/null || echo 0)" -ge "$slurmd_since" ]
}

print_env() {
  printf 'export SLURM_CONF=%q\n' "$conf"
  printf 'export WHITTED_SLURM_DIR=%q\n' "$dir"
}

cmd_start() {
  [ "$(id -u)" -eq 0 ] || die "start needs root: slurmd runs as root, munged as the munge user"
  make_folder
  install_packages
  if [ -z "$(pid_of munged)$(pid_of slurmctld)$(pid_of slurmd)" ]; then
    write_conf
  fi
  [ -s "$conf" ] || die "$conf is missing while a daemon of $dir runs; run stop, then start"
  start_munged
  start_slurmctld
  start_slurmd
  if ! wait_for "$timeout" node_ready; then
    fail_with_log "$dir/log/slurmd.log" "node $host is not idle after ${timeout}s (state: $(node_state))"
  fi
  note "cluster up in $dir: node $host $(node_state), partition $partition, ports $(conf_port SlurmctldPort)/$(conf_port SlurmdPort)"
  print_env
}

# ---- stop ------------------------------------------------------------------------------------

cmd_stop() {
  if [ ! -e "$dir" ]; then note "nothing to stop in $dir"; return 0; fi
  [ -f "$marker" ] || die "$dir was not made by this script; not touching it"
  local pid ok=1 jobs
  # Jobs first, while slurmctld and slurmd can still end them cleanly.
  if [ -n "$(pid_of slurmctld)" ]; then
    jobs="$(cli squeue -h -o %A 2>/dev/null | sort -u)"
    if [ -n "$jobs" ]; then
      # shellcheck disable=SC2086
      cli scancel $jobs 2>/dev/null
      wait_for 15 queue_empty || note "jobs still in the queue after 15 s; stopping anyway"
    fi
  fi
  # TERM to all three at once (each takes 1-2 s to end; the folder goes anyway), KILL after 10 s.
  local -A daemon_pid=()
  for d in slurmd slurmctld munged; do
    pid="$(pid_of "$d")"
    [ -n "$pid" ] || continue
    daemon_pid[$d]="$pid"
    kill -TERM "$pid" 2>/dev/null
  done
  for d in "${!daemon_pid[@]}"; do
    pid="${daemon_pid[$d]}"
    wait_for 10 not_alive "$pid" && continue
    kill -KILL "$pid" 2>/dev/null
    wait_for 5 not_alive "$pid" || { note "$d (pid $pid) does not stop"; ok=0; }
  done
  # Steps that outlived slurmd: end them and the job processes under them.
  for pid in $(stray_steps); do
    for k in $(descendants "$pid") "$pid"; do kill -KILL "$k" 2>/dev/null; done
  done
  [ "$ok" -eq 1 ] || die "a daemon of $dir still runs; the folder is kept"
  rm -rf "$dir" || die "cannot remove $dir"
  note "stopped; removed $dir"
}
queue_empty() { [ -z "$(cli squeue -h -o %A 2>/dev/null)" ]; }

# ---- status ----------------------------------------------------------------------------------

cmd_status() {
  local n=0 pid d
  echo "folder: $dir"
  for d in munged slurmctld slurmd; do
    pid="$(pid_of "$d")"
    if [ -n "$pid" ]; then echo "$d: running (pid $pid)"; n=$((n + 1)); else echo "$d: stopped"; fi
  done
  if [ -s "$conf" ]; then
    echo "SLURM_CONF=$conf"
    echo "ports: slurmctld $(conf_port SlurmctldPort), slurmd $(conf_port SlurmdPort)"
  fi
  if [ -n "$(pid_of slurmctld)" ]; then
    echo "node: $host $(node_state)"
    echo "jobs in queue: $(cli squeue -h -o %i 2>/dev/null | wc -l)"
  fi
  [ "$n" -eq 3 ] && return 0
  [ "$n" -eq 0 ] && return 3
  return 1
}

cmd_env() {
  [ -s "$conf" ] || die "no cluster in $dir (run: tools/local-slurm.sh start)"
  print_env
}

case "${1:-}" in
  start) cmd_start ;;
  stop) cmd_stop ;;
  status) cmd_status ;;
  env) cmd_env ;;
  *) echo "usage: $0 start|stop|status|env   (folder: \$WHITTED_SLURM_DIR, default ${TMPDIR:-/tmp}/whitted-slurm-UID)" >&2; exit 2 ;;
esac
