#!/usr/bin/env bash
# The cluster recipes of tools/README.md run for real under a single-node
# Slurm (Debian's slurm-wlm and munge, installed with apt-get when missing),
# brought up without systemd in a temporary directory: munged on its own
# key and socket, slurmctld and slurmd in the foreground as root, ports
# free on 127.0.0.1, no accounting, proctrack/linuxproc, task/none.
#
#   ensemble    "Ensembles, files, clusters": a job array of 4 tasks, one
#               seed each (granflow ensemble smoke-200 --realizations 1
#               --seed $((1000 + SLURM_ARRAY_TASK_ID)) --threads 1), then
#               granflow merge as a job depending on it (afterok); the
#               merged file against granflow ensemble --realizations 4
#               --seed 1000 run directly: the same bytes as the direct run on
#               one thread, and the same sums (checksum line, data, set of
#               realizations) as the direct run on two threads and as the
#               merge of the tasks in the reverse order
#   envelope    "One setting a job": a job array over a 2 x 2 grid
#               (--only $SLURM_ARRAY_TASK_ID, --cpus-per-task=2 --threads 2),
#               then --assemble as a dependent --wrap job; envelope.gfe and
#               envelope.csv against the same envelope run directly, byte
#               for byte
#
#   tools/slurm_check.sh [ensemble] [envelope] [--keep]
#     no recipe named: both; --keep: keep the temporary directory (it is
#     kept anyway when the check fails). The binary is $GRANFLOW, else
#     ${GF_BUILD_DIR:-build}/tools/granflow (built with meson when missing).
# Needs root (apt-get, slurmd). Prints every step's time and a last line
# PASS or FAIL; exits non-zero when a package, a daemon, a job or a
# comparison fails. The daemons are stopped on exit, whatever happened.
# GF_CI_CANARY=1: one byte of the direct runs' outputs is changed before
# the comparisons, so that each must fail and the script with it.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"

do_ens=0 do_env=0 keep=0
for a in "$@"; do
  case $a in
    ensemble) do_ens=1 ;;
    envelope) do_env=1 ;;
    --keep) keep=1 ;;
    -h|--help) sed -n '2,32p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "slurm_check.sh: unknown argument $a (ensemble, envelope, --keep)" >&2; exit 2 ;;
  esac
done
[ $do_ens = 1 ] || [ $do_env = 1 ] || { do_ens=1; do_env=1; }

t0=$(date +%s.%N)
since() { awk -v a="$1" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }
say() { echo "slurm_check: $*" >&2; }
failed=0
bad() { say "FAILED: $*"; failed=1; }
die() { say "FAILED: $*"; say "FAIL ($(since "$t0") s)"; exit 1; }

[ "$(id -u)" = 0 ] || die "needs root (apt-get, slurmd running jobs); uid is $(id -u)"

# ---- packages -------------------------------------------------------------
ts=$(date +%s.%N)
if command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v sbatch >/dev/null &&
   command -v munged >/dev/null; then
  say "packages: slurm-wlm and munge there ($(slurmctld -V), $(munged -V 2>&1 | head -1))"
else
  say "packages: installing slurm-wlm munge with apt-get"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq || die "apt-get update (exit $?)"
  apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null ||
    die "apt-get install slurm-wlm munge (exit $?)"
  if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    die "slurmctld or munged missing after apt-get"
  fi
  say "packages: installed $(slurmctld -V)"
fi
say "step packages: $(since "$ts") s"

# ---- the binary -----------------------------------------------------------
ts=$(date +%s.%N)
GF=${GRANFLOW:-$top/${GF_BUILD_DIR:-build}/tools/granflow}
if [ ! -x "$GF" ]; then
  [ -z "${GRANFLOW:-}" ] || die "GRANFLOW=$GRANFLOW is not an executable"
  bd=$top/${GF_BUILD_DIR:-build}
  say "building $GF"
  [ -f "$bd/build.ninja" ] || meson setup "$bd" >/dev/null || die "meson setup $bd"
  meson compile -C "$bd" >/dev/null || die "meson compile -C $bd"
