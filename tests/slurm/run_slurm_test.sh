#!/usr/bin/env bash
# Integration test: run an aerotether campaign as a Slurm job array on a
# throw-away one-node Slurm cluster and compare it with a single-process run.
#
# Everything (munge key, munged socket, slurm.conf, state, spool, logs) lives
# in a fresh `mktemp -d` directory; every daemon is started directly (no
# systemd) and stopped again by pid from an EXIT trap, also on failure.
#
# Environment:
#   AEROTETHER_BIN     aerotether binary          (default target/release/aerotether)
#   SLURM_TEST_SPEC    campaign spec              (default tests/slurm/small_campaign.toml)
#   SLURM_SELFTEST     1 = trivial 4-task array instead of aerotether (cluster self-test)
#                      fail = self-test that fails midway (to check the teardown)
#   KEEP_SLURM_TMP     1 = keep the temp dir after the run (path is printed)
#   SLURM_TEST_JOB_TIMEOUT   seconds to wait for the job array (default 600)
#   SLURM_TEST_NODE_TIMEOUT  seconds to wait for the node to become idle (default 60)
#   SLURM_TEST_WORKDIR cwd for the aerotether commands (default: repo root)
#   SLURM_TEST_NO_INSTALL    1 = never call apt-get (fail if Slurm is missing)
# shellcheck disable=SC2329  # cleanup & co. are invoked from the EXIT trap
set -euo pipefail

SCRIPT_DIR="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO_ROOT="$(cd "$SCRIPT_DIR/../.." && pwd)"
export PATH="$PATH:/usr/sbin:/sbin"

SELFTEST="${SLURM_SELFTEST:-0}"
JOB_TIMEOUT="${SLURM_TEST_JOB_TIMEOUT:-600}"
NODE_TIMEOUT="${SLURM_TEST_NODE_TIMEOUT:-60}"

log() { printf '[slurm-test %s] %s\n' "$(date +%H:%M:%S)" "$*" >&2; }
die() { log "ERROR: $*"; exit 1; }

# Absolute path of $1, resolved against the repo root when relative.
abspath() {
    case "$1" in
        /*) printf '%s\n' "$1" ;;
        . | "") printf '%s\n' "$REPO_ROOT" ;;
        *) printf '%s\n' "$REPO_ROOT/$1" ;;
    esac
}

# ---------------------------------------------------------------------------
# State used by the cleanup trap (set as things get started).
TMP=""
MUNGED_PID=""
SLURMCTLD_PID=""
SLURMD_PID=""
POLICY_RC_CREATED=0
CLEANUP_DONE=0

# Dump the daemon logs (on error).
dump_logs() {
    [[ -n "$TMP" && -d "$TMP/log" ]] || return 0
    local f n
    for f in "$TMP"/log/*; do
        [[ -s "$f" ]] || continue
        # *.stdout mostly repeats *.log; it matters for early crashes.
        n=60
        [[ "$f" == *.stdout && "$f" != */munged.stdout ]] && n=15
        printf '\n===== %s (last %d lines) =====\n' "$f" "$n" >&2
        tail -n "$n" "$f" >&2 || true
    done
    # Job output files (slurm-*.out) written below the temp dir, if any.
    local outs=()
    mapfile -t outs < <(find "$TMP" -path "$TMP/log" -prune -o -type f -name 'slurm-*.out' -size +0 -print 2>/dev/null | sort | head -n 8)
    for f in "${outs[@]}"; do
        printf '\n===== %s (last 20 lines) =====\n' "$f" >&2
        tail -n 20 "$f" >&2 || true
    done
    printf '\n' >&2
}

# Is $1 alive (and not a zombie)?
pid_alive() {
    local pid="$1" state
    [[ -n "$pid" && -r "/proc/$pid/stat" ]] || return 1
    state="$(sed -e 's/^.*) //' "/proc/$pid/stat" 2>/dev/null | cut -d' ' -f1)" || return 1
    [[ -n "$state" && "$state" != Z && "$state" != X ]]
}

