//! `kill -9` during a save or an autosave: a child process (this test binary run again on its
//! ignored child test) saves a large scene and its recovery file in a loop and is SIGKILLed at
//! random moments. After each kill both files parse and hold either the last generation the
//! child reported or the one it was writing, and the next open sweeps the temporaries away.

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use ecs_bridge::SceneFile;
use editor::core::{CreateKind, Editor, EditorCommand};
use editor::gui::files;

const CHILD_TEST: &str = "child_saves_and_autosaves_until_killed";
const PROJECT_ENV: &str = "KILL_SAVE_PROJECT";
const START_ENV: &str = "KILL_SAVE_START";
const ROUNDS: u32 = 6;
/// Starts the child's reports (libtest may print its own text before them on a line).
const MARK: &str = "kill_save: ";
/// 2^11 copies of a cube: about a megabyte of scene file, so a kill often lands mid-write.
const DOUBLINGS: u32 = 11;

fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

/// The entity that carries the generation in its name (`gen N`).
fn marker(ed: &Editor) -> Option<u64> {
    let e = ed.world.hierarchy_order().into_iter().find(|e| ed.world.name(*e).starts_with("gen "))?;
    ed.world.id_of(e)
}

/// Run by the parent test only: opens the project and saves, then autosaves, generation after
/// generation until it is killed, reporting each finished write on stdout.
#[test]
#[ignore = "the child process of kill_9_during_saves_leaves_the_previous_files_readable"]
fn child_saves_and_autosaves_until_killed() {
    let Some(root) = std::env::var_os(PROJECT_ENV).map(PathBuf::from) else {
        return;
    };
    let start: u64 = std::env::var(START_ENV).ok().and_then(|s| s.parse().ok()).expect("start generation");
    let mut ed = editor().expect("the child needs the renderer the parent has");
    ed.open_project(&root, None).expect("open");
    let id = marker(&ed).expect("marker entity");
    println!("{MARK}ready");
    for generation in start.. {
        ed.execute(EditorCommand::Rename { id, name: format!("gen {generation}") }).expect("rename");
        ed.execute(EditorCommand::Save).expect("save");
        println!("{MARK}saved {generation}");
        files::write_recovery(&ed).expect("autosave");
        println!("{MARK}autosaved {generation}");
    }
}

/// A tiny deterministic generator for the kill delays (the seed is printed).
struct Lcg(u64);

impl Lcg {
    fn next_below(&mut self, n: u64) -> u64 {
        self.0 = self.0.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 33) % n
    }
}

/// The file's generation, after checking it is the base scene with only the marker renamed.
fn generation(path: &Path, base: &SceneFile) -> u64 {
    let mut file = SceneFile::load(path).unwrap_or_else(|e| panic!("{} must stay readable: {e}", path.display()));
    let marker = file.entities.iter_mut().find(|e| e.name.starts_with("gen ")).expect("marker");
    let generation = marker.name["gen ".len()..].parse().expect("generation number");
    marker.name = "gen 0".into();
    file.viewpoint = None;
    assert!(file == *base, "{} is the scene of generation {generation}, nothing else", path.display());
    generation
}

fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| e.file_name().to_str().map(str::to_owned))
        .filter(|n| ecs_bridge::atomic_file::is_temporary_name(n))
        .collect()
}

/// What the child reported before it died.
#[derive(Default)]
struct Reports {
    saved: Option<u64>,
    autosaved: Option<u64>,
}

/// The child's report on a line of its output.
fn report(line: &str) -> Option<&str> {
    line.split_once(MARK).map(|(_, report)| report)
}