fi
case $GF in /*) ;; *) GF=$top/$GF ;; esac
SCENE=$top/tools/scenes/smoke-200.ini
say "step binary: $GF ($(since "$ts") s)"

# ---- the cluster ----------------------------------------------------------
D=$(mktemp -d "${TMPDIR:-/tmp}/gf-slurm.XXXXXX")
chmod 711 "$D"
pids=() jobs=()
cleanup() {
  local rc=$? p
  if [ ${#jobs[@]} -gt 0 ] && [ -n "${SLURM_CONF:-}" ]; then
    scancel "${jobs[@]}" >/dev/null 2>&1 || true
  fi
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do
    for _ in 1 2 3 4 5 6 7 8 9 10; do kill -0 "$p" 2>/dev/null || break; sleep 0.5; done
    kill -9 "$p" 2>/dev/null || true
    wait "$p" 2>/dev/null || true
  done
  if [ $rc = 0 ] && [ $keep = 0 ]; then rm -rf "$D"; else say "kept $D"; fi
  exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM

logs() {
  local f
  for f in "$D"/log/*.log "$D"/munge/munged.log "$@"; do
    [ -f "$f" ] || continue
    echo "---- $f (last 15 lines)" >&2; tail -n 15 "$f" >&2
  done
}

ts=$(date +%s.%N)
mkdir -p "$D/munge" "$D/state" "$D/spool" "$D/log" "$D/work"
chmod 700 "$D/munge"
dd if=/dev/urandom of="$D/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$D/munge/munge.key"
sock=$D/munge/munge.sock
munged -F --force --socket="$sock" --key-file="$D/munge/munge.key" --log-file="$D/munge/munged.log" \
  --pid-file="$D/munge/munged.pid" --seed-file="$D/munge/munged.seed" 2>>"$D/munge/munged.log" &
pids+=($!)
for _ in $(seq 50); do [ -S "$sock" ] && break; sleep 0.1; done
munge -n -S "$sock" | unmunge -S "$sock" >/dev/null 2>&1 || { logs; die "munged: no credential through $sock"; }
say "step munge: munged on $sock ($(since "$ts") s)"

ts=$(date +%s.%N)
listening() { (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
port=0
for p in $(seq 16817 2 16899); do
  if ! listening "$p" && ! listening $((p + 1)); then port=$p; break; fi
done
[ "$port" != 0 ] || die "no two free ports in 16817-16900 on 127.0.0.1"
host=$(hostname -s)
mem=$(awk '/^MemTotal:/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
export SLURM_CONF=$D/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=gfcheck
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/log/slurmctld.log
SlurmdLogFile=$D/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
SchedulerParameters=kill_invalid_depend
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
MinJobAge=3600
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 RealMemory=$mem State=UNKNOWN
PartitionName=check Nodes=$host Default=YES MaxTime=30 State=UP
EOF
slurmctld -D -i -f "$SLURM_CONF" >>"$D/log/slurmctld.out" 2>&1 &
pids+=($!)
up=0
for _ in $(seq 100); do scontrol ping >/dev/null 2>&1 && { up=1; break; }; sleep 0.2; done
[ $up = 1 ] || { logs "$D/log/slurmctld.out"; die "slurmctld does not answer scontrol ping"; }
slurmd -D -f "$SLURM_CONF" >>"$D/log/slurmd.out" 2>&1 &
pids+=($!)
idle=0
for _ in $(seq 150); do
  [ "$(sinfo -h -n "$host" -o %T 2>/dev/null)" = idle ] && { idle=1; break; }
  sleep 0.2
done
[ $idle = 1 ] || { sinfo >&2 || true; logs "$D/log/slurmd.out"; die "node $host not idle in 30 s"; }
say "step cluster: slurmctld on 127.0.0.1:$port, node $host idle, 2 CPUs ($(since "$ts") s)"

# wait_job ID N: waits (at most 180 s) until job ID's N records (N array
# tasks) have ended; succeeds when all are COMPLETED with exit code 0:0.
# A job whose dependency failed is cancelled and fails at once.
wait_job() {
  local id=$1 n=$2 st end=$(( $(date +%s) + 180 ))
  while :; do
    if scontrol -o show job "$id" 2>/dev/null | grep -q 'Reason=DependencyNeverSatisfied'; then
      say "job $id: its dependency failed; cancelled"
      scancel "$id" || true
      return 1
    fi
    st=$(scontrol -o show job "$id" 2>/dev/null |
         sed -n 's/.* JobState=\([A-Z_]*\) .* ExitCode=\([0-9:]*\) .*/\1 \2/p')
    if [ -n "$st" ] && ! grep -qvE '^(COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY|BOOT_FAIL|DEADLINE|PREEMPTED) ' <<<"$st" &&
       [ "$(wc -l <<<"$st")" = "$n" ]; then
      break
    fi
    [ "$(date +%s)" -lt $end ] || { say "job $id: still not done after 180 s:"; echo "$st" >&2; return 1; }
    sleep 0.5
  done
  if [ "$(grep -c '^COMPLETED 0:0$' <<<"$st")" != "$n" ]; then
    say "job $id: not all $n completed with exit 0:"; echo "$st" >&2
    return 1
  fi
}

