//! Textures read the UV set they name (glTF `texCoord`): a mesh with two sets, whose set 0
//! points at a texture's red half and set 1 at its green half, shows green exactly where its
//! material's slot names set 1: in the G-buffer (emissive), the forward pass of blended
//! materials, and the alpha test of masked ones (depth prepass and G-buffer). A mesh with one
//! set reads it for both.

use glam::{Mat4, Vec2, Vec3, Vec4};
use renderer::preset::Preset;
use renderer::{
    AlphaMode, Camera, ColorSpace, MaterialDesc, MeshData, Movability, ObjectDesc, Renderer, SamplerDesc, TextureData,
    TextureRef, WrapMode, primitives,
};

/// Left column red and transparent, right column green and opaque; nearest, clamped.
fn halves() -> TextureData {
    let (red, green) = ([255, 0, 0, 0], [0, 255, 0, 255]);
    TextureData {
        label: "halves".into(),
        width: 2,
        height: 2,
        rgba8: [red, green, red, green].concat(),
        color_space: ColorSpace::Srgb,
        sampler: SamplerDesc {
            wrap_u: WrapMode::ClampToEdge,
            wrap_v: WrapMode::ClampToEdge,
            mag_linear: false,
            min_linear: false,
            mipmaps: false,
            mipmap_linear: false,
        },
        compressed: None,
    }
}

/// A plane whose set 0 is the texture's left half everywhere and set 1 its right half; with
/// `second_set` false it has only set 0.
fn plane(second_set: bool) -> MeshData {
    let mut mesh = primitives::plane(2.0, 1.0);
    let n = mesh.positions.len();
    mesh.uv0 = vec![Vec2::new(0.25, 0.5); n];
    mesh.uv1 = if second_set { vec![Vec2::new(0.75, 0.5); n] } else { Vec::new() };
    mesh
}

/// The centre pixel of the plane seen from above with `material` (whose texture slots read
/// `tex_coord`), on a renderer of the given tier.
fn centre(portable: bool, second_set: bool, material: impl Fn(TextureRef) -> MaterialDesc) -> Option<[u8; 3]> {
    let mut r: Renderer = renderer::headless::test_renderer(portable)?;
    r.settings = Preset::Reference.settings();
    let texture = r.scene.insert_texture(&halves()).expect("texture");
    let mesh = r.scene.insert_mesh(&plane(second_set)).expect("mesh");
    let material = r.scene.insert_material(material(TextureRef::new(texture))).expect("material");
    let desc = ObjectDesc {
        mesh,
        materials: vec![material],
        world_from_local: Mat4::IDENTITY,
        movability: Movability::Static,
        groups: 1,
    };
    r.scene.insert_object(desc).expect("object");
    let image = r.render_to_image(&Camera::look_at(Vec3::new(0.0, 3.0, 0.01), Vec3::ZERO), (32, 32)).expect("render");
    assert_eq!(r.gpu.error_count(), 0);
    let p = image.get_pixel(16, 16);
    Some([p[0], p[1], p[2]])
}

/// Black, glowing with the texture; `alpha_mode` as given.
fn glowing(texture: TextureRef, alpha_mode: AlphaMode) -> MaterialDesc {
    MaterialDesc {
        base_color: Vec4::new(0.0, 0.0, 0.0, 1.0),
        emissive: Vec3::ONE,
        emissive_texture: Some(texture),
        alpha_mode,
        ..MaterialDesc::default()
    }
}

fn is_green(p: [u8; 3]) -> bool {
    p[1] > 200 && p[0] < 40
}

fn is_red(p: [u8; 3]) -> bool {
    p[0] > 200 && p[1] < 40
}

fn set(texture: TextureRef, tex_coord: u32) -> TextureRef {
    TextureRef { tex_coord, ..texture }
}

#[test]
fn emissive_textures_read_the_uv_set_they_name_in_both_tiers() {
    for portable in [false, true] {
        let Some(second) = centre(portable, true, |t| glowing(set(t, 1), AlphaMode::Opaque)) else { return };
        let first = centre(portable, true, |t| glowing(set(t, 0), AlphaMode::Opaque)).expect("renderer");
        assert!(is_green(second), "portable {portable}: set 1 reads the green half, got {second:?}");
        assert!(is_red(first), "portable {portable}: set 0 reads the red half, got {first:?}");
    }
}

#[test]
fn blended_materials_read_the_uv_set_they_name() {
    let Some(second) = centre(false, true, |t| glowing(set(t, 1), AlphaMode::Blend)) else { return };
    assert!(is_green(second), "the forward pass reads set 1: {second:?}");
}

#[test]
fn the_alpha_test_reads_the_base_colour_texture_through_its_uv_set() {
    // Set 0 is transparent (cut away, the background shows), set 1 opaque green.
    let masked = |t: TextureRef| MaterialDesc {
        base_color_texture: Some(t),
        alpha_mode: AlphaMode::Mask { cutoff: 0.5 },
        ..glowing(t, AlphaMode::Opaque)
    };
    let Some(second) = centre(false, true, |t| masked(set(t, 1))) else { return };
    let first = centre(false, true, |t| masked(set(t, 0))).expect("renderer");
    assert!(is_green(second), "set 1 is opaque and glows green: {second:?}");
    assert!(!is_green(first) && !is_red(first), "set 0 is cut away: {first:?}");
}

#[test]
fn a_mesh_with_one_uv_set_reads_it_for_set_1() {
    let Some(p) = centre(false, false, |t| glowing(set(t, 1), AlphaMode::Opaque)) else { return };
    assert!(is_red(p), "without a second set, set 1 falls back to set 0: {p:?}");
}
