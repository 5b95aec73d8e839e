//! The layered material extensions (KHR_materials_ior, _specular, _clearcoat, _sheen) change
//! what a surface reflects the way each extension says, in the deferred path (through the
//! G-buffer's layers target) and the forward (blended) one, in both tiers. A black sphere
//! under the reference preset's one light shows only specular light, so each layer's share
//! can be read from the image's summed channels.

use glam::{Mat4, Vec3, Vec4};
use renderer::preset::Preset;
use renderer::{AlphaMode, Camera, MaterialDesc, MaterialLayers, Movability, ObjectDesc, Renderer, primitives};

/// Sum of each channel over a 64x64 render of a unit sphere of `material` on black.
fn channel_sums(portable: bool, material: MaterialDesc) -> Option<[u64; 3]> {
    let mut r: Renderer = renderer::headless::test_renderer(portable)?;
    r.settings = Preset::Reference.settings();
    r.settings.display.background = Some([0.0; 3]);
    for light in Preset::Reference.lights() {
        r.scene.insert_actor(renderer::SceneActor::Light(light, Movability::Static)).expect("light");
    }
    let mesh = r.scene.insert_mesh(&primitives::sphere(1.0, 48, 24)).expect("mesh");
    let material = r.scene.insert_material(material).expect("material");
    let desc = ObjectDesc {
        mesh,
        materials: vec![material],
        world_from_local: Mat4::IDENTITY,
        movability: Movability::Static,
        groups: 1,
    };
    r.scene.insert_object(desc).expect("object");
    let camera = Camera::look_at(Vec3::new(0.0, 0.0, 3.5), Vec3::ZERO);
    let image = r.render_to_image(&camera, (64, 64)).expect("render");
    if let Some(dir) = std::env::var_os("LAYERS_DUMP") {
        static N: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        image.save(std::path::Path::new(&dir).join(format!("{n:02}.png"))).expect("dump");
    }
    assert_eq!(r.gpu.error_count(), 0);
    for status in r.shaders().statuses() {
        assert!(
            matches!(status.state, renderer::shader_library::ShaderState::Ok),
            "{}: {:?}",
            status.name,
            status.state
        );
    }
    let mut sums = [0u64; 3];
    for p in image.pixels() {
        for c in 0..3 {
            sums[c] += u64::from(p[c]);
        }
    }
    Some(sums)
}

/// A black dielectric (no diffuse light at all) with `layers`.
fn black(alpha_mode: AlphaMode, roughness: f32, layers: MaterialLayers) -> MaterialDesc {
    MaterialDesc {
        base_color: Vec4::new(0.0, 0.0, 0.0, 1.0),
        metallic: 0.0,
        roughness,
        alpha_mode,
        layers,
        ..MaterialDesc::default()
    }
}

fn total(s: [u64; 3]) -> u64 {
    s.iter().sum()
}

/// Runs `check` for both tiers and both paths; false when no adapter exists.
fn each_path(mut check: impl FnMut(&dyn Fn(MaterialDesc) -> [u64; 3], AlphaMode, &str)) -> bool {
    if renderer::headless::test_renderer(false).is_none() {
        return false;
    }
    for portable in [false, true] {
        for alpha_mode in [AlphaMode::Opaque, AlphaMode::Blend] {
            let render = |m: MaterialDesc| channel_sums(portable, m).expect("renderer");
            check(&render, alpha_mode, &format!("portable {portable}, {alpha_mode:?}"));
        }
    }
    true
}

#[test]
fn ior_and_specular_set_the_dielectric_reflection() {
    each_path(|render, mode, what| {
        let glass = total(render(black(mode, 0.3, MaterialLayers::default())));
        let dense = total(render(black(mode, 0.3, MaterialLayers { ior: 2.5, ..MaterialLayers::default() })));
        let none = total(render(black(mode, 0.3, MaterialLayers { specular: 0.0, ..MaterialLayers::default() })));
        // F0 0.04 at ior 1.5, 0.18 at 2.5 (the highlight's core saturates either way);
        // specular 0 removes the lobe.
        assert!(glass > 200, "{what}: the default dielectric shows a highlight ({glass})");
        assert!(dense * 2 > glass * 3, "{what}: ior 2.5 reflects more than 1.5 ({dense} vs {glass})");
        assert!(none * 20 < glass, "{what}: specular 0 reflects nothing ({none} vs {glass})");
        let red =
            render(black(mode, 0.3, MaterialLayers { specular_color: Vec3::new(1.0, 0.0, 0.0), ..Default::default() }));
        assert!(red[0] > 5 * red[1].max(red[2]).max(1), "{what}: a red specular colour tints F0 ({red:?})");
    });
}

#[test]
fn a_clear_coat_adds_a_sharp_reflection_over_a_rough_base() {
    each_path(|render, mode, what| {
        let rough = total(render(black(mode, 1.0, MaterialLayers { specular: 0.0, ..Default::default() })));
        let coated = MaterialLayers { specular: 0.0, clearcoat: 1.0, clearcoat_roughness: 0.1, ..Default::default() };
        let coat = total(render(black(mode, 1.0, coated)));
        assert!(coat > rough + 100, "{what}: the coat reflects the light ({coat} vs {rough})");
        let half = total(render(black(mode, 1.0, MaterialLayers { clearcoat: 0.5, ..coated })));
        assert!(half < coat && half > rough, "{what}: coat strength scales it ({rough} < {half} < {coat})");
    });
}

#[test]
fn sheen_adds_its_colour() {
    each_path(|render, mode, what| {
        let sheen = MaterialLayers {
            specular: 0.0,
            sheen_color: Vec3::new(0.0, 1.0, 0.0),
            sheen_roughness: 0.5,
            ..Default::default()
        };
        let s = render(black(mode, 0.5, sheen));
        assert!(s[1] > 500, "{what}: the sheen shows ({s:?})");
        assert!(s[1] > 5 * s[0].max(s[2]).max(1), "{what}: in its colour ({s:?})");
    });
}