# sums_equal A B: the same accumulator in two .gff files: since merging
# keeps the realizations by seed and the smallest seed's scene, whatever the
# split, the order or the threads, that is the same bytes (the checksum line
# is named when they differ)
sums_equal() {
  local a=$1 b=$2
  if [ ! -f "$a" ] || [ ! -f "$b" ]; then say "missing $a or $b"; return 1; fi
  [ "$(grep -am1 '^checksum ' "$a")" = "$(grep -am1 '^checksum ' "$b")" ] ||
    { say "checksum lines differ: $a: $(grep -am1 '^checksum ' "$a"); $b: $(grep -am1 '^checksum ' "$b")"; return 1; }
  cmp -s "$a" "$b" || { say "$a and $b differ"; return 1; }
}

# canary: one byte of the file's last 8 changed (a sum, or the table's checksum)
canary() {
  local f=$1 sz b
  [ "${GF_CI_CANARY:-0}" = 1 ] || return 0
  sz=$(stat -c %s "$f")
  b=$(od -An -tu1 -j $((sz - 1)) -N1 "$f" | tr -d ' ')
  printf '%b' "$(printf '\\0%03o' $(( (b + 1) % 256 )))" | dd of="$f" bs=1 seek=$((sz - 1)) conv=notrunc status=none
  say "canary: the last byte of $f changed"
}

W=$D/work
cd "$W"

# ---- ensemble: one seed a task, then the merge ----------------------------
if [ $do_ens = 1 ]; then
  ts=$(date +%s.%N)
  cat >ensemble.sbatch <<EOF
#!/bin/bash
#SBATCH --array=0-3
#SBATCH --output=$W/ens-%A_%a.out
$GF ensemble $SCENE --realizations 1 --set run.cycles=2 \\
    --seed \$((1000 + SLURM_ARRAY_TASK_ID)) --threads 1 --out runs/task_\$SLURM_ARRAY_TASK_ID
