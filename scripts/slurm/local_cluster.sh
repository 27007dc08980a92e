#!/usr/bin/env bash
# A single-node Slurm on this machine, for the tests and for trying the job
# scripts: Debian 12's slurmctld, slurmd, slurm-client and munge (Slurm
# 22.05), as root, no systemd.
#
#   dir="$(scripts/slurm/local_cluster.sh start)"   # prints the cluster's folder
#   export SLURM_CONF="$dir/slurm.conf"             # then sbatch, squeue, ...
#   scripts/slurm/local_cluster.sh stop "$dir"      # cancels its jobs, stops
#                                                   # its daemons by PID
#   scripts/slurm/local_cluster.sh install          # the packages only
#
# start installs the packages if missing (apt-get update + install, with a
# /usr/sbin/policy-rc.d that exits 101 meanwhile so that no service starts),
# then runs munged (as the munge user, a fresh key), slurmctld and slurmd
# (node "demogym0", the CPUs of `slurmd -C`, partition "debug") with their
# config, state, spool, logs and PID list in a fresh folder (mktemp -d, or
# $DEMOGYM_SLURM_DIR if set). Exits 77 when it cannot run here (not root,
# no apt-get, the install failed), 1 when a daemon does not come up (stopped
# again, its log on stderr).
set -euo pipefail
packages=(slurmctld slurmd slurm-client munge)
node=demogym0
readonly SKIP=77

say() { echo "local_cluster: $*" >&2; }
skip() { say "SKIP: $*"; exit "$SKIP"; }

# ----------------------------------------------------------------- install

install_packages() {
  local missing=() p
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -gt 0 ] || return 0
  [ "$(id -u)" -eq 0 ] || skip "installing ${missing[*]} needs root"
  command -v apt-get >/dev/null || skip "${missing[*]} missing and no apt-get"
  say "installing ${missing[*]}"
  # no service may start during the install: a policy-rc.d that says 101
  local policy=/usr/sbin/policy-rc.d saved=""
  if [ -e "$policy" ]; then
    saved="$(mktemp)"
    cp -p "$policy" "$saved"
  fi
  printf '#!/bin/sh\nexit 101\n' >"$policy"
  chmod 0755 "$policy"
  local rc=0
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
      --no-install-recommends "${missing[@]}" >&2; } || rc=$?
  if [ -n "$saved" ]; then
    cp -p "$saved" "$policy"
    rm -f "$saved"
  else
    rm -f "$policy"
  fi
  [ "$rc" -eq 0 ] || skip "apt-get could not install ${missing[*]} (exit $rc)"
}

# ------------------------------------------------------------------ start

