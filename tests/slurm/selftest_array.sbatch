#!/bin/bash
# Stand-in job array for `SLURM_SELFTEST=1 tests/slurm/run_slurm_test.sh`
# (checks the throw-away cluster without the aerotether binary).
# Submitted with --array=0-3 --export=ALL,SELFTEST_OUT=DIR[,SELFTEST_MODE=fail].
#SBATCH --job-name=aerotether-selftest
#SBATCH --cpus-per-task=1
#SBATCH --time=00:05:00
set -eu
out="${SELFTEST_OUT:?SELFTEST_OUT not set}"
t="${SLURM_ARRAY_TASK_ID:?not an array task}"

if [[ "${SELFTEST_MODE:-}" == fail ]]; then
    # Teardown test: a process that escapes proctrack/linuxproc (double fork,
    # new session) plus a long-running task; the test script is killed
    # meanwhile and its cleanup must remove both.
    ( setsid sleep 987 </dev/null >/dev/null 2>&1 & )
    echo "running" >"$out/running_$t"
    sleep 600
    exit 0
fi

date +%s.%N >"$out/start_$t"
echo "task $t" >"$out/task_$t.tmp"
sleep 2
mv "$out/task_$t.tmp" "$out/task_$t.txt"
date +%s.%N >"$out/end_$t"
