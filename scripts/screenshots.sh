#!/usr/bin/env bash
# Retakes the README's screenshots (docs/images/*.png) from the real editor under Xvfb, driven
# with xdotool: the demo with a sphere picked, FlightHelmet dropped onto the viewport then saved
# and reopened, the live profiler, and a broken shader save in the Shaders panel. Each run works
# on copies (of projects/demo and shaders/) in a temporary folder.
#
# usage: scripts/screenshots.sh [--bin PATH] [--out DIR] [--display :N]
#   --bin      the editor binary (default target/release/editor)
#   --out      where the PNGs go (default docs/images)
#   --display  an X display to use; without one a private Xvfb is started on :46
# Needs Xvfb, xdotool, ImageMagick's import and python-xlib (for scripts/xdnd_drop.py).
# The clicks assume the default layout in a 1600x900 screen.
set -euo pipefail

root="$(cd "$(dirname "$0")/.." && pwd)"
bin="$root/target/release/editor"
out="$root/docs/images"
display=""
while [ $# -gt 0 ]; do
    case "$1" in
        --bin) bin="$2"; shift 2 ;;
        --out) out="$2"; shift 2 ;;
        --display) display="$2"; shift 2 ;;
        *) echo "unknown argument $1" >&2; exit 2 ;;
    esac
done
[ -x "$bin" ] || { echo "no editor binary at $bin (cargo build --release -p editor)" >&2; exit 2; }
for tool in Xvfb xdotool import; do
    command -v "$tool" >/dev/null || { echo "needs $tool (apt-get install xvfb xdotool imagemagick)" >&2; exit 2; }
done
mkdir -p "$out"

source "$root/scripts/xvfb_session.sh"
xvfb_session_start :46 1600x900x24

# Starts the editor on a project (extra arguments follow) and waits until it has rendered and
# temporal AO has settled.
start_editor() {
    log="$work/editor-$(date +%s%N).log"
    RUST_LOG=debug "$bin" "$@" >"$log" 2>&1 &
    editor_pid=$!
    for _ in $(seq 90); do
        grep -q "viewport frame:" "$log" && break
        kill -0 "$editor_pid" 2>/dev/null || { cat "$log" >&2; exit 1; }
        sleep 1
    done
    # No window manager: give the window the keyboard focus (Ctrl+S below).
    xdotool search --name "Scene Editor" windowfocus --sync >/dev/null 2>&1 || true
    sleep "${SETTLE:-12}"
}
click() { xdotool mousemove "$1" "$2" click 1; sleep "${3:-2}"; }
shot() { import -window root "$out/$1"; echo "wrote $out/$1"; }

cp -r "$root/projects/demo" "$work/demo"
cp -r "$root/shaders" "$work/shaders"

# 1. The demo, a sphere picked in the viewport (the selection box and the move gizmo show).
start_editor "$work/demo" --shaders "$work/shaders"
click 775 420 6
shot editor.png

# 2. The live profiler in the bottom dock, made taller (the split below the viewport dragged up).
# egui picks the split up from where the pointer hovers: move there first, one step at a time.
xdotool mousemove 700 672; sleep 1
xdotool mousedown 1; sleep 0.5
for y in 640 600 540 480 420 380; do xdotool mousemove 700 "$y"; sleep 0.3; done
xdotool mouseup 1
sleep 2
click 434 395 10
shot profiler.png

# 3. A broken shader save: the error in the Shaders panel, the last good pipeline drawing.
click 495 395 1
sed -i 's/radiance = radiance + ambient;/radiance = radiance + ambiant;/' "$work/shaders/lighting.wgsl"
sleep 6
shot shaders.png
cp "$root/shaders/lighting.wgsl" "$work/shaders/lighting.wgsl"
stop_editor

# 4. FlightHelmet dropped onto the viewport, saved (Ctrl+S), and the project reopened.
start_editor "$work/demo"
# The editor places a drop where the pointer is.
xdotool mousemove 470 590
python3 "$root/scripts/xdnd_drop.py" 470 590 "$root/assets/models/FlightHelmet/FlightHelmet.gltf"
sleep 20
xdotool mousemove 700 300 key ctrl+s
sleep 3
grep -q "saved" "$log" || { echo "the save after the drop did not happen:" >&2; tail -5 "$log" >&2; exit 1; }
stop_editor
start_editor "$work/demo"
click 470 560 2
# F frames the picked part of the helmet.
xdotool key f
sleep 10
shot editor-helmet.png