# A TCP port on 127.0.0.1 nobody listens on, from `first` up.
free_port() {
  local port="$1"
  while (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; do port=$((port + 1)); done
  echo "$port"
}

# wait_for SECONDS DESCRIPTION COMMAND...: polls COMMAND every 0.2 s.
wait_for() {
  local seconds="$1" what="$2" i
  shift 2
  for ((i = 0; i < seconds * 5; i++)); do
    "$@" >/dev/null 2>&1 && return 0
    sleep 0.2
  done
  say "$what did not come up within $seconds s"
  return 1
}

node_idle() { [ "$(sinfo -h -n "$node" -o %T 2>/dev/null)" = idle ]; }

start_cluster() {
  [ "$(id -u)" -eq 0 ] || skip "a local Slurm runs as root (SlurmUser=root); this is uid $(id -u)"
  install_packages
  dir="${DEMOGYM_SLURM_DIR:-}"  # global: the EXIT trap reads it
  if [ -z "$dir" ]; then dir="$(mktemp -d /tmp/demogym-slurm.XXXXXX)"; fi
  mkdir -p "$dir"/{state,spool,log,munge}
  chmod 0755 "$dir"
  : >"$dir/pids"
  # on any failure from here: stop what started, show the logs
  trap 'rc=$?; if [ $rc -ne 0 ]; then tail -n 20 "$dir"/log/* >&2 || true; stop_cluster "$dir"; fi' EXIT

  # munge: a fresh key, munged as the munge user with its socket in $dir
  local socket="$dir/munge/munge.socket"
  chown munge:munge "$dir/munge"
  mungekey --create --keyfile="$dir/munge/munge.key" --force
  chown munge:munge "$dir/munge/munge.key"
  chmod 0600 "$dir/munge/munge.key"
  setpriv --reuid=munge --regid=munge --init-groups munged --foreground \
    --key-file="$dir/munge/munge.key" --socket="$socket" --pid-file="$dir/munge/munged.pid" \
    --seed-file="$dir/munge/munged.seed" --log-file="$dir/log/munged.log" \
    </dev/null >>"$dir/log/munged.out" 2>&1 &
  echo "munged $!" >>"$dir/pids"
  wait_for 10 munged bash -c "munge -n -S '$socket' | unmunge -S '$socket'"

  # slurm.conf: the node is this machine as `slurmd -C` sees it
  local cpu_line ctld_port slurmd_port
  cpu_line="$(slurmd -C | head -n 1 | sed -E "s/^NodeName=[^ ]+/NodeName=$node/")"
  ctld_port="$(free_port 6817)"
  slurmd_port="$(free_port $((ctld_port + 1)))"
  cat >"$dir/slurm.conf" <<CONF
# demogym's single-node Slurm (scripts/slurm/local_cluster.sh)
ClusterName=demogym
SlurmctldHost=localhost
SlurmUser=root
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$socket,cred_expire=5
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
SchedulerParameters=batch_sched_delay=0,sched_interval=1,sched_min_interval=0
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
$cpu_line NodeHostname=localhost NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF="$dir/slurm.conf"

  slurmctld -D -f "$SLURM_CONF" </dev/null >>"$dir/log/slurmctld.out" 2>&1 &
  echo "slurmctld $!" >>"$dir/pids"
  wait_for 20 slurmctld scontrol ping
  slurmd -D -N "$node" -f "$SLURM_CONF" </dev/null >>"$dir/log/slurmd.out" 2>&1 &
  echo "slurmd $!" >>"$dir/pids"
  wait_for 20 "node $node (idle)" node_idle
  trap - EXIT
  say "up: export SLURM_CONF=$SLURM_CONF (stop: $0 stop $dir)"
  echo "$dir"
}

# ------------------------------------------------------------------- stop

# Cancels the cluster's jobs, then stops its daemons by the PIDs start
# recorded: slurmd and slurmctld together, then munged (TERM, up to 10 s,
# then KILL; each takes about 2 s to go).
stop_cluster() {
  local dir="$1" i
  [ -f "$dir/pids" ] || { say "no $dir/pids: nothing to stop"; return 0; }
  if [ -f "$dir/slurm.conf" ] && grep -q '^slurmctld ' "$dir/pids"; then
    export SLURM_CONF="$dir/slurm.conf"
    if scontrol ping >/dev/null 2>&1; then
      scancel --quiet --full --user="$(id -un)" 2>/dev/null || true
      for ((i = 0; i < 50; i++)); do
        [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
        sleep 0.2
      done
    fi
  fi
  stop_pids "$(awk '$1 != "munged" {print $2}' "$dir/pids")"
  stop_pids "$(awk '$1 == "munged" {print $2}' "$dir/pids")"
  : >"$dir/pids"
}

# stop_pids "PID...": TERM to each, waits up to 10 s for all, KILL to the rest.
stop_pids() {
  local pids=() pid i
  for pid in $1; do kill -TERM "$pid" 2>/dev/null && pids+=("$pid"); done
  for ((i = 0; i < 100; i++)); do
    local alive=()
    for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive+=("$pid"); done
    [ ${#alive[@]} -gt 0 ] || return 0
    sleep 0.1
  done
  say "${alive[*]} ignored TERM for 10 s: KILL"
  kill -KILL "${alive[@]}" 2>/dev/null || true
}

case "${1:-}" in
  start) start_cluster ;;
  stop)
    [ $# -eq 2 ] || { say "usage: $0 stop DIR"; exit 2; }
    stop_cluster "$2"
    ;;
  install) install_packages ;;
  *)
    sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//' >&2
    exit 2
    ;;
esac
