//! A resource refused at a device limit reaches the user: the sync logs it as an error naming
//! what was refused and which limit (with its value) refused it, the console holds the line
//! and the toast scanner raises it, while everything that fits keeps drawing.

use editor::core::{CreateKind, Editor, EditorCommand};
use editor::gui::console::{self, ConsoleState, Toasts};
use renderer::{AdapterPreference, GpuContext, Renderer, SceneLimits};

/// An editor whose scene may hold eight instances (1 KiB of instance table at 128 bytes an
/// instance; the material table's two 512-byte records fit it too).
fn editor_with_eight_instances() -> Option<Editor> {
    let gpu = match GpuContext::new_headless(AdapterPreference::Cpu) {
        Ok(gpu) => gpu,
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("skipping GPU test: no adapter ({e})");
            return None;
        }
        Err(e) => panic!("CI needs a GPU adapter (lavapipe): {e}"),
    };
    let limits = SceneLimits {
        bindless_textures: u32::MAX,
        texture_array_layers: u32::MAX,
        storage_binding_bytes: 1024,
        buffer_bytes: u64::MAX,
    };
    Some(Editor::new(Renderer::with_scene_limits(gpu, limits).expect("renderer")))
}

#[test]
fn an_object_past_the_instance_limit_is_reported_in_the_console_and_a_toast() {
    console::install_logger();
    let Some(mut ed) = editor_with_eight_instances() else { return };
    for i in 0..8 {
        ed.execute(EditorCommand::Create {
            kind: CreateKind::Cube,
            parent: None,
            position: Some([i as f32, 0.0, 0.0]),
        })
        .expect("create");
    }
    ed.frame((64, 64)).expect("frame");
    assert!(ed.last_sync.errors.is_empty(), "eight fit: {:?}", ed.last_sync.errors);
    ed.execute(EditorCommand::Create { kind: CreateKind::Cube, parent: None, position: Some([8.0, 0.0, 0.0]) })
        .expect("the command succeeds; the renderer refuses the object");
    ed.frame((64, 64)).expect("the frame still renders");
    assert_eq!(ed.renderer().expect("a renderer").scene.instance_count(), 8, "the eight others keep drawing");
    assert_eq!(ed.last_sync.errors.len(), 1, "{:?}", ed.last_sync.errors);
    let message = &ed.last_sync.errors[0];
    for part in ["Cube", "refused", "the instance table", "max_storage_buffer_binding_size = 1024 bytes"] {
        assert!(message.contains(part), "'{message}' should say '{part}'");
    }

    let logged: Vec<_> = console::entries().into_iter().filter(|l| l.message == *message).collect();
    assert_eq!(logged.len(), 1, "the console shows it once");
    assert_eq!(logged[0].level, log::Level::Error, "an error, so that a toast is raised");
    let mut toasts = Toasts::default();
    toasts.scan_log(&mut ConsoleState::default());
    assert!(toasts.texts().contains(&message.as_str()), "toasts: {:?}", toasts.texts());
    assert_eq!(ed.renderer().expect("a renderer").gpu.error_count(), 0, "no wgpu error");
}