fn run_child_and_kill(root: &Path, start: u64, delay: Duration) -> Reports {
    let mut child = Command::new(std::env::current_exe().expect("test binary"))
        .args([CHILD_TEST, "--exact", "--ignored", "--nocapture", "--test-threads=1"])
        .env(PROJECT_ENV, root)
        .env(START_ENV, start.to_string())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn the child");
    let stdout = child.stdout.take().expect("stdout");
    let (tx, rx) = mpsc::channel();
    let reader = std::thread::spawn(move || {
        for line in std::io::BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let deadline = Instant::now() + Duration::from_secs(300);
    loop {
        let line = rx.recv_timeout(deadline.saturating_duration_since(Instant::now()));
        match line {
            Ok(line) if report(&line) == Some("ready") => break,
            Ok(_) => {}
            Err(e) => {
                let _ = child.kill();
                panic!("the child never got ready: {e:?} (exit: {:?})", child.wait());
            }
        }
    }
    std::thread::sleep(delay);
    child.kill().expect("SIGKILL the child"); // `Child::kill` is SIGKILL on Unix.
    let status = child.wait().expect("reap the child");
    assert!(!status.success(), "the child was killed, it did not finish");
    reader.join().expect("reader");
    let mut reports = Reports::default();
    for line in rx.try_iter() {
        let Some(report) = report(&line) else { continue };
        if let Some(n) = report.strip_prefix("saved ") {
            reports.saved = n.parse().ok();
        } else if let Some(n) = report.strip_prefix("autosaved ") {
            reports.autosaved = n.parse().ok();
        }
    }
    reports
}

/// Either the last generation finished (`reported`) or the next one, being written when the
/// child died; before any report this round, the round's previous file or its first write.
fn assert_old_or_new(what: &str, found: u64, reported: Option<u64>, previous: u64, start: u64) {
    let allowed = reported.map_or([previous, start], |n| [n, n + 1]);
    assert!(allowed.contains(&found), "{what}: generation {found}, expected one of {allowed:?}");
}

#[test]
fn kill_9_during_saves_leaves_the_previous_files_readable() {
    let Some(mut ed) = editor() else { return };
    let root = std::env::temp_dir().join(format!("editor-kill-save-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    ed.execute(EditorCommand::NewProject { path: root.clone(), overwrite: false }).expect("project");
    ed.execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: None }).expect("cube");
    for _ in 0..DOUBLINGS {
        let ids = ed.world.roots().into_iter().filter_map(|e| ed.world.id_of(e)).collect();
        ed.execute(EditorCommand::Duplicate { ids }).expect("duplicate");
    }
    ed.execute(EditorCommand::Create { kind: CreateKind::Empty, parent: None, position: None }).expect("marker");
    let id = ed.selection[0];
    ed.execute(EditorCommand::Rename { id, name: "gen 0".into() }).expect("rename");
    let scene_path = ed.save().expect("save");
    let recovery_path = files::write_recovery(&ed).expect("autosave");
    let mut base = SceneFile::load(&scene_path).expect("base");
    base.viewpoint = None;
    let bytes = std::fs::metadata(&scene_path).expect("size").len();
    assert!(bytes > 500_000, "a large scene: {bytes} bytes");

    let seed = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(1, |d| d.as_secs());
    eprintln!("kill_save: seed {seed}, scene {bytes} bytes");
    let mut rng = Lcg(seed);
    let (mut scene_generation, mut recovery_generation) = (0, 0);
    let mut kills_after_a_save = 0;
    for round in 0..ROUNDS {
        let start = scene_generation.max(recovery_generation) + 1;
        let delay = Duration::from_millis(20 + rng.next_below(400));
        let reports = run_child_and_kill(&root, start, delay);
        let stray = temporaries(scene_path.parent().expect("scenes")).len()
            + temporaries(recovery_path.parent().expect(".editor")).len();
        let found_scene = generation(&scene_path, &base);
        let found_recovery = generation(&recovery_path, &base);
        eprintln!(
            "round {round}: killed after {delay:?}; reported saved {:?} autosaved {:?}; files hold {found_scene} and \
             {found_recovery}; {stray} temporaries left",
            reports.saved, reports.autosaved
        );
        assert_old_or_new("scene", found_scene, reports.saved, scene_generation, start);
        assert_old_or_new("recovery", found_recovery, reports.autosaved, recovery_generation, start);
        kills_after_a_save += u32::from(reports.saved.is_some());
        (scene_generation, recovery_generation) = (found_scene, found_recovery);

        // The next open works and leaves no temporary behind.
        ecs_bridge::Project::open(&root).expect("the project opens");
        assert!(temporaries(&root.join("scenes")).is_empty() && temporaries(&root.join(".editor")).is_empty());
    }
    assert!(kills_after_a_save > 0, "at least one kill landed after the child had saved");
    ed.open_project(&root, None).expect("the editor opens the scene");
    assert_eq!(ed.world.len(), (1 << DOUBLINGS) + 1);
    files::restore_recovery(&mut ed).expect("the recovery file restores");
    assert_eq!(ed.world.len(), (1 << DOUBLINGS) + 1);
    let _ = std::fs::remove_dir_all(&root);
}
