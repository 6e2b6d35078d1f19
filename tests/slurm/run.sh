#!/usr/bin/env bash
# A real test of `herd batch` on a real (one-node, localhost) Slurm cluster, plus the checks
# of the `herd` binary that need processes: a batch member run alone with `herd run` gives
# the same bytes, a SIGKILLed `herd batch` resumes to the same batch.csv, a broken batch
# file exits with status 2.
#
# Installs Debian's slurm-wlm (and munge) if missing, starts munged, slurmctld and slurmd as
# children in a temporary folder (non-default ports), submits the shards of a small sweep as
# a job array plus a dependent merge job (tests/slurm/submit.sh, the script of
# docs/cluster.md), and compares the merged batch.csv with a plain local `herd batch`
# (ignoring the wall-time column). Skips the Slurm part only if the package cannot be
# installed. Runs as root (the cluster's SlurmUser). See ../shared/docs/SLURM.md.
#
#   tests/slurm/run.sh            (HERD=path/to/herd to use a given binary)
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$(pwd)
t0=$(date +%s)
say() { printf '[slurm-test t+%ss] %s\n' "$(( $(date +%s) - t0 ))" "$*"; }
fail() { say "FAIL: $*"; exit 1; }

if [ -z "${HERD:-}" ]; then
  say "building herd (release)"
  cargo build --release --quiet --bin herd
  HERD=$repo/target/release/herd
fi
HERD=$(realpath "$HERD")
export HERD

