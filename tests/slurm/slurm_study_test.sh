#!/bin/bash
# SPDX-License-Identifier: GPL-3.0-or-later
# Proves config/slurm/study-array.sbatch on a real Slurm: starts a single-node Slurm (controller and
# node daemon, ports, state and spool folders of its own; as root, with munge), submits a study as a
# 3-task array job, merges the shards and compares the result with the same study run unsharded
# (runs.csv without its timing columns). Needs slurm-wlm and munge (apt-get install slurm-wlm munge).
#
#   bash tests/slurm/slurm_study_test.sh [BUILD_DIR]      (default: build)
#
# Exit 0: the array job's merged result equals the unsharded study; 1: it does not (or a step of
# ours failed); 2: skipped, the machine cannot run Slurm (tools missing, not root, daemons down).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
cli="$build/bin/morepucks-cli"
for tool in slurmctld slurmd sbatch sinfo munged; do
  command -v "$tool" > /dev/null || { echo "slurm_study_test: $tool missing (apt-get install slurm-wlm munge)"; exit 2; }
done
[ "$(id -u)" = 0 ] || { echo "slurm_study_test: run as root (SlurmUser=root)"; exit 2; }
work="$(mktemp -d /tmp/morepucks-slurm.XXXXXX)"
host="$(hostname -s)"
port=$((20000 + RANDOM % 20000))
mkdir -p "$work/state" "$work/spool" "$work/out"
cat > "$work/slurm.conf" <<CONF
ClusterName=morepucks-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$work/slurm.conf"
started_munge=0
ok=0
cleanup() {  # stop the daemons (and wait for them), then the munge daemon we started, then tidy up
  local pids=()
  for f in "$work/slurmd.pid" "$work/slurmctld.pid"; do
    [ -f "$f" ] && pids+=("$(cat "$f")")
  done
  for pid in "${pids[@]}"; do kill "$pid" 2> /dev/null || true; done
  pkill -f "$work/slurm.conf" 2> /dev/null || true  # a daemon that never wrote its pid file
  for pid in "${pids[@]}"; do
    for _ in $(seq 1 100); do kill -0 "$pid" 2> /dev/null || break; sleep 0.1; done
  done
  if [ "$started_munge" = 1 ]; then
    pkill -x munged || true
    for _ in $(seq 1 100); do pgrep -x munged > /dev/null || break; sleep 0.1; done
  fi
  if [ "$ok" = 1 ]; then rm -rf "$work"; fi
}
trap cleanup EXIT
if ! pgrep -x munged > /dev/null; then
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  [ -f /etc/munge/munge.key ] || { mkdir -p /etc/munge; dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2> /dev/null; }
  chmod 700 /etc/munge /var/lib/munge /var/log/munge
  chmod 400 /etc/munge/munge.key
  munged --force
  started_munge=1
fi
for _ in $(seq 1 100); do  # munge answers before a Slurm daemon asks it
  munge -n 2> /dev/null | unmunge > /dev/null 2>&1 && break
  sleep 0.1
done
slurmctld -f "$SLURM_CONF" || { echo "slurm_study_test: SKIPPED: slurmctld does not start"; exit 2; }
slurmd -f "$SLURM_CONF" || { echo "slurm_study_test: SKIPPED: slurmd does not start"; exit 2; }
for _ in $(seq 1 120); do  # wait for the node to come up (a deadline only a hang reaches)
  state="$(sinfo -h -o %T 2> /dev/null || true)"
  [ "$state" = idle ] && break
  sleep 0.5
done
if [ "$state" != idle ]; then  # the machine cannot run a Slurm node: nothing of ours was tested
  echo "slurm_study_test: SKIPPED: the Slurm node never became idle ($state)"
  tail -n 5 "$work"/*.log || true
  exit 2
fi

study=(--scenario "$root/config/scenarios/formation.json" --seeds 6 --set '/duration_s=[10,20]')
cd "$work/out"
MOREPUCKS_CLI="$cli" sbatch --wait --array=1-3 "$root/config/slurm/study-array.sbatch" "$work/out" "${study[@]}"
"$cli" study merge "$work/out"/shard-* --out "$work/out/merged"
"$cli" study "${study[@]}" --no-progress --jobs 2 --out "$work/out/whole" > /dev/null
untimed() {  # runs.csv without wall_time_s and real_time_factor
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "wall_time_s" || $i == "real_time_factor") skip[i] = 1 }
           { line = ""; for (i = 1; i <= NF; i++) if (!(i in skip)) line = line $i ","; print line }' "$1"
}
if diff <(untimed "$work/out/merged/runs.csv") <(untimed "$work/out/whole/runs.csv") > "$work/diff.txt"; then
  echo "slurm_study_test: OK: $(($(wc -l < "$work/out/merged/runs.csv") - 1)) runs in 3 array tasks, merged = unsharded"
  ok=1
else
  echo "slurm_study_test: FAILED: merged and unsharded runs.csv differ ($work/diff.txt)"
  exit 1
fi