EOF
  jid=$(sbatch --parsable ensemble.sbatch) || die "sbatch ensemble.sbatch (exit $?)"
  jobs+=("$jid")
  mid=$(sbatch --parsable --dependency=afterok:"$jid" --output="$W/merge-%j.out" \
        --wrap "$GF merge runs/task_*/fields.gff -o all.gff --out merged") || die "sbatch the merge (exit $?)"
  jobs+=("$mid")
  ok=1
  wait_job "$jid" 4 || ok=0
  wait_job "$mid" 1 || ok=0
  if [ $ok = 1 ]; then
    say "step ensemble under Slurm: array $jid (4 tasks) and merge $mid done ($(since "$ts") s)"
  else
    logs "$W"/ens-*.out "$W"/merge-*.out
    bad "the ensemble recipe under Slurm"
  fi

  ts=$(date +%s.%N)
  "$GF" ensemble "$SCENE" --realizations 4 --seed 1000 --set run.cycles=2 --threads 1 --quiet \
      --out direct-t1 >direct-t1.out 2>&1 || bad "direct ensemble --threads 1 (exit $?)"
  "$GF" ensemble "$SCENE" --realizations 4 --seed 1000 --set run.cycles=2 --threads 2 --quiet \
      --out direct-t2 >direct-t2.out 2>&1 || bad "direct ensemble --threads 2 (exit $?)"
  if [ $ok = 1 ]; then
    "$GF" merge runs/task_3/fields.gff runs/task_2/fields.gff runs/task_1/fields.gff runs/task_0/fields.gff \
        -o reverse.gff >reverse.out 2>&1 || bad "merge in the reverse order (exit $?)"
  fi
  say "step ensemble direct: --threads 1, --threads 2, merge reversed ($(since "$ts") s)"

  if [ $ok = 1 ]; then
    canary direct-t1/fields.gff
    canary direct-t2/fields.gff
    if cmp all.gff direct-t1/fields.gff >&2 && cmp merged/fields.gff direct-t1/fields.gff >&2; then
      say "ensemble: merged all.gff and merged/fields.gff = direct --threads 1 fields.gff, byte for byte ($(grep -am1 '^checksum ' all.gff))"
    else
      bad "ensemble: the merged file is not the direct run's (--threads 1)"
    fi
    if sums_equal all.gff direct-t2/fields.gff && sums_equal all.gff reverse.gff; then
      say "ensemble: the same bytes as direct --threads 2 and as the merge in the reverse order"
    else
      bad "ensemble: sums differ from direct --threads 2 or the reversed merge"
    fi
  fi
fi

# ---- envelope: one setting a task, then --assemble ------------------------
if [ $do_env = 1 ]; then
  ts=$(date +%s.%N)
  EA="$SCENE --gamma 1.5:2:2 --period 6:7:2 --realizations 2 --set run.cycles=2 --set run.settle_time=2"
  EA+=" --cycles 6 --tracers 300 --ftle-periods 2 --poincare-periods 1 --diffusivity 0.2"
  cat >envelope.sbatch <<EOF
#!/bin/bash
#SBATCH --array=0-3
#SBATCH --cpus-per-task=2
#SBATCH --output=$W/env-%A_%a.out
$GF envelope $EA --threads 2 --quiet --out env-slurm --only \$SLURM_ARRAY_TASK_ID
EOF
  jid=$(sbatch --parsable envelope.sbatch) || die "sbatch envelope.sbatch (exit $?)"
  jobs+=("$jid")
  aid=$(sbatch --parsable --dependency=afterok:"$jid" --output="$W/assemble-%j.out" \
        --wrap "$GF envelope $EA --quiet --out env-slurm --assemble") || die "sbatch the assembly (exit $?)"
  jobs+=("$aid")
  ok=1
  wait_job "$jid" 4 || ok=0
  wait_job "$aid" 1 || ok=0
  if [ $ok = 1 ]; then
    say "step envelope under Slurm: array $jid (4 settings) and --assemble $aid done ($(since "$ts") s)"
  else
    logs "$W"/env-*.out "$W"/assemble-*.out
    bad "the envelope recipe under Slurm"
  fi

  ts=$(date +%s.%N)
  # shellcheck disable=SC2086
  "$GF" envelope $EA --threads 2 --quiet --out env-direct >env-direct.out 2>&1 || bad "direct envelope (exit $?)"
  say "step envelope direct ($(since "$ts") s)"
  if [ $ok = 1 ]; then
    canary env-direct/envelope.gfe
    canary env-direct/envelope.csv
    if cmp env-slurm/envelope.gfe env-direct/envelope.gfe >&2 && cmp env-slurm/envelope.csv env-direct/envelope.csv >&2; then
      say "envelope: envelope.gfe ($(stat -c %s env-slurm/envelope.gfe) bytes) and envelope.csv = the direct run's, byte for byte"
    else
      bad "envelope: the assembled table is not the direct run's"
    fi
  fi
fi

cd "$top"
if [ $failed = 0 ]; then
  say "PASS ($(since "$t0") s)"
else
  say "FAIL ($(since "$t0") s)"
  exit 1
fi
