//! KHR_materials_unlit: an unlit surface shows its base colour as it is, in the deferred path
//! and the forward (blended) one, in both tiers, whatever the light and the exposure; a lit
//! surface of the same colour does not.

use glam::{Mat4, Vec3, Vec4};
use renderer::preset::Preset;
use renderer::{AlphaMode, Camera, MaterialDesc, Movability, ObjectDesc, Renderer, primitives};

/// The base colour, 0.5 linear: 186 in gamma 2.2 (the reference preset's encoding).
const BASE: f32 = 0.5;
const ENCODED: u8 = 186;

/// The centre pixel of a plane of `material` seen from above under the reference preset (one
/// light, no tonemapping), at exposure `ev100` (the preset's own is unit exposure).
fn centre(portable: bool, material: MaterialDesc, ev100: Option<f32>) -> Option<[u8; 3]> {
    let mut r: Renderer = renderer::headless::test_renderer(portable)?;
    r.settings = Preset::Reference.settings();
    if let Some(ev100) = ev100 {
        r.settings.display.exposure_ev100 = Some(ev100);
    }
    for light in Preset::Reference.lights() {
        r.scene.insert_actor(renderer::SceneActor::Light(light, Movability::Static)).expect("light");
    }
    let mesh = r.scene.insert_mesh(&primitives::plane(2.0, 1.0)).expect("mesh");
    let material = r.scene.insert_material(material).expect("material");
    let desc = ObjectDesc {
        mesh,
        materials: vec![material],
        world_from_local: Mat4::IDENTITY,
        movability: Movability::Static,
        groups: 1,
    };
    r.scene.insert_object(desc).expect("object");
    let camera = Camera::look_at(Vec3::new(0.0, 3.0, 0.01), Vec3::ZERO);
    let image = r.render_to_image(&camera, (32, 32)).expect("render");
    assert_eq!(r.gpu.error_count(), 0);
    let p = image.get_pixel(16, 16);
    Some([p[0], p[1], p[2]])
}

fn grey(alpha_mode: AlphaMode, unlit: bool) -> MaterialDesc {
    MaterialDesc {
        base_color: Vec4::new(BASE, BASE, BASE, 1.0),
        metallic: 0.0,
        roughness: 0.2,
        alpha_mode,
        unlit,
        ..MaterialDesc::default()
    }
}

fn near(p: [u8; 3], value: u8) -> bool {
    p.iter().all(|&c| c.abs_diff(value) <= 2)
}

#[test]
fn unlit_surfaces_show_their_base_colour_in_both_tiers_and_paths() {
    for portable in [false, true] {
        for alpha_mode in [AlphaMode::Opaque, AlphaMode::Blend] {
            let Some(unlit) = centre(portable, grey(alpha_mode, true), None) else { return };
            let lit = centre(portable, grey(alpha_mode, false), None).expect("renderer");
            let what = format!("portable {portable}, {alpha_mode:?}");
            assert!(near(unlit, ENCODED), "{what}: unlit shows its base colour, got {unlit:?}");
            assert!(!near(lit, ENCODED), "{what}: the lit surface is shaded ({lit:?}), so the test means something");
        }
    }
}

#[test]
fn unlit_surfaces_look_the_same_at_any_exposure() {
    // EV100 12 darkens lit surfaces under a 3-lux light to black.
    let Some(bright) = centre(false, grey(AlphaMode::Opaque, true), Some(12.0)) else { return };
    assert!(near(bright, ENCODED), "deferred: {bright:?}");
    let blended = centre(false, grey(AlphaMode::Blend, true), Some(12.0)).expect("renderer");
    assert!(near(blended, ENCODED), "forward: {blended:?}");
    let lit = centre(false, grey(AlphaMode::Opaque, false), Some(12.0)).expect("renderer");
    assert!(lit.iter().all(|&c| c < 10), "lit goes dark at that exposure: {lit:?}");
}
