#!/usr/bin/env bash
# A sharded study on a real single-node Slurm (docs/scaling.md recipe): a 4-task job array
# runs the shards (`--shard env/env`), an `afterok` job merges them, and the merged stats.csv
# must equal the single-process run byte for byte. Installs and starts Slurm and munge from
# Debian's packages (as root), with a minimal one-node slurm.conf written below, and stops the daemons
# it started. Usage: scripts/slurm-test.sh [path/to/airship]
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=$(realpath "${1:-target/release/airship}")
[ -x "$BIN" ] || { echo "slurm-test: no airship binary at $BIN (cargo build --release -p airship-cli)"; exit 1; }
if ! command -v sbatch >/dev/null || [ ! -x /usr/sbin/munged ]; then
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi
started=()
cleanup() { for p in "${started[@]}"; do kill "$p" 2>/dev/null || true; done; [ ${#started[@]} -eq 0 ] || echo "slurm-test: stopped the daemons it started (${started[*]})"; }
trap cleanup EXIT
if ! sinfo >/dev/null 2>&1; then
  H=$(hostname -s); NC=$(nproc); MEM=$(free -m | awk '/Mem:/{print int($2*0.9)}')
  mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge
  cat > /etc/slurm/slurm.conf <<EOF2
ClusterName=local
SlurmctldHost=$H
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SwitchType=switch/none
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
NodeName=$H CPUs=$NC RealMemory=$MEM State=UNKNOWN
PartitionName=debug Nodes=$H Default=YES MaxTime=INFINITE State=UP
EOF2
  [ -f /etc/munge/munge.key ] || dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
  chown -R munge:munge /etc/munge /var/lib/munge /var/log/munge /run/munge; chmod 400 /etc/munge/munge.key
  # the daemons fork: their process ids are read from their pid files
  pgrep -x munged >/dev/null || { su -s /bin/sh munge -c /usr/sbin/munged; sleep 1; started+=("$(cat /run/munge/munged.pid)"); }
  pgrep -x slurmctld >/dev/null || { /usr/sbin/slurmctld; sleep 1; started+=("$(cat /run/slurmctld.pid)"); }
  pgrep -x slurmd >/dev/null || { /usr/sbin/slurmd; sleep 1; started+=("$(cat /run/slurmd.pid)"); }
  for _ in $(seq 1 30); do sinfo -h -o %T 2>/dev/null | grep -q idle && break; sleep 1; done
fi
sinfo -h -o %T | grep -q idle || { echo "slurm-test: the node did not come up idle"; sinfo; exit 1; }

D=$(mktemp -d /tmp/airship-slurm.XXXXXX)
python3 - "$D" <<'PY'
import json, sys
v = json.load(open("scenarios/paper_uq.json"))
v["simulation"]["t_final_s"] = 4.0
v["uq"]["samples"] = 32
json.dump(v, open(sys.argv[1] + "/study.json", "w"))
PY
"$BIN" uq "$D/study.json" --quiet --out "$D/single"
jid=$(sbatch --parsable --array=0-3 --output="$D/task-%a.out" --wrap "$BIN uq $D/study.json --quiet --threads 1 --shard env/env --out $D/parts")
timeout 300 sbatch --parsable --wait --dependency=afterok:"$jid" --output="$D/merge.out" --wrap "$BIN merge $D/parts/shard-0-of-4.shard $D/parts/shard-1-of-4.shard $D/parts/shard-2-of-4.shard $D/parts/shard-3-of-4.shard --quiet --out $D/merged" >/dev/null
cmp "$D/single/stats.csv" "$D/merged/stats.csv"
cmp "$D/single/samples.csv" "$D/merged/samples.csv"
echo "slurm-test: 4-task job array + afterok merge on Slurm $(sinfo -V | awk '{print $2}') reproduces the single run byte for byte ($D)"
