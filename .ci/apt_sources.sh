# Helpers of `.ci/run` that read the machine's apt sources; sourced, not run. `APT_ETC`
# (default /etc/apt) lets tests/tests/ci_script.rs point them at fixture folders.
APT_ETC=${APT_ETC:-/etc/apt}

# Prints the Debian mirror that the machine's active apt sources use for `bookworm`: deb822
# `.sources` stanzas and one-line `.list` entries, with commented lines and disabled files
# skipped (a fresh image's sources carry a commented snapshot address that nothing serves).
debian_mirror() {
    local f
    for f in "$APT_ETC"/sources.list.d/*.sources; do
        [ -f "$f" ] || continue
        awk '
            function flush() {
                if (uris != "" && enabled != "no" && suites ~ /(^| )bookworm( |$)/) {
                    n = split(uris, u, " ");
                    for (i = 1; i <= n; i++) if (u[i] !~ /security/) { print u[i]; found = 1; exit }
                }
                uris = ""; suites = ""; enabled = ""
            }
            /^[[:space:]]*#/ { next }
            /^[[:space:]]*$/ { flush(); next }
            tolower($1) == "uris:"    { $1 = ""; uris = $0 }
            tolower($1) == "suites:"  { $1 = ""; suites = $0 " " }
            tolower($1) == "enabled:" { enabled = tolower($2) }
            END { if (!found) flush() }
        ' "$f"
    done
    for f in "$APT_ETC"/sources.list "$APT_ETC"/sources.list.d/*.list; do
        [ -f "$f" ] || continue
        # deb [options] URI SUITE COMPONENTS...
        awk '$1 == "deb" {
                 i = 2; if ($i ~ /^\[/) { while (i <= NF && $i !~ /\]$/) i++; i++ }
                 if (i < NF && $(i + 1) == "bookworm" && $i !~ /security/) print $i
             }' "$f"
    done
}

# The first line of `debian_mirror`, without a pipe: under `set -o pipefail`,
# `debian_mirror | head -n1` fails when a later awk dies of SIGPIPE after head has exited.
debian_first_mirror() {
    local mirrors
    mirrors=$(debian_mirror)
    printf '%s\n' "${mirrors%%$'\n'*}"
}

# True when an active apt source already names bookworm-backports: an enabled deb822 stanza
# (uncommented, `Enabled:` not `no`) or an uncommented one-line `deb` entry. One awk per file,
# no pipes: under `set -o pipefail` a grep pipeline fails on missing files or SIGPIPE.
debian_sources_have_backports() {
    local f
    for f in "$APT_ETC"/sources.list.d/*.sources; do
        [ -f "$f" ] || continue
        if awk '
            function flush() {
                if (enabled != "no" && suites ~ /(^| )bookworm-backports( |$)/) found = 1
                suites = ""; enabled = ""
            }
            /^[[:space:]]*#/ { next }
            /^[[:space:]]*$/ { flush(); next }
            tolower($1) == "suites:"  { $1 = ""; suites = $0 " " }
            tolower($1) == "enabled:" { enabled = tolower($2) }
            END { flush(); exit !found }' "$f"; then
            return 0
        fi
    done
    for f in "$APT_ETC"/sources.list "$APT_ETC"/sources.list.d/*.list; do
        [ -f "$f" ] || continue
        if awk '$1 == "deb" {
                    i = 2; if ($i ~ /^\[/) { while (i <= NF && $i !~ /\]$/) i++; i++ }
                    if (i < NF && $(i + 1) == "bookworm-backports") found = 1
                }
                END { exit !found }' "$f"; then
            return 0
        fi
    done
    return 1
}