work=$(mktemp -d /tmp/herd-slurm.XXXXXX)
pids=()
cleanup() {
  local rc=$?
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  if [ "$rc" -ne 0 ] && [ -d "$work/log" ]; then
    for f in "$work"/log/*.log "$work"/shared/out/slurm/*.out; do
      [ -f "$f" ] && { echo "--- $f (tail)"; tail -n 15 "$f"; }
    done
  fi
  rm -rf "$work"
  exit "$rc"
}
trap cleanup EXIT

# The sweep: 2 stiffnesses x 2 seeds of a 3 s version of the paper scenario.
shared=$work/shared
mkdir -p "$shared"
{ cat scenarios/paper.toml; printf '\n[sim]\nt_max_s = 3.0\n'; } >"$shared/short.toml"
cat >"$shared/sweep.toml" <<'TOML'
name = "slurm-test"
base = "short.toml"
seeds = [1, 2]
[sweep]
"leaders.stiffness" = [150.0, 250.0]
TOML
strip_wall() { sed -E 's/,[^,]*$//' "$1"; }

say "local batch"
"$HERD" batch "$shared/sweep.toml" -j 2 -o "$work/local" >/dev/null
[ "$(wc -l <"$work/local/batch.csv")" -eq 5 ] || fail "local batch.csv should have 4 runs"

say "herd run of a batch member gives the same bytes"
id=$(sed -n 2p "$work/local/batch.csv" | cut -d, -f1)
"$HERD" run "$work/local/runs/$id/scenario.toml" -o "$work/alone" >/dev/null
for f in "$work/local/runs/$id"/*; do
  name=$(basename "$f")
  if [ "$name" = summary.json ]; then
    diff <(grep -v wall_time_s "$f") <(grep -v wall_time_s "$work/alone/$name") >/dev/null || fail "$name differs"
  else
    cmp -s "$f" "$work/alone/$name" || fail "$name differs between the batch member and herd run"
  fi
done
[ "$(ls "$work/alone" | wc -l)" -eq "$(ls "$work/local/runs/$id" | wc -l)" ] || fail "different file sets"

say "SIGKILL during herd batch, then resume"
cat >"$shared/kill.toml" <<'TOML'
base = "short.toml"
seeds = [1, 2, 3, 4]
[sweep]
"leaders.stiffness" = [150.0, 200.0, 250.0]
TOML
"$HERD" batch "$shared/kill.toml" -j 1 -o "$work/killed" >/dev/null &
victim=$!
pids+=("$victim")
for _ in $(seq 1 3000); do
  n=$(find "$work/killed/runs" -name summary.json 2>/dev/null | wc -l || true)
  [ "$n" -ge 2 ] && break
  kill -0 "$victim" 2>/dev/null || break
  sleep 0.01
done
kill -KILL "$victim" 2>/dev/null || fail "herd batch ended before it could be killed"
wait "$victim" 2>/dev/null || true
done_before=$(find "$work/killed/runs" -name summary.json | wc -l)
[ "$done_before" -lt 12 ] || fail "killed too late"
[ ! -e "$work/killed/batch.csv" ] || fail "batch.csv written by a killed batch"
resumed=$("$HERD" batch "$shared/kill.toml" -j 2 -o "$work/killed")
grep -q "skipped $done_before already complete" <<<"$resumed" || fail "resume did not skip the $done_before finished runs: $resumed"
"$HERD" batch "$shared/kill.toml" -j 2 -o "$work/clean" >/dev/null
diff <(strip_wall "$work/clean/batch.csv") <(strip_wall "$work/killed/batch.csv") || fail "resumed batch.csv differs"
find "$work/killed" -name '*.partial' | grep -q . && fail "temporary files left after resume"

say "a broken batch file exits with status 2"
printf 'base = "short.toml"\n[sweep]\n"leaders.stiffness" = []\n' >"$shared/broken.toml"
set +e
"$HERD" batch "$shared/broken.toml" -o "$work/broken" 2>"$work/broken.err"
rc=$?
set -e
[ "$rc" -eq 2 ] || fail "exit code $rc for a broken batch file"
grep -q 'broken.toml:3:1: key `leaders.stiffness`' "$work/broken.err" || fail "message: $(cat "$work/broken.err")"
[ ! -e "$work/broken" ] || fail "a broken batch created its output folder"

# ------------------------------------------------------------------------------------------
# Slurm
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  say "installing slurm-wlm"
  policy=""
  if [ ! -e /usr/sbin/policy-rc.d ]; then
    printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d
    chmod +x /usr/sbin/policy-rc.d
    policy=/usr/sbin/policy-rc.d
  fi
  installed=1
  if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends slurm-wlm >"$work/apt.log" 2>&1; then
    apt-get update -q >>"$work/apt.log" 2>&1 || true
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends slurm-wlm >>"$work/apt.log" 2>&1 || installed=0
  fi
  [ -n "$policy" ] && rm -f "$policy"
  if [ "$installed" -eq 0 ]; then
    tail -n 5 "$work/apt.log"
    say "SKIP: the slurm-wlm package cannot be installed here; the Slurm part was not run"
    exit 0
  fi
fi

say "starting munged, slurmctld, slurmd ($(slurmctld -V))"
mkdir -p "$work/munge" "$work/munge-key" "$work/state" "$work/spool" "$work/log"
chmod 755 "$work/munge"
chmod 700 "$work/munge-key"
dd if=/dev/urandom of="$work/munge-key/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge-key/munge.key"
munged --foreground --force --key-file="$work/munge-key/munge.key" --socket="$work/munge/munge.socket" \
  --pid-file="$work/munge/munged.pid" --seed-file="$work/munge-key/seed" >"$work/log/munged.log" 2>&1 &
pids+=($!)
for _ in $(seq 1 100); do [ -S "$work/munge/munge.socket" ] && break; sleep 0.05; done
[ -S "$work/munge/munge.socket" ] || fail "munged did not start"

node=$(slurmd -C | head -n 1)
cpus=$(grep -o 'CPUs=[0-9]*' <<<"$node" | cut -d= -f2)
mem=$(grep -o 'RealMemory=[0-9]*' <<<"$node" | cut -d= -f2)
export SLURM_CONF=$work/slurm.conf
cat >"$SLURM_CONF" <<CONF
ClusterName=herdtest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$work/munge/munge.socket
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerParameters=batch_sched_delay=0
DependencyParameters=kill_invalid_depend
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MailProg=/bin/true
ReturnToService=2
MinJobAge=600
NodeName=localhost NodeAddr=127.0.0.1 CPUs=${cpus:-1} RealMemory=${mem:-1000} State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
slurmctld -D -f "$SLURM_CONF" >"$work/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N localhost -f "$SLURM_CONF" >"$work/log/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 1 300); do
  state=$(sinfo -h -o %t 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 0.1
done
[ "$state" = idle ] || fail "node not idle after 30 s (state: '$state')"

say "submitting 2 shards and the merge job"
read -r array merge < <(tests/slurm/submit.sh "$shared/sweep.toml" "$shared/out" 2)
say "array job $array, merge job $merge"
deadline=$(( $(date +%s) + 120 ))
while :; do
  merge_state=$(scontrol show job "$merge" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | cut -d= -f2 || true)
  case "$merge_state" in
    COMPLETED) break ;;
    FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY|BOOT_FAIL|DEADLINE) fail "merge job $merge ended $merge_state" ;;
  esac
  [ "$(date +%s)" -lt "$deadline" ] || fail "merge job not done after 120 s (state: $merge_state)"
  sleep 0.2
done
[ "$(ls "$shared/out/runs" | wc -l)" -eq 4 ] || fail "expected 4 run folders"
diff <(strip_wall "$work/local/batch.csv") <(strip_wall "$shared/out/batch.csv") || fail "Slurm batch.csv differs from the local one"
[ -s "$shared/out/sweep.svg" ] && [ -s "$shared/out/batch.json" ] || fail "sweep.svg or batch.json missing"
say "PASS: Slurm job array + afterok merge gave the same batch.csv as a local herd batch"
