//! `.ci/apt_sources.sh`, the part of `.ci/run` that picks the Debian mirror for
//! bookworm-backports, run by bash against fixture apt folders (`APT_ETC`). A fresh Debian 12
//! image's sources hold a commented snapshot address that nothing serves; taking it made the
//! backports install fail and CI quietly test the portable tier only.

use std::path::{Path, PathBuf};
use std::process::Command;

/// A fixture `/etc/apt` with the given files (path relative to it, contents).
fn apt_etc(name: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ci-apt-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("sources.list.d")).expect("fixture folder");
    for (path, text) in files {
        std::fs::write(dir.join(path), text).expect("fixture file");
    }
    dir
}

/// Runs `function` from `.ci/apt_sources.sh` with `APT_ETC` set: (exit success, stdout).
fn run(function: &str, apt: &Path) -> (bool, String) {
    let script = workspace_tests::workspace_root().join(".ci/apt_sources.sh");
    let out = Command::new("bash")
        .arg("-c")
        .arg(format!("set -euo pipefail; source '{}'; {function}", script.display()))
        .env("APT_ETC", apt)
        .output()
        .expect("bash runs");
    assert!(out.stderr.is_empty(), "{function} wrote to stderr: {}", String::from_utf8_lossy(&out.stderr));
    (out.status.success(), String::from_utf8_lossy(&out.stdout).into_owned())
}

fn first_mirror(apt: &Path) -> Option<String> {
    let (_, out) = run("debian_mirror", apt);
    out.lines().next().map(str::to_owned)
}

/// The sources of a fresh Debian 12 image, as this workplace's machines have them.
const FRESH_IMAGE: &str = "Types: deb
# http://snapshot.debian.org/archive/debian/20250520T000000Z
URIs: http://deb.debian.org/debian
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
# http://snapshot.debian.org/archive/debian-security/20250520T000000Z
URIs: http://deb.debian.org/debian-security
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
";

#[test]
fn a_fresh_image_gets_the_served_mirror_not_the_commented_snapshot() {
    let apt = apt_etc("fresh", &[("sources.list.d/debian.sources", FRESH_IMAGE)]);
    assert_eq!(first_mirror(&apt).as_deref(), Some("http://deb.debian.org/debian"));
    assert!(!run("debian_sources_have_backports", &apt).0, "no backports source yet");
}

#[test]
fn disabled_stanzas_security_suites_and_commented_lines_are_skipped() {
    let sources = "Types: deb
URIs: http://disabled.example/debian
Suites: bookworm
Enabled: no

Types: deb
URIs: http://security.example/debian-security
Suites: bookworm-security

Types: deb
URIs: http://mirror.example/debian http://second.example/debian
Suites: bookworm
";
    let list = "# deb http://snapshot.debian.org/archive/debian/20250520T000000Z bookworm main
# deb http://deb.debian.org/debian bookworm-backports main
";
    let apt = apt_etc("stanzas", &[("sources.list.d/debian.sources", sources), ("sources.list", list)]);
    let (_, all) = run("debian_mirror", &apt);
    assert_eq!(all.lines().collect::<Vec<_>>(), ["http://mirror.example/debian"], "one per active bookworm stanza");
    assert!(!run("debian_sources_have_backports", &apt).0, "a commented backports line does not count");
}

#[test]
fn one_line_lists_with_options_are_parsed() {
    let list = "deb [arch=amd64 signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] http://list.example/debian bookworm main
deb http://list.example/debian bookworm-backports main
";
    let apt = apt_etc("list", &[("sources.list", list)]);
    assert_eq!(first_mirror(&apt).as_deref(), Some("http://list.example/debian"));
    assert!(run("debian_sources_have_backports", &apt).0, "an active backports line counts");
}

#[test]
fn no_sources_prints_nothing() {
    let apt = apt_etc("empty", &[]);
    assert_eq!(first_mirror(&apt), None, ".ci/run then falls back to deb.debian.org");
}

#[test]
fn a_disabled_backports_stanza_does_not_count_and_an_enabled_one_does() {
    let disabled = "Types: deb
URIs: http://deb.debian.org/debian
Suites: bookworm-backports
Components: main
Enabled: no
";
    let apt = apt_etc("bpo-disabled", &[("sources.list.d/debian-backports.sources", disabled)]);
    assert!(!run("debian_sources_have_backports", &apt).0, "Enabled: no is not a source apt uses");
    let enabled = disabled.replace("Enabled: no\n", "");
    let apt = apt_etc("bpo-enabled", &[("sources.list.d/debian-backports.sources", &enabled)]);
    assert!(run("debian_sources_have_backports", &apt).0, "an enabled stanza counts");
}

#[test]
fn the_first_mirror_of_several_files_is_taken_without_a_pipe() {
    let apt = apt_etc(
        "several",
        &[
            ("sources.list.d/a.sources", "Types: deb\nURIs: http://a.example/debian\nSuites: bookworm\n"),
            ("sources.list.d/b.sources", "Types: deb\nURIs: http://b.example/debian\nSuites: bookworm\n"),
            ("sources.list", "deb http://c.example/debian bookworm main\n"),
        ],
    );
    let (ok, out) = run("debian_first_mirror", &apt);
    assert!(ok, "pipefail-safe");
    assert_eq!(out, "http://a.example/debian\n");
}

#[test]
fn an_unclosed_option_bracket_ends_instead_of_looping() {
    let list = "deb [arch=amd64 http://broken.example/debian bookworm main\n";
    let apt = apt_etc("unclosed", &[("sources.list", list)]);
    let started = std::time::Instant::now();
    assert_eq!(first_mirror(&apt), None);
    assert!(!run("debian_sources_have_backports", &apt).0);
    assert!(started.elapsed() < std::time::Duration::from_secs(10));
}
