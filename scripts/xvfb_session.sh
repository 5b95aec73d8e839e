# Sourced by the scripts that run the editor under Xvfb (idle_cpu.sh, ui_responsiveness.sh,
# screenshots.sh): a private work folder, an Xvfb on `$display` (started on `$default_display`
# when the caller left `$display` empty), the environment the editor needs there, and cleanup
# of the editor, the Xvfb and the folder on exit.
#
# After `xvfb_session_start`: `$work` is the folder; set `$editor_pid` to the editor started.

work=""
xvfb_pid=""
editor_pid=""

stop_editor() {
    if [ -n "$editor_pid" ]; then
        kill "$editor_pid" 2>/dev/null || true
        wait "$editor_pid" 2>/dev/null || true
        editor_pid=""
    fi
}

xvfb_session_cleanup() {
    stop_editor
    [ -n "$xvfb_pid" ] && kill "$xvfb_pid" 2>/dev/null || true
    [ -n "$work" ] && rm -rf "$work"
}

# usage: xvfb_session_start DEFAULT_DISPLAY SCREEN (e.g. :45 1600x900x24)
xvfb_session_start() {
    work="$(mktemp -d)"
    trap xvfb_session_cleanup EXIT
    if [ -z "${display:-}" ]; then
        display="$1"
        Xvfb "$display" -screen 0 "$2" >"$work/xvfb.log" 2>&1 &
        xvfb_pid=$!
        sleep 2
    fi
    export DISPLAY="$display"
    # A private runtime and config folder: no recent list or window state of the user's.
    export XDG_RUNTIME_DIR="$work/xdg" XDG_CONFIG_HOME="$work/config"
    mkdir -m 0700 "$XDG_RUNTIME_DIR"
    export LP_NUM_THREADS="${LP_NUM_THREADS:-2}"
}