# Send TERM to a pid, wait up to $2 seconds, then KILL.
stop_pid() {
    local pid="$1" name="$2" wait_s="${3:-10}" i
    [[ -n "$pid" ]] || return 0
    pid_alive "$pid" || return 0
    kill -TERM "$pid" 2>/dev/null || true
    for ((i = 0; i < wait_s * 10; i++)); do
        pid_alive "$pid" || break
        sleep 0.1
    done
    if pid_alive "$pid"; then
        log "$name (pid $pid) did not stop after ${wait_s}s, sending KILL"
        kill -KILL "$pid" 2>/dev/null || true
        sleep 0.2
    fi
    # Reap it if it is our child (ignore "not a child" errors).
    wait "$pid" 2>/dev/null || true
}

# Should pid $1 be left alone by the leftover sweep?  Yes for this shell's
# own children (command substitutions, pipelines, aerotether itself) and for
# slurmctld's helper slurmscriptd (it goes with slurmctld); no for anything
# below slurmd (slurmstepd may still be its child) or reparented to init.
is_excluded() {
    local p="$1" i
    for ((i = 0; i < 64; i++)); do
        [[ "$p" == "$$" || "$p" == "$SLURMCTLD_PID" ]] && return 0
        [[ "$p" == "$SLURMD_PID" ]] && return 1
        [[ -z "$p" || "$p" -le 1 || ! -r "/proc/$p/stat" ]] && return 1
        p="$(sed -e 's/^.*) //' "/proc/$p/stat" 2>/dev/null | cut -d' ' -f2)" || return 1
    done
    return 1
}

# Pids of leftover job steps of *this* cluster: slurmstepd processes and job
# processes carry SLURM_CONF=<our conf> in their environment (slurmd and
# sbatch were started with it), which no other cluster's processes do.
leftover_job_pids() {
    [[ -n "$TMP" ]] || return 0
    local needle="SLURM_CONF=$TMP/etc/slurm.conf" f pid
    # grep -z: environ entries are NUL-separated; -l: one line per match.
    while IFS= read -r f; do
        pid="${f#/proc/}"
        pid="${pid%/environ}"
        [[ "$pid" =~ ^[0-9]+$ ]] || continue
        [[ "$pid" == "$MUNGED_PID" || "$pid" == "$SLURMCTLD_PID" || "$pid" == "$SLURMD_PID" ]] && continue
        is_excluded "$pid" && continue
        printf '%s\n' "$pid"
    done < <(grep -lzxF -- "$needle" /proc/[0-9]*/environ 2>/dev/null || true)
}

