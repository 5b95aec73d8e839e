//! What the shell tells the user it must tell truthfully, in an egui_kittest harness over a
//! headless `Editor` on the CPU adapter: an uncaptured wgpu error reaches the Console panel and
//! a toast (once, with its count, however often it repeats), and the inspector of a
//! directional light says whether it is the sun and by which rule.

use editor::core::{CreateKind, Editor, EditorCommand, SelectMode};
use editor::gui::console::{self, ConsoleState, console_ui};
use editor::gui::inspector::{InspectorState, inspector_ui};
use editor::gui::{GuiState, shell_ui};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;

/// A headless editor on the CPU adapter (see `renderer::headless::test_renderer`).
fn editor() -> Option<Editor> {
    renderer::headless::test_renderer(false).map(Editor::new)
}

/// A deliberately invalid wgpu call outside any error scope: a buffer both mapped for reading
/// and for writing, which WebGPU forbids. wgpu reports it to the uncaptured-error handler.
fn provoke_uncaptured_error(ed: &Editor, label: &str) {
    let _ = ed.renderer().expect("a renderer").gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: 16,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::MAP_WRITE,
        mapped_at_creation: false,
    });
}

#[test]
fn an_uncaptured_gpu_error_every_frame_shows_once_in_the_console_and_one_toast() {
    let Some(ed) = editor() else { return };
    // Console lines are process-wide: this test's error is told apart by its buffer label.
    const LABEL: &str = "trust-ui provoked buffer";
    let mut h = Harness::builder()
        .with_size([1280.0, 720.0])
        .with_accessibility_check(false)
        .build_ui_state(|ui, s: &mut (Editor, GuiState)| shell_ui(ui, &mut s.0, &mut s.1), (ed, GuiState::new(None)));
    h.run_steps(2);
    const FRAMES: u64 = 6;
    for _ in 0..FRAMES {
        provoke_uncaptured_error(&h.state().0, LABEL);
        h.run_steps(1);
    }
    assert!(
        h.state().0.renderer().expect("a renderer").gpu.error_count() >= FRAMES as usize,
        "wgpu reported the invalid calls"
    );

    let lines: Vec<console::LogLine> = console::entries().into_iter().filter(|l| l.message.contains(LABEL)).collect();
    assert_eq!(lines.len(), 1, "one console line for the repeated error: {lines:?}");
    assert_eq!(lines[0].level, log::Level::Error);
    assert_eq!(lines[0].count, FRAMES, "the line counts every occurrence");

    let toasts: Vec<String> =
        h.state().1.panels.toasts.texts().into_iter().filter(|t| t.contains(LABEL)).map(str::to_owned).collect();
    assert_eq!(toasts.len(), 1, "one toast, not one per frame: {toasts:?}");
    // On screen: the toast (its text) and the Console panel's row ("ERROR wgpu: ...").
    let shown: Vec<String> = h.query_all_by_label_contains(LABEL).filter_map(|n| n.value()).collect();
    let drawn_toasts = shown.iter().filter(|text| !text.starts_with("ERROR")).count();
    assert_eq!(drawn_toasts, 1, "one toast drawn: {shown:?}");

    // The Console panel lists it with its count.
    let mut panel = Harness::builder()
        .with_size([1600.0, 400.0])
        .build_ui_state(|ui, state: &mut ConsoleState| console_ui(ui, state), ConsoleState::default());
    panel.state_mut().search = LABEL.to_owned();
    panel.run();
    assert!(panel.query_by_label_contains(LABEL).is_some(), "the console panel shows the error");
    // The search keeps only this error's lines, so the count seen is its count.
    let count = format!("(×{FRAMES})");
    assert!(panel.query_by_label_contains(&count).is_some(), "with its count {count}");
}

#[test]
fn toasts_for_one_error_are_rate_limited_but_other_errors_still_toast() {
    let Some(ed) = editor() else { return };
    let mut gui = GuiState::new(None);
    for _ in 0..3 {
        provoke_uncaptured_error(&ed, "trust-ui first error");
        console::report_gpu_errors(&ed.renderer().expect("a renderer").gpu.uncaptured_errors);
        gui.panels.toasts.scan_log(&mut gui.panels.console);
    }
    provoke_uncaptured_error(&ed, "trust-ui second error");
    console::report_gpu_errors(&ed.renderer().expect("a renderer").gpu.uncaptured_errors);
    gui.panels.toasts.scan_log(&mut gui.panels.console);
    let texts = gui.panels.toasts.texts();
    assert_eq!(texts.iter().filter(|t| t.contains("trust-ui first error")).count(), 1, "{texts:?}");
    assert_eq!(texts.iter().filter(|t| t.contains("trust-ui second error")).count(), 1, "{texts:?}");
}

#[test]
fn the_inspector_of_a_directional_light_says_whether_it_is_the_sun() {
    let Some(mut ed) = editor() else { return };
    let create = |ed: &mut Editor| {
        ed.execute(EditorCommand::Create { kind: CreateKind::DirectionalLight, parent: None, position: None })
            .expect("create");
        ed.selection[0]
    };
    let first = create(&mut ed);
    let second = create(&mut ed);
    ed.sync_now();
    let inspect = |ed: Editor, id: u64| {
        let mut ed = ed;
        ed.execute(EditorCommand::Select { ids: vec![id], mode: SelectMode::Replace }).expect("select");
        let mut h = Harness::builder().with_size([480.0, 900.0]).build_ui_state(
            |ui, s: &mut (Editor, InspectorState)| inspector_ui(ui, &mut s.0, &mut s.1),
            (ed, InspectorState::default()),
        );
        h.run();
        let is_sun = h.query_by_label_contains("casts the sun's shadows").is_some();
        let not_sun = h.query_by_label_contains("not the sun").is_some();
        assert!(is_sun != not_sun, "the inspector says one or the other");
        (h.into_state().0, is_sun)
    };
    // Equal illuminance: the light created first is the sun.
    let (ed, is_sun) = inspect(ed, first);
    assert!(is_sun);
    let (mut ed, is_sun) = inspect(ed, second);
    assert!(!is_sun);
    // The brighter one wins.
    ed.execute(EditorCommand::SetField {
        id: second,
        field: "light.kind.Directional.illuminance_lux".into(),
        value: "50.0".into(),
    })
    .expect("brighter");
    ed.sync_now();
    let (ed, is_sun) = inspect(ed, second);
    assert!(is_sun);
    let (_, is_sun) = inspect(ed, first);
    assert!(!is_sun);
}
