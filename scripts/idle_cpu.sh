#!/usr/bin/env bash
# Idle CPU of the editor window: starts the release editor under Xvfb on a copy of
# projects/demo, waits for it to settle (temporal AO converged, no input), then measures the
# process's CPU time (utime + stime of all its threads, lavapipe's included, from
# /proc/<pid>/stat) over a window and prints it as a percentage of one core.
#
# usage: scripts/idle_cpu.sh [--bin PATH] [--display :N] [--settle S] [--seconds S] [--shot PNG]
#   --bin      the editor binary (default target/release/editor; build it with
#              `cargo build --release -p editor`)
#   --display  an X display to use; without one a private Xvfb is started on :43
#   --settle   seconds to wait after start before measuring (default 20)
#   --seconds  measurement window (default 60)
#   --shot     also save a screenshot of the window at the end
# Prints one line `idle_cpu_percent=<value>`, and exits 1 when it exceeds IDLE_CPU_MAX
# (when that is set).
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/target/release/editor"
display=""
settle=20
seconds=60
shot=""
while [ $# -gt 0 ]; do
    case "$1" in
        --bin) bin="$2"; shift 2 ;;
        --display) display="$2"; shift 2 ;;
        --settle) settle="$2"; shift 2 ;;
        --seconds) seconds="$2"; shift 2 ;;
        --shot) shot="$2"; shift 2 ;;
        *) echo "unknown argument $1" >&2; exit 2 ;;
    esac
done
[ -x "$bin" ] || { echo "no editor binary at $bin (cargo build --release -p editor)" >&2; exit 2; }

source "$root/scripts/xvfb_session.sh"
xvfb_session_start :43 1600x1000x24
# A copy, so the layout and recovery files the editor writes stay out of the repository.
cp -r "$root/projects/demo" "$work/demo"

"$bin" "$work/demo" >"$work/editor.log" 2>&1 &
editor_pid=$!
sleep "$settle"
kill -0 "$editor_pid" 2>/dev/null || { echo "the editor exited:" >&2; cat "$work/editor.log" >&2; exit 1; }

ticks() { awk '{print $14 + $15}' "/proc/$editor_pid/stat"; }
hz="$(getconf CLK_TCK)"
t0="$(ticks)"
s0="$(date +%s.%N)"
sleep "$seconds"
t1="$(ticks)"
s1="$(date +%s.%N)"
percent="$(awk -v a="$t0" -v b="$t1" -v s="$s0" -v e="$s1" -v hz="$hz" \
    'BEGIN { printf "%.2f", (b - a) / hz / (e - s) * 100 }')"
threads="$(ls "/proc/$editor_pid/task" | wc -l)"
echo "idle over $(awk -v s="$s0" -v e="$s1" 'BEGIN { printf "%.1f", e - s }') s, $threads threads" >&2
if [ -n "$shot" ]; then
    import -display "$display" -window root "$shot" || true
fi
echo "idle_cpu_percent=$percent"
if [ -n "${IDLE_CPU_MAX:-}" ] && awk -v p="$percent" -v m="$IDLE_CPU_MAX" 'BEGIN { exit !(p > m) }'; then
    echo "idle CPU $percent% is above $IDLE_CPU_MAX%" >&2
    exit 1
fi
