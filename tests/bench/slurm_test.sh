#!/bin/bash
# A real Slurm on loopback: munged with a throw-away key, slurmctld and slurmd from a generated
# slurm.conf naming localhost, everything in a temporary folder and stopped on every exit. It
# submits `bearnav bench --slurm 4 --submit` over michigan's first place, waits for the job array
# and the merge job, and compares the merged report with a single run on this machine.
# Usage: slurm_test.sh BEARNAV_BENCH SHARED_DIR. Exit 77 (ctest: skipped) without Slurm or data.
set -euo pipefail
# Bounded in time as a whole: timeout signals the script's process group, so a hung command ends
# too and the trap below still stops the daemons, before ctest's own limit would kill the script.
if [ -z "${BEARNAV_SLURM_TEST_BOUNDED:-}" ]; then
  BEARNAV_SLURM_TEST_BOUNDED=1 exec timeout --kill-after=20 170 bash "$0" "$@"
fi
bench=$1
shared=$2
deadline=$((SECONDS + 150))

skip() { echo "SKIP: $*"; exit 77; }
for tool in munged munge slurmctld slurmd sbatch squeue sinfo scontrol; do
  command -v "$tool" > /dev/null ||
    skip "$tool not found; install the Debian packages slurm-wlm and munge to run this test"
done
[ -f "$shared/datasets/michigan/pairs.csv" ] ||
  skip "$shared/datasets/michigan not found beside the checkout; skipping test on recorded data"
[ "$(id -u)" = 0 ] || skip "slurmd must run as root to start jobs; run this test as root"

tmp=$(mktemp -d /tmp/bearnav-slurm.XXXXXX)
export SLURM_CONF=$tmp/slurm.conf
stop() {
  local status=$?
  trap - EXIT
  if [ "$status" != 0 ] && [ "$status" != 77 ]; then
    for log in "$tmp"/log/*.log "$tmp"/cluster/slurm/logs/*.out; do
      [ -f "$log" ] && { echo "--- $log"; tail -n 20 "$log"; }
    done
  fi
  timeout 10 scancel --user="$(id -un)" > /dev/null 2>&1 || true
  timeout 10 scontrol shutdown > /dev/null 2>&1 || true
  for pidfile in "$tmp/slurmctld.pid" "$tmp/slurmd.pid" "$tmp/munged.pid"; do
    [ -f "$pidfile" ] || continue
    pid=$(cat "$pidfile")
    for _ in $(seq 50); do kill -0 "$pid" 2> /dev/null || break; kill "$pid" 2> /dev/null; sleep 0.1; done
    kill -9 "$pid" 2> /dev/null || true
  done
  rm -rf "$tmp"
  exit "$status"
}
trap stop EXIT
trap 'exit 1' INT TERM

fail() { echo "FAIL: $*"; exit 1; }
wait_for() {  # wait_for WHAT COMMAND...: polls until COMMAND succeeds or the deadline passes
  local what=$1
  shift
  until "$@" > /dev/null 2>&1; do
    [ "$SECONDS" -lt "$deadline" ] || fail "timed out waiting for $what"
    sleep 0.5
  done
}
free_port() {  # a loopback port nothing listens on
  local port
  while :; do
    port=$((20000 + RANDOM % 30000))
    (exec 3<> "/dev/tcp/127.0.0.1/$port") 2> /dev/null || { echo "$port"; return; }
  done
}

mkdir -p "$tmp/log" "$tmp/state" "$tmp/spool"
head -c 1024 /dev/urandom > "$tmp/munge.key"
chmod 400 "$tmp/munge.key"
munged --force --key-file="$tmp/munge.key" --socket="$tmp/munge.sock" \
  --pid-file="$tmp/munged.pid" --log-file="$tmp/log/munged.log" --seed-file="$tmp/munged.seed"
ctld_port=$(free_port)
slurmd_port=$(free_port)
while [ "$slurmd_port" = "$ctld_port" ]; do slurmd_port=$(free_port); done
# No cgroups (a container may not delegate them): processes tracked by parent id, no task binding.
cat > "$SLURM_CONF" << EOF
ClusterName=bearnav-test
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
# Bind to the address localhost resolves to, loopback, rather than to every interface.
CommunicationParameters=NoCtldInAddrAny,NoInAddrAny
AuthType=auth/munge
AuthInfo=socket=$tmp/munge.sock
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=10 State=UP
EOF
slurmctld -f "$SLURM_CONF" -i
slurmd -f "$SLURM_CONF" -N localhost
wait_for "the node to be idle" bash -c "sinfo -h -o %T | grep -qx idle"
if command -v ss > /dev/null && ss -ltnp | grep -E '"slurm(ctld|d)"' | grep -v ' 127\.0\.0\.1:'; then
  fail "a Slurm daemon listens beyond loopback"
fi

# Michigan's first place: 66 pairs, 11 map images.
data=$tmp/michigan-p01
mkdir -p "$data"
cp "$shared/datasets/michigan/dataset.json" "$data/"
ln -s "$shared/datasets/michigan/images" "$data/images"
{ head -n 1 "$shared/datasets/michigan/pairs.csv"; grep '^images/p01/' "$shared/datasets/michigan/pairs.csv"; } > "$data/pairs.csv"
cat > "$tmp/bench.json" << 'EOF'
{"pipelines": [{"label": "orb", "config":
  {"feature": {"detector": {"name": "orb", "params": {"max_features": 500}}}}}]}
EOF

"$bench" --dataset "$data" --config "$tmp/bench.json" --out "$tmp/cluster" \
  --slurm 4 --slurm-opts "--cpus-per-task=1 --time=5" --submit
wait_for "the shards and the merge to leave the queue" bash -c '[ -z "$(squeue -h)" ]'
merge_log=$(ls "$tmp"/cluster/slurm/logs/merge-*.out 2> /dev/null || true)
[ -n "$merge_log" ] || fail "the merge job left no log"
[ "$(ls "$tmp"/cluster/slurm/logs/shard-*.out | wc -l)" = 4 ] || fail "expected 4 shard logs"
[ -f "$tmp/cluster/pairs.csv" ] || fail "the merge wrote no report; see $merge_log"
grep "merged 4 shards" "$merge_log"

"$bench" --dataset "$data" --config "$tmp/bench.json" --out "$tmp/single" --threads 1 > /dev/null

# Equal to the digit except the timing columns: the last 4 of pairs.csv, the last 3 of the summary.
same() { cmp -s <("$@" "$tmp/single/$file") <("$@" "$tmp/cluster/$file") || fail "$file differs"; }
# The summary's rows have 15 cells (17 fields between bars); the tables by place have no timings.
drop_md_timing() { awk -F'|' -v OFS='|' 'NF == 17 { NF = 13 } { print }' "$1"; }
for file in pairs.csv summary.csv summary.md breakdown.csv $(cd "$tmp/single" && ls *.png); do
  case $file in
    pairs.csv) same cut -d, -f1-16 ;;
    summary.csv) same cut -d, -f1-12 ;;
    summary.md) same drop_md_timing ;;
    *) same cat ;;
  esac
done
[ "$(wc -l < "$tmp/cluster/pairs.csv")" = 67 ] || fail "expected 66 pairs in the merged report"
echo "PASS: the merged Slurm run equals the single run ($(ls "$tmp/single" | wc -l) files compared)"