kill_leftover_jobs() {
    local pids pid round
    for round in 1 2 3; do
        mapfile -t pids < <(leftover_job_pids)
        ((${#pids[@]} == 0)) && return 0
        log "killing leftover job processes (round $round): ${pids[*]}"
        for pid in "${pids[@]}"; do
            kill -KILL "$pid" 2>/dev/null || true
        done
        sleep 0.5
    done
    mapfile -t pids < <(leftover_job_pids)
    ((${#pids[@]} == 0)) || log "WARNING: could not kill job processes: ${pids[*]}"
}

cleanup() {
    local rc=$?
    ((CLEANUP_DONE)) && return 0
    CLEANUP_DONE=1
    set +e
    # Do not let a second Ctrl-C/TERM abort the (bounded) teardown half-way.
    trap '' INT TERM HUP
    if ((rc != 0)); then
        dump_logs
    fi
    # 1. Cancel remaining jobs while the controller is still up.
    local i
    if pid_alive "$SLURMCTLD_PID"; then
        local jobs
        jobs="$(timeout 15 squeue -h -o '%A' 2>/dev/null | sort -u | tr '\n' ' ')"
        if [[ -n "${jobs// /}" ]]; then
            log "cancelling leftover jobs: $jobs"
            # shellcheck disable=SC2086  # word splitting of the id list is intended
            timeout 15 scancel $jobs 2>/dev/null
            for ((i = 0; i < 50; i++)); do
                [[ -z "$(timeout 10 squeue -h -o '%A' 2>/dev/null)" ]] && break
                sleep 0.2
            done
        fi
    fi
    # Give finished/cancelled job steps (slurmstepd) a moment to exit on
    # their own -- they report back to slurmd/slurmctld -- before the
    # daemons go away.  Other stray job processes are killed below.
    local steps p
    for ((i = 0; i < 50; i++)); do
        steps=""
        for p in $(leftover_job_pids); do
            [[ "$(cat "/proc/$p/comm" 2>/dev/null)" == slurmstepd ]] && steps+="$p "
        done
        [[ -z "$steps" ]] && break
        ((i == 0)) && log "waiting for slurmstepd to exit: $steps"
        sleep 0.2
    done
    [[ -n "$MUNGED_PID" ]] && log "teardown: stopping daemons"
    # 2. Daemons, in reverse order of start.  slurmd first so that it stops
    #    launching steps; slurmctld next; munged last (the others need it to
    #    shut down cleanly).
    stop_pid "$SLURMD_PID" slurmd 15
    stop_pid "$SLURMCTLD_PID" slurmctld 15
    # 3. Job steps/processes that outlived slurmd.
    kill_leftover_jobs
    stop_pid "$MUNGED_PID" munged 10
    local leaked=""
    for p in "$SLURMD_PID" "$SLURMCTLD_PID" "$MUNGED_PID"; do
        pid_alive "$p" && leaked+=" $p"
    done
    if [[ -n "$leaked" ]]; then
        log "WARNING: daemons still alive after cleanup:$leaked"
        ((rc == 0)) && rc=1
    fi
    if ((POLICY_RC_CREATED)); then
        rm -f /usr/sbin/policy-rc.d
    fi
    if [[ -n "$TMP" && -d "$TMP" ]]; then
        if [[ "${KEEP_SLURM_TMP:-0}" == 1 ]]; then
            log "keeping temp dir $TMP (KEEP_SLURM_TMP=1)"
        else
            rm -rf -- "$TMP"
        fi
    fi
    if ((rc == 0)); then
        printf 'slurm test: 1 passed, 0 failed\n'
    else
        printf 'slurm test: 0 passed, 1 failed\n'
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'log "interrupted"; exit 130' INT
trap 'log "terminated"; exit 143' TERM HUP

# ---------------------------------------------------------------------------
# 1. Install Slurm + munge (idempotent; no-op when present).
REQUIRED_BINS=(munged munge unmunge slurmctld slurmd sbatch squeue sinfo scontrol scancel)

missing_bins() {
    local b miss=()
    for b in "${REQUIRED_BINS[@]}"; do
        command -v "$b" >/dev/null 2>&1 || miss+=("$b")
    done
    ((${#miss[@]} == 0)) || printf '%s\n' "${miss[@]}"
}

install_slurm() {
    local missing
    missing="$(missing_bins | tr '\n' ' ')"
    [[ -z "${missing// /}" ]] && return 0
    log "missing: $missing-> installing slurm-wlm + munge from Debian packages"
    [[ "${SLURM_TEST_NO_INSTALL:-0}" == 1 ]] && die "Slurm is not installed and SLURM_TEST_NO_INSTALL=1"
    [[ "$(id -u)" == 0 ]] || die "Slurm is not installed; run as root (or apt-get install slurm-wlm munge)"
    command -v apt-get >/dev/null || die "apt-get not found; install slurm-wlm and munge by hand"
    export DEBIAN_FRONTEND=noninteractive
    # Keep package postinst scripts from starting the system munge/slurm
    # services (no init system here, and we want no daemons we did not start).
    if [[ ! -e /usr/sbin/policy-rc.d ]]; then
        printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d
        chmod 755 /usr/sbin/policy-rc.d
        POLICY_RC_CREATED=1
    fi
    local pkgs=(slurm-wlm munge) cand
    cand="$(apt-cache policy slurm-wlm 2>/dev/null | awk '/Candidate:/ {print $2}')"
    if [[ -z "$cand" || "$cand" == "(none)" ]]; then
        log "apt-get update (no candidate for slurm-wlm in the package lists)"
        apt-get update -qq
    fi
    local apt_log
    apt_log="$(mktemp "${TMPDIR:-/tmp}/slurm-test-apt.XXXXXX")"
    if ! apt-get install -y -qq --no-install-recommends "${pkgs[@]}" >"$apt_log" 2>&1; then
        log "apt-get install failed; retrying after apt-get update"
        apt-get update -qq
        if ! apt-get install -y -qq --no-install-recommends "${pkgs[@]}" >"$apt_log" 2>&1; then
            cat "$apt_log" >&2
            rm -f "$apt_log"
            die "apt-get install ${pkgs[*]} failed"
        fi
    fi
    rm -f "$apt_log"
    if ((POLICY_RC_CREATED)); then
        rm -f /usr/sbin/policy-rc.d
        POLICY_RC_CREATED=0
    fi
    missing="$(missing_bins | tr '\n' ' ')"
    [[ -z "${missing// /}" ]] || die "still missing after install: $missing"
}

# ---------------------------------------------------------------------------
# Pre-flight checks for the real test (fail before bringing up the cluster).
if [[ "$SELFTEST" == 0 ]]; then
    AEROTETHER_BIN="$(abspath "${AEROTETHER_BIN:-target/release/aerotether}")"
    SPEC="$(abspath "${SLURM_TEST_SPEC:-tests/slurm/small_campaign.toml}")"
    [[ -x "$AEROTETHER_BIN" ]] || die "aerotether binary not found or not executable: $AEROTETHER_BIN (build it with cargo build --release, or set AEROTETHER_BIN)"
    [[ -f "$SPEC" ]] || die "campaign spec not found: $SPEC (set SLURM_TEST_SPEC)"
    command -v python3 >/dev/null || die "python3 not found (needed for compare_tables.py)"
    python3 -c 'import pyarrow' 2>/dev/null || die "python module pyarrow is missing (pip install pyarrow)"
elif [[ "$SELFTEST" != 1 && "$SELFTEST" != fail ]]; then
    die "SLURM_SELFTEST must be 0, 1 or fail (got '$SELFTEST')"
fi

# SlurmUser=root/SlurmdUser=root and binding the daemons need root.
[[ "$(id -u)" == 0 ]] || die "must run as root (the throw-away cluster runs its daemons as root)"

install_slurm
log "$(slurmctld -V 2>/dev/null || echo 'slurm (unknown version)'), $(munged --version 2>&1 | head -n1)"

# ---------------------------------------------------------------------------
# 2. One-node cluster in a temp dir.
TMP="$(mktemp -d "${TMPDIR:-/tmp}/aerotether-slurm.XXXXXX")"
# munged wants o+x on every directory above its socket.
chmod 711 "$TMP"
mkdir -p "$TMP"/{etc,log,run,state,spool/slurmd}
mkdir -m 711 "$TMP/munge"
log "temp dir: $TMP"

NODE="$(hostname -s 2>/dev/null || uname -n | cut -d. -f1)"
[[ -n "$NODE" ]] || die "hostname -s returned nothing"
NCPU="$(nproc)"
MEM_AVAIL_MB="$(awk '/^MemAvailable:/ {print int($2 / 1024)}' /proc/meminfo)"
[[ -n "$MEM_AVAIL_MB" ]] || MEM_AVAIL_MB="$(awk '/^MemFree:/ {print int($2 / 1024)}' /proc/meminfo)"
REAL_MEM=$((MEM_AVAIL_MB * 3 / 4))
((REAL_MEM >= 256)) || REAL_MEM=256

# Two free TCP ports (so we never clash with another slurmctld on 6817/6818
# or with a second copy of this test): random ports in 20000-59999 that no
# socket in /proc/net/tcp{,6} uses.
port_in_use() {
    local hex
    hex="$(printf '%04X' "$1")"
    awk -v h=":$hex" 'NR > 1 && substr($2, length($2) - 4) == h {found = 1} END {exit !found}' \
        /proc/net/tcp /proc/net/tcp6 2>/dev/null
}
pick_port() {
    local p i
    for ((i = 0; i < 100; i++)); do
        p=$((20000 + (RANDOM * 32768 + RANDOM) % 40000))
        [[ "$p" == "${1:-}" ]] && continue
        port_in_use "$p" || { printf '%s\n' "$p"; return 0; }
    done
    die "could not find a free TCP port"
}
CTLD_PORT="$(pick_port)"
SLURMD_PORT="$(pick_port "$CTLD_PORT")"

MUNGE_SOCKET="$TMP/munge/munge.socket.2"
export SLURM_CONF="$TMP/etc/slurm.conf"

cat >"$SLURM_CONF" <<EOF
# Generated by tests/slurm/run_slurm_test.sh -- throw-away one-node cluster.
ClusterName=aerotest
SlurmctldHost=${NODE}(127.0.0.1)
SlurmctldPort=${CTLD_PORT}
SlurmdPort=${SLURMD_PORT}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=${MUNGE_SOCKET}
StateSaveLocation=${TMP}/state
SlurmdSpoolDir=${TMP}/spool/slurmd
SlurmctldPidFile=${TMP}/run/slurmctld.pid
SlurmdPidFile=${TMP}/run/slurmd.pid
SlurmctldLogFile=${TMP}/log/slurmctld.log
SlurmdLogFile=${TMP}/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
PlugStackConfig=${TMP}/etc/plugstack.conf
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
SlurmdTimeout=60
InactiveLimit=0
KillWait=5
MinJobAge=600
NodeName=${NODE} NodeAddr=127.0.0.1 CPUs=${NCPU} RealMemory=${REAL_MEM} State=UNKNOWN
PartitionName=debug Nodes=${NODE} Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
EOF
: >"$TMP/etc/plugstack.conf"
# No cgroup.conf: with proctrack/linuxproc + task/none Slurm 22.05 never
# loads the cgroup plugins (other .conf files are looked up next to
# $SLURM_CONF, so /etc/slurm is never consulted).

# --- munged ---------------------------------------------------------------
MUNGE_KEY="$TMP/munge/munge.key"
if command -v mungekey >/dev/null 2>&1; then
    mungekey --create --keyfile="$MUNGE_KEY" >/dev/null 2>&1 ||
        dd if=/dev/urandom of="$MUNGE_KEY" bs=1024 count=1 status=none
else
    dd if=/dev/urandom of="$MUNGE_KEY" bs=1024 count=1 status=none
fi
chmod 400 "$MUNGE_KEY"

log "starting munged"
munged --foreground --force \
    --socket="$MUNGE_SOCKET" \
    --key-file="$MUNGE_KEY" \
    --pid-file="$TMP/run/munged.pid" \
    --log-file="$TMP/log/munged.log" \
    --seed-file="$TMP/munge/munged.seed" \
    </dev/null >>"$TMP/log/munged.stdout" 2>&1 &
MUNGED_PID=$!

munge_ok=0
for ((i = 0; i < 100; i++)); do
    pid_alive "$MUNGED_PID" || break
    if munge -n -S "$MUNGE_SOCKET" 2>/dev/null | unmunge -S "$MUNGE_SOCKET" >/dev/null 2>&1; then
        munge_ok=1
        break
    fi
    sleep 0.1
done
((munge_ok)) || die "munged did not come up (see logs above)"

# --- slurmctld / slurmd ---------------------------------------------------
log "starting slurmctld (ports ctld=$CTLD_PORT slurmd=$SLURMD_PORT, node $NODE, CPUs=$NCPU, RealMemory=$REAL_MEM)"
slurmctld -D -i </dev/null >>"$TMP/log/slurmctld.stdout" 2>&1 &
SLURMCTLD_PID=$!

ctld_ok=0
for ((i = 0; i < 300; i++)); do
    pid_alive "$SLURMCTLD_PID" || break
    if timeout 10 scontrol ping 2>/dev/null | grep -q 'is UP'; then
        ctld_ok=1
        break
    fi
    sleep 0.2
done
((ctld_ok)) || die "slurmctld did not answer 'scontrol ping'"

log "starting slurmd"
slurmd -D -N "$NODE" </dev/null >>"$TMP/log/slurmd.stdout" 2>&1 &
SLURMD_PID=$!

node_ok=0
deadline=$((SECONDS + NODE_TIMEOUT))
while ((SECONDS < deadline)); do
    pid_alive "$SLURMD_PID" || die "slurmd exited during start-up"
    pid_alive "$SLURMCTLD_PID" || die "slurmctld exited during start-up"
    state="$(timeout 10 sinfo -h -N -n "$NODE" -o '%t' 2>/dev/null | head -n1 || true)"
    if [[ "$state" == idle ]]; then
        node_ok=1
        break
    fi
    sleep 0.5
done
if ((!node_ok)); then
    timeout 10 sinfo -N -l >&2 || true
    timeout 10 scontrol show node "$NODE" >&2 || true
    die "node $NODE not idle after ${NODE_TIMEOUT}s (last state: '${state:-?}')"
fi
log "cluster up: $(timeout 10 sinfo -h -o '%P %a %D %t %C' | head -n1)"

# ---------------------------------------------------------------------------
# Helpers for the test body.

# Job id from sbatch-like output: the last line that is a bare integer
# ("123", or "123;cluster" as from sbatch --parsable), else the last
# "Submitted batch job 123".
parse_job_id() {
    local raw="$1" id
    id="$(printf '%s\n' "$raw" | tr -d '\r' | grep -E '^[[:space:]]*[0-9]+(;[^[:space:]]*)?[[:space:]]*$' | tail -n1 | grep -oE '[0-9]+' | head -n1 || true)"
    if [[ -z "$id" ]]; then
        id="$(printf '%s\n' "$raw" | sed -n 's/.*Submitted batch job \([0-9][0-9]*\).*/\1/p' | tail -n1)"
    fi
    printf '%s\n' "$id"
}

TERMINAL_STATES=" BOOT_FAIL CANCELLED COMPLETED DEADLINE FAILED NODE_FAIL OUT_OF_MEMORY PREEMPTED TIMEOUT SPECIAL_EXIT REVOKED "

# Wait until job $1 (all array tasks) has left the queue.  squeue --jobs
# shows finished jobs (until MinJobAge), so "left the queue" means: no
# task in a non-terminal state, or the id is no longer known.
wait_for_job() {
    local id="$1" timeout_s="$2" out err rc st busy
    local deadline=$((SECONDS + timeout_s)) last=""
    while :; do
        rc=0
        out="$(timeout 20 squeue --jobs="$id" -h -t all -o '%i %T' 2>"$TMP/squeue.err")" || rc=$?
        err="$(cat "$TMP/squeue.err")"
        if ((rc != 0)); then
            if grep -qi 'invalid job id' <<<"$err"; then
                return 0 # purged: long gone
            fi
            log "squeue failed (rc=$rc): $err"
        else
            busy=0
            while read -r _ st; do
                [[ -z "${st:-}" ]] && continue
                [[ "$TERMINAL_STATES" == *" $st "* ]] || busy=1
            done <<<"$out"
            ((busy)) || return 0
            if [[ "$out" != "$last" ]]; then
                log "job $id: $(tr '\n' ' ' <<<"$out")"
                last="$out"
            fi
        fi
        if ((SECONDS >= deadline)); then
            log "timeout: job $id still in the queue after ${timeout_s}s"
            timeout 10 squeue -t all >&2 || true
            timeout 10 scontrol show job "$id" >&2 || true
            timeout 10 sinfo -N -l >&2 || true
            return 1
        fi
        sleep 1
    done
}

# Print the final state of each task of job $1; fail unless all COMPLETED.
check_job_completed() {
    local id="$1" out bad
    out="$(timeout 20 squeue --jobs="$id" -h -t all -o '%i %T %j' 2>/dev/null || true)"
    if [[ -z "$out" ]]; then
        log "job $id already purged from slurmctld; cannot check task states"
        return 0
    fi
    log "final task states of job $id: $(tr '\n' ';' <<<"$out")"
    bad="$(awk '$2 != "COMPLETED"' <<<"$out")"
    if [[ -n "$bad" ]]; then
        log "tasks not COMPLETED:"
        printf '%s\n' "$bad" >&2
        timeout 10 scontrol show job "$id" >&2 || true
        return 1
    fi
}

# ---------------------------------------------------------------------------
# 4. Test body.
run_selftest() {
    local out="$TMP/selftest" sub id t i
    mkdir -p "$out"
    local export_env="ALL,SELFTEST_OUT=$out"
    [[ "$SELFTEST" == fail ]] && export_env+=",SELFTEST_MODE=fail"
    sub="$(cd "$TMP" && sbatch --parsable --array=0-3 --partition=debug \
        --export="$export_env" --output="$out/slurm-%A_%a.out" \
        "$SCRIPT_DIR/selftest_array.sbatch" 2>&1)" || die "sbatch failed: $sub"
    id="$(parse_job_id "$sub")"
    [[ -n "$id" ]] || die "could not parse a job id from sbatch output: $sub"
    log "submitted self-test array job $id"

    if [[ "$SELFTEST" == fail ]]; then
        # Wait (bounded) until tasks are running and have spawned their
        # escaping processes, then fail mid-run on purpose.
        for ((i = 0; i < 300; i++)); do
            compgen -G "$out/running_*" >/dev/null && break
            sleep 0.2
        done
        sleep 1
        log "SLURM_SELFTEST=fail: failing on purpose while job $id is running"
        timeout 10 squeue -h -o '%i %T' >&2 || true
        exit 1
    fi

    wait_for_job "$id" 120 || die "self-test job did not finish"
    check_job_completed "$id" || die "self-test job tasks failed"
    for t in 0 1 2 3; do
        [[ -f "$out/task_$t.txt" ]] || die "missing $out/task_$t.txt"
        [[ "$(cat "$out/task_$t.txt")" == "task $t" ]] || die "wrong content in task_$t.txt: $(cat "$out/task_$t.txt")"
    done
    # With >=2 CPUs and CR_Core, at least two 1-CPU tasks must have overlapped.
    if ((NCPU >= 2)); then
        local maxconc
        # Sweep over start(+1)/end(-1) events; ends sort before starts at
        # equal times.
        maxconc="$(for t in 0 1 2 3; do
            printf '%s 1\n' "$(cat "$out/start_$t")"
            printf '%s -1\n' "$(cat "$out/end_$t")"
        done | sort -k1,1g -k2,2n | awk '{c += $2; if (c > m) m = c} END {print m + 0}')" ||
            die "could not compute task concurrency"
        log "max concurrently running tasks: $maxconc"
        ((maxconc >= 2)) || die "array tasks did not run concurrently (max $maxconc); CR_Core config not effective?"
    fi
    log "self-test: all 4 array tasks completed"
}

run_aerotether() {
    local workdir sub id rc
    workdir="$(abspath "${SLURM_TEST_WORKDIR:-.}")"
    cd "$workdir"
    log "aerotether: $AEROTETHER_BIN, spec $SPEC, cwd $workdir"

    log "submitting: aerotether slurm ... --shards 4 --submit"
    rc=0
    sub="$("$AEROTETHER_BIN" slurm "$SPEC" --out "$TMP/array" --shards 4 --submit \
        --partition debug --time 00:10:00 --cpus-per-task 1)" || rc=$?
    printf '%s\n' "$sub" >&2
    ((rc == 0)) || die "aerotether slurm --submit failed with exit code $rc"
    id="$(parse_job_id "$(printf '%s\n' "$sub" | tail -n1)")"
    [[ -n "$id" ]] || id="$(parse_job_id "$sub")"
    [[ -n "$id" ]] || die "could not parse a job id from the last line of 'aerotether slurm' stdout"
    log "submitted array job $id; waiting (timeout ${JOB_TIMEOUT}s)"

    wait_for_job "$id" "$JOB_TIMEOUT" || die "job $id did not finish within ${JOB_TIMEOUT}s"
    check_job_completed "$id" || log "WARNING: some array tasks of $id did not complete (status check follows)"

    log "aerotether status $TMP/array"
    rc=0
    "$AEROTETHER_BIN" status "$TMP/array" >&2 || rc=$?
    ((rc == 0)) || die "aerotether status reports the sharded campaign incomplete (exit $rc)"

    log "single-process run: aerotether campaign ... --threads 2"
    rc=0
    "$AEROTETHER_BIN" campaign "$SPEC" --out "$TMP/single" --threads 2 --quiet >&2 || rc=$?
    ((rc == 0)) || die "aerotether campaign failed with exit code $rc"

    log "comparing tables"
    python3 "$SCRIPT_DIR/../../scripts/compare_tables.py" "$TMP/array" "$TMP/single" ||
        die "sharded and single-process tables differ"
}

if [[ "$SELFTEST" == 0 ]]; then
    run_aerotether
else
    run_selftest
fi
exit 0
