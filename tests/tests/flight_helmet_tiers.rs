//! FlightHelmet (the textured model of the editor's starter set) renders the same in both
//! tiers: the portable tier's texture arrays and its isotropic material sampler must not
//! change the picture beyond the shared golden tolerance.

use std::path::Path;
use std::sync::Arc;

use ecs_bridge::import::{ImportLimits, import_file};
use ecs_bridge::instantiate::spawn_imported;
use ecs_bridge::{AssetLibrary, SyncSystem, TrackedWorld};
use glam::Vec3;
use renderer::{Camera, LightDesc, Movability, Renderer};
use workspace_tests::{Tolerance, artefact_dir, compare, cpu_renderer, workspace_root};

const SIZE: (u32, u32) = (256, 256);

fn helmet_image(portable: bool) -> Option<(image::RgbaImage, Renderer)> {
    let mut r = cpu_renderer(portable)?;
    let file = workspace_root().join("assets/models/FlightHelmet/FlightHelmet.gltf");
    let imported = import_file(&file, &ImportLimits::default()).expect("FlightHelmet imports");
    let mut world = TrackedWorld::new();
    let path = file.to_string_lossy().into_owned();
    spawn_imported(&mut world, &imported, &path, "helmet", None).expect("spawn");
    let mut assets = AssetLibrary::new(Path::new("/"));
    assets.add_model(&path, Arc::new(imported));
    let report = SyncSystem::new().sync(&mut world, &mut r.scene, &mut assets);
    assert!(report.errors.is_empty(), "{:?}", report.errors);
    r.scene.insert_light(LightDesc::directional(-Vec3::ONE, Vec3::ONE, 3.0), Movability::Static);
    // Three quarters from the front and a little above: visor, leather, hose and metal parts.
    let camera = Camera::look_at(Vec3::new(0.45, 0.45, 0.6), Vec3::new(0.0, 0.3, 0.0));
    let image = r.render_to_image(&camera, SIZE).expect("render");
    assert_eq!(r.gpu.error_count(), 0, "wgpu validation errors");
    Some((image, r))
}

#[test]
fn flight_helmet_looks_the_same_in_both_tiers() {
    let Some((full, _)) = helmet_image(false) else {
        return;
    };
    let Some((portable, _)) = helmet_image(true) else {
        return;
    };
    let dir = artefact_dir("flight_helmet");
    let _ = full.save(dir.join("full.png"));
    let _ = portable.save(dir.join("portable.png"));
    // The model covers a good part of the frame, so the comparison is about its textures.
    let background = full.get_pixel(0, 0);
    let covered = full.pixels().filter(|p| p.0.iter().zip(background.0).any(|(a, b)| a.abs_diff(b) > 8)).count();
    assert!(covered > (SIZE.0 * SIZE.1 / 5) as usize, "the helmet covers only {covered} px");
    let tolerance = Tolerance::default();
    let (cmp, diff) = compare(&full, &portable, &tolerance);
    let _ = diff.save(dir.join("diff.png"));
    assert!(cmp.within(&tolerance), "tiers differ on FlightHelmet: {cmp:?} (see {})", dir.display());
}
