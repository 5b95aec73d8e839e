//! Features the reference preset needed, on a software device: blended instances drawn back to
//! front whatever their insertion order (blending on encoded values), and mirrored transforms
//! that keep their winding (front faces drawn, back faces culled).

use glam::{Mat4, Vec3, Vec4};
use renderer::preset::Preset;
use renderer::{AlphaMode, Camera, MaterialDesc, Movability, ObjectDesc, Renderer, primitives};

fn renderer() -> Option<Renderer> {
    let mut r = renderer::headless::test_renderer(false)?;
    r.settings = Preset::Reference.settings();
    Some(r)
}

fn plane(r: &mut Renderer, material: MaterialDesc, world_from_local: Mat4) {
    let mesh = r.scene.insert_mesh(&primitives::plane(2.0, 1.0)).expect("mesh");
    let material = r.scene.insert_material(material).expect("material");
    let desc =
        ObjectDesc { mesh, materials: vec![material], world_from_local, movability: Movability::Static, groups: 1 };
    r.scene.insert_object(desc).expect("object");
}

fn centre(r: &mut Renderer, eye: Vec3) -> [u8; 3] {
    let image = r.render_to_image(&Camera::look_at(eye, Vec3::ZERO), (32, 32)).expect("render");
    let p = image.get_pixel(16, 16);
    [p[0], p[1], p[2]]
}

#[test]
fn blended_planes_draw_back_to_front_on_encoded_values() {
    let Some(mut r) = renderer() else { return };
    let glass = |colour: Vec3| MaterialDesc {
        base_color: Vec4::new(0.0, 0.0, 0.0, 0.5),
        emissive: colour,
        alpha_mode: AlphaMode::Blend,
        ..MaterialDesc::default()
    };
    // The nearer (red) plane is inserted first: only sorting puts it last.
    plane(&mut r, glass(Vec3::X), Mat4::from_translation(Vec3::new(0.0, 0.5, 0.0)));
    plane(&mut r, glass(Vec3::Z), Mat4::IDENTITY);
    let [red, green, blue] = centre(&mut r, Vec3::new(0.0, 3.0, 0.0));
    // Background 0.2, then blue at half: (0.1, 0.1, 0.6); then red at half: (0.55, 0.05, 0.3).
    let expect = |v: f32| (v * 255.0).round() as i32;
    for (got, want) in [(red, 0.55), (green, 0.05), (blue, 0.3)] {
        assert!((i32::from(got) - expect(want)).abs() <= 2, "got {:?}, want encoded blend", [red, green, blue]);
    }
    // From below, both single-sided planes show their back faces: culled, the background stays.
    assert_eq!(centre(&mut r, Vec3::new(0.0, -3.0, 0.0)), [51, 51, 51]);
    assert_eq!(r.gpu.error_count(), 0);
}

#[test]
fn mirrored_instances_keep_their_front_faces() {
    let Some(mut r) = renderer() else { return };
    r.scene.insert_light(renderer::LightDesc::directional(Vec3::NEG_Y, Vec3::ONE, 3.0), Movability::Static);
    plane(&mut r, MaterialDesc::default(), Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)));
    let above = centre(&mut r, Vec3::new(0.0, 3.0, 0.0));
    assert!(above[0] > 120, "the mirrored plane's front face is drawn and lit: {above:?}");
    assert_eq!(centre(&mut r, Vec3::new(0.0, -3.0, 0.0)), [51, 51, 51], "its back face is culled");
    assert_eq!(r.gpu.error_count(), 0);
}

#[test]
fn tonemappers_and_encodings_give_their_known_values() {
    use renderer::{OutputEncoding, Tonemapper};
    let Some(mut r) = renderer() else { return };
    // An unlit emissive plane of radiance 0.5 (base colour black, no light, no ambient).
    let glow = MaterialDesc {
        base_color: Vec4::new(0.0, 0.0, 0.0, 1.0),
        emissive: Vec3::splat(0.5),
        ..MaterialDesc::default()
    };
    plane(&mut r, glow, Mat4::IDENTITY);
    let mut value = |tonemapper, encoding| {
        r.settings.display.tonemapper = tonemapper;
        r.settings.display.encoding = encoding;
        centre(&mut r, Vec3::new(0.0, 3.0, 0.0))[0]
    };
    let near = |got: u8, want: f32| (f32::from(got) - want * 255.0).abs() <= 1.5;
    let none_gamma = value(Tonemapper::None, OutputEncoding::Gamma22);
    assert!(near(none_gamma, 0.5f32.powf(1.0 / 2.2)), "gamma 2.2: {none_gamma}");
    let none_srgb = value(Tonemapper::None, OutputEncoding::Srgb);
    assert!(near(none_srgb, 1.055 * 0.5f32.powf(1.0 / 2.4) - 0.055), "sRGB: {none_srgb}");
    // PBR Neutral below its compression start only subtracts the 0.04 offset.
    let neutral = value(Tonemapper::KhronosPbrNeutral, OutputEncoding::Gamma22);
    assert!(near(neutral, 0.46f32.powf(1.0 / 2.2)), "PBR Neutral: {neutral}");
    let aces = value(Tonemapper::AcesFitted, OutputEncoding::Gamma22);
    let agx = value(Tonemapper::Agx, OutputEncoding::Gamma22);
    assert!(aces != none_gamma && agx != none_gamma && aces != agx, "ACES {aces}, AgX {agx}, none {none_gamma}");
    assert!((100..250).contains(&aces) && (100..250).contains(&agx), "ACES {aces}, AgX {agx}");
}
