#!/usr/bin/env bash
# How the window keeps up while viewport frames are slow: starts the release editor under Xvfb
# on a copy of projects/demo with FlightHelmet imported (a heavy textured model, seconds a
# frame on lavapipe at window size), orbits the camera with the middle mouse button for a
# while (xdotool), and reads the editor's debug log: how often the window presented, and how
# many viewport frames were rendered. Run it once per EDITOR_UI_DEVICE value to compare.
#
# usage: scripts/ui_responsiveness.sh [--bin PATH] [--ui-device shared|separate] [--seconds S]
#                                      [--display :N] [--shot PNG]
# Prints one line: ui_device=... window_paints=... paints_per_s=... median_paint_ms=...
# max_paint_ms=... viewport_frames=...
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/target/release/editor"
ui_device=""
seconds=15
display=""
shot=""
while [ $# -gt 0 ]; do
    case "$1" in
        --bin) bin="$2"; shift 2 ;;
        --ui-device) ui_device="$2"; shift 2 ;;
        --seconds) seconds="$2"; shift 2 ;;
        --display) display="$2"; shift 2 ;;
        --shot) shot="$2"; shift 2 ;;
        *) echo "unknown argument $1" >&2; exit 2 ;;
    esac
done
[ -x "$bin" ] || { echo "no editor binary at $bin (cargo build --release -p editor)" >&2; exit 2; }
command -v xdotool >/dev/null || { echo "needs xdotool (apt-get install xdotool)" >&2; exit 2; }

source "$root/scripts/xvfb_session.sh"
xvfb_session_start :45 1600x900x24
[ -n "$ui_device" ] && export EDITOR_UI_DEVICE="$ui_device"

cp -r "$root/projects/demo" "$work/demo"
"$bin" import "$root/assets/models/FlightHelmet/FlightHelmet.gltf" --into "$work/demo" >/dev/null

RUST_LOG=debug "$bin" "$work/demo" >"$work/editor.log" 2>&1 &
editor_pid=$!
# The first frames compile pipelines and load textures.
for _ in $(seq 60); do
    grep -q "viewport frame" "$work/editor.log" && break
    sleep 1
done
sleep 10
kill -0 "$editor_pid" 2>/dev/null || { echo "the editor exited:" >&2; cat "$work/editor.log" >&2; exit 1; }

start_line=$(wc -l <"$work/editor.log")
# Orbit: middle button held in the viewport, small steps. The window itself is drawn at
# the rate egui asks for while input arrives; viewport frames come as fast as the GPU allows.
xdotool mousemove 700 400 mousedown 2
end=$(( $(date +%s) + seconds ))
while [ "$(date +%s)" -lt "$end" ]; do
    xdotool mousemove_relative -- 4 0
    sleep 0.03
done
xdotool mouseup 2
[ -n "$shot" ] && import -window root "$shot"

tail -n +"$((start_line + 1))" "$work/editor.log" >"$work/during.log"
paints=$(grep -c "window paint:" "$work/during.log" || true)
frames=$(grep -c "viewport frame:" "$work/during.log" || true)
# The first interval spans the idle wait before the drag: left out.
stats=$(grep -o "window paint: [0-9.]* ms" "$work/during.log" | awk 'NR > 1 {print $3}' | sort -n |
    awk '{ v[NR] = $1 } END { if (NR == 0) { print "nan nan"; exit }
        m = (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2; printf "%.1f %.1f", m, v[NR] }')
read -r median max <<<"$stats"
rate=$(awk -v p="$paints" -v s="$seconds" 'BEGIN { printf "%.1f", p / s }')
device=$(grep -o "window: .*" "$work/editor.log" | head -1)
echo "# $device" >&2
echo "ui_device=${ui_device:-default} window_paints=$paints paints_per_s=$rate median_paint_ms=$median max_paint_ms=$max viewport_frames=$frames"
