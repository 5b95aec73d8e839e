//! The scene at its limits. A renderer whose caps are lowered far below the device's (a few
//! textures, layers, instances, pool bytes) so that reaching them is cheap: the one resource
//! that does not fit is refused with `SceneError::Limit` naming the limit and its value,
//! everything else keeps drawing (read back from the image), nothing panics and wgpu reports
//! no error. Removed resources free their slots for the next insert and return their memory.

use glam::{Mat4, Vec3, Vec4};
use renderer::{
    AdapterPreference, Camera, ColorSpace, GpuContext, Limit, MaterialDesc, MaterialId, MeshId, Movability, ObjectDesc,
    ObjectId, Renderer, SceneError, SceneLimits, TextureData, TextureRef, primitives,
};

const SIZE: (u32, u32) = (160, 40);
/// Where the test objects stand: one metre apart along x, in front of the camera.
const SPACING_M: f32 = 1.0;
const DEPTH_M: f32 = -3.0;

/// Caps no device is below: each test lowers the one it reaches.
fn unlimited() -> SceneLimits {
    SceneLimits {
        bindless_textures: u32::MAX,
        texture_array_layers: u32::MAX,
        storage_binding_bytes: u64::MAX,
        buffer_bytes: u64::MAX,
    }
}

/// A renderer on the CPU adapter with `limits`, showing emission only: no sky, ambient or
/// AO, unit exposure, no tonemapping, a black background.
fn renderer(portable: bool, limits: SceneLimits) -> Option<Renderer> {
    let gpu = match GpuContext::new_headless_with_tier(AdapterPreference::Cpu, portable) {
        Ok(gpu) => gpu,
        Err(e) if std::env::var_os("CI").is_none() => {
            eprintln!("skipping GPU test: no adapter ({e})");
            return None;
        }
        Err(e) => panic!("CI needs a GPU adapter (lavapipe): {e}"),
    };
    let mut r = Renderer::with_scene_limits(gpu, limits).expect("renderer");
    r.settings.sky.enabled = false;
    r.settings.ao.enabled = false;
    r.settings.ambient_intensity = 0.0;
    r.settings.display.tonemapper = renderer::Tonemapper::None;
    r.settings.display.exposure_ev100 = Some(renderer::output::UNIT_EXPOSURE_EV100);
    r.settings.display.background = Some([0.0; 3]);
    Some(r)
}

fn camera() -> Camera {
    Camera::look_at(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0))
}

/// The centre of test position `i` (of `count`).
fn position(i: usize, count: usize) -> Vec3 {
    Vec3::new((i as f32 - (count as f32 - 1.0) * 0.5) * SPACING_M, 0.0, DEPTH_M)
}

/// The colour of the output pixel where `world` projects.
fn colour_at(image: &image::RgbaImage, world: Vec3) -> [u8; 3] {
    let clip = camera().clip_from_world(SIZE.0 as f32 / SIZE.1 as f32) * world.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    let x = ((ndc.x * 0.5 + 0.5) * SIZE.0 as f32) as u32;
    let y = ((0.5 - ndc.y * 0.5) * SIZE.1 as f32) as u32;
    let p = image.get_pixel(x.min(SIZE.0 - 1), y.min(SIZE.1 - 1));
    [p[0], p[1], p[2]]
}

fn render(r: &mut Renderer) -> image::RgbaImage {
    r.render_to_image(&camera(), SIZE).expect("render")
}

fn assert_no_wgpu_errors(r: &Renderer) {
    let errors = r.gpu.uncaptured_errors.distinct();
    assert!(errors.is_empty(), "wgpu reported errors: {errors:?}");
}

/// A black material glowing `emissive`, optionally times an emissive texture.
fn glowing(emissive: Vec3, texture: Option<renderer::TextureId>) -> MaterialDesc {
    MaterialDesc {
        base_color: Vec4::new(0.0, 0.0, 0.0, 1.0),
        emissive,
        emissive_texture: texture.map(TextureRef::new),
        ..MaterialDesc::default()
    }
}

fn place(r: &mut Renderer, mesh: MeshId, material: MaterialId, at: Vec3) -> Result<ObjectId, SceneError> {
    r.scene.insert_object(ObjectDesc {
        mesh,
        materials: vec![material],
        world_from_local: Mat4::from_translation(at),
        movability: Movability::Movable,
        groups: 1,
    })
}

const COLOURS: [[u8; 4]; 5] =
    [[255, 0, 0, 255], [0, 255, 0, 255], [0, 0, 255, 255], [255, 255, 0, 255], [0, 255, 255, 255]];

/// Five textures where four fit: the fifth is refused, its material draws with the default
/// (white) emission, the other four with their textures; freeing one makes room for it.
fn textures_past_the_cap(portable: bool) {
    let limits = SceneLimits { bindless_textures: 4, texture_array_layers: 4, ..unlimited() };
    let Some(mut r) = renderer(portable, limits) else { return };
    if !portable && !r.caps().bindless_textures {
        eprintln!("skipping: the adapter has no bindless textures");
        return;
    }
    let expected_limit = if portable { Limit::TextureArrayLayers } else { Limit::BindlessTextures };
    let mesh = r.scene.insert_mesh(&primitives::cube(0.6)).expect("mesh");
    let mut textures = Vec::new();
    for (i, rgba) in COLOURS.iter().enumerate() {
        let data = TextureData::solid(&format!("colour {i}"), *rgba, ColorSpace::Srgb);
        textures.push(r.scene.insert_texture(&data));
    }
    for t in &textures[..4] {
        assert!(t.is_ok(), "the first four fit: {t:?}");
    }
    let Err(SceneError::Limit(refused)) = &textures[4] else {
        panic!("the fifth texture is refused with a limit error, got {:?}", textures[4]);
    };
    assert_eq!((refused.limit, refused.value, refused.needed), (expected_limit, 4, 5));
    let message = refused.to_string();
    assert!(message.contains("texture 'colour 4'"), "names what was refused: {message}");
    assert!(message.contains(&format!("{} = 4", expected_limit.wgpu_name())), "names the limit: {message}");

    let mut materials = Vec::new();
    for t in &textures {
        let material = glowing(Vec3::ONE, t.as_ref().ok().copied());
        materials.push(r.scene.insert_material(material).expect("material"));
    }
    for (i, m) in materials.iter().enumerate() {
        place(&mut r, mesh, *m, position(i, 5)).expect("object");
    }
    let image = render(&mut r);
    for (i, rgba) in COLOURS.iter().enumerate().take(4) {
        assert_eq!(colour_at(&image, position(i, 5)), [rgba[0], rgba[1], rgba[2]], "object {i} keeps its texture");
    }
    assert_eq!(colour_at(&image, position(4, 5)), [255; 3], "the refused texture's material draws without it");

    // Freeing one texture makes room: the fifth now fits and shows.
    r.scene.set_material(materials[0], glowing(Vec3::ONE, None)).expect("drop texture 0");
    let first = textures[0].as_ref().copied().expect("texture 0");
    r.scene.remove_texture(first).expect("remove texture 0");
    let data = TextureData::solid("colour 4", COLOURS[4], ColorSpace::Srgb);
    let fifth = r.scene.insert_texture(&data).expect("the freed slot is reused");
    r.scene.set_material(materials[4], glowing(Vec3::ONE, Some(fifth))).expect("texture the fifth");
    let image = render(&mut r);
    assert_eq!(colour_at(&image, position(0, 5)), [255; 3]);
    assert_eq!(colour_at(&image, position(4, 5)), [0, 255, 255]);
    assert_no_wgpu_errors(&r);
}

#[test]
fn bindless_textures_past_the_cap_are_refused_and_the_rest_draws() {
    textures_past_the_cap(false);
}

#[test]
fn texture_array_layers_past_the_cap_are_refused_and_the_rest_draws() {
    textures_past_the_cap(true);
}

#[test]
fn instances_past_the_table_are_refused_and_the_rest_draws() {
    // 1 KiB holds eight 128-byte instances, three mesh sections and two 512-byte materials.
    let limits = SceneLimits { storage_binding_bytes: 1024, ..unlimited() };
    let Some(mut r) = renderer(false, limits) else { return };
    assert_eq!(r.scene.limits().max_instances(), 8);
    let mesh = r.scene.insert_mesh(&primitives::cube(0.6)).expect("mesh");
    let red = r.scene.insert_material(glowing(Vec3::X, None)).expect("material");
    let placed: Vec<Result<ObjectId, SceneError>> = (0..9).map(|i| place(&mut r, mesh, red, position(i, 9))).collect();
    assert!(placed[..8].iter().all(Result::is_ok), "eight fit: {placed:?}");
    let Err(SceneError::Limit(refused)) = &placed[8] else {
        panic!("the ninth object is refused, got {:?}", placed[8]);
    };
    assert_eq!((refused.limit, refused.value), (Limit::StorageBindingSize, 1024));
    assert!(refused.to_string().contains("the instance table"), "{refused}");
    assert_eq!(r.scene.instance_count(), 8);

    let image = render(&mut r);
    for i in 0..8 {
        assert_eq!(colour_at(&image, position(i, 9)), [255, 0, 0], "object {i} draws");
    }
    assert_eq!(colour_at(&image, position(8, 9)), [0; 3], "the refused object is not drawn");

    // The material table (two slots, one the default) and the sections (three) refuse too.
    assert!(matches!(r.scene.insert_material(glowing(Vec3::Z, None)), Err(SceneError::Limit(_))));
    assert_eq!(r.scene.limits().max_sections(), 3);
    r.scene.insert_mesh(&primitives::cube(0.3)).expect("second section");
    r.scene.insert_mesh(&primitives::cube(0.2)).expect("third section");
    assert!(matches!(r.scene.insert_mesh(&primitives::cube(0.1)), Err(SceneError::Limit(_))));

    // A removed object's slot is recycled.
    let first = placed[0].as_ref().copied().expect("first");
    r.scene.remove_object(first).expect("remove");
    place(&mut r, mesh, red, position(8, 9)).expect("the freed slot takes the ninth");
    let image = render(&mut r);
    assert_eq!(colour_at(&image, position(0, 9)), [0; 3]);
    assert_eq!(colour_at(&image, position(8, 9)), [255, 0, 0]);
    assert_no_wgpu_errors(&r);
}

#[test]
fn meshes_past_the_vertex_pool_are_refused_and_the_rest_draws() {
    // 100 packed vertices: four 24-vertex cubes fit, a fifth does not.
    let vertex = std::mem::size_of::<renderer::gpu_types::PackedVertex>() as u64;
    let limits = SceneLimits { buffer_bytes: 100 * vertex, ..unlimited() };
    let Some(mut r) = renderer(false, limits) else { return };
    let green = r.scene.insert_material(glowing(Vec3::Y, None)).expect("material");
    let meshes: Vec<Result<MeshId, SceneError>> =
        (0..5).map(|i| r.scene.insert_mesh(&primitives::cube(0.5 + 0.01 * i as f32))).collect();
    assert!(meshes[..4].iter().all(Result::is_ok), "four fit: {meshes:?}");
    let Err(SceneError::Limit(refused)) = &meshes[4] else {
        panic!("the fifth mesh is refused, got {:?}", meshes[4]);
    };
    assert_eq!((refused.limit, refused.value, refused.needed), (Limit::BufferSize, 100 * vertex, 5 * 24 * vertex));
    assert!(refused.to_string().contains("the vertex pool"), "{refused}");
    let before = r.scene.memory();
    assert_eq!(before.pool_used_bytes, 4 * (24 * vertex + 36 * 4), "the refused mesh left nothing in the pools");

    let objects: Vec<ObjectId> = meshes[..4]
        .iter()
        .enumerate()
        .map(|(i, mesh)| place(&mut r, *mesh.as_ref().expect("mesh"), green, position(i, 4)).expect("object"))
        .collect();
    let image = render(&mut r);
    for i in 0..4 {
        assert_eq!(colour_at(&image, position(i, 4)), [0, 255, 0], "mesh {i} draws");
    }
    // A removed mesh's range is recycled: the fifth fits once the fourth is gone.
    let last = *meshes[3].as_ref().expect("mesh");
    r.scene.remove_object(objects[3]).expect("object");
    r.scene.remove_mesh(last).expect("mesh");
    let fifth = r.scene.insert_mesh(&primitives::cube(0.54)).expect("the freed range takes the fifth");
    place(&mut r, fifth, green, position(3, 4)).expect("object");
    let image = render(&mut r);
    assert_eq!(colour_at(&image, position(3, 4)), [0, 255, 0]);
    assert_no_wgpu_errors(&r);
}

#[test]
fn removed_resources_return_their_memory() {
    let Some(mut r) = renderer(false, unlimited()) else { return };
    let start = r.scene.memory();
    // More vertices than the pool starts with: it grows, then shrinks back once empty.
    let big = primitives::sphere(0.5, 400, 200);
    assert!(big.positions.len() > 1 << 16);
    let mesh = r.scene.insert_mesh(&big).expect("big mesh");
    let texture = r.scene.insert_texture(&TextureData {
        label: "checker".into(),
        width: 64,
        height: 64,
        rgba8: vec![200; 64 * 64 * 4],
        color_space: ColorSpace::Srgb,
        sampler: renderer::SamplerDesc::default(),
        compressed: None,
    });
    let texture = texture.expect("texture");
    let material = r.scene.insert_material(glowing(Vec3::ONE, Some(texture))).expect("material");
    let object = place(&mut r, mesh, material, position(0, 1)).expect("object");
    render(&mut r);
    let loaded = r.scene.memory();
    assert!(loaded.buffer_bytes > start.buffer_bytes && loaded.texture_bytes > start.texture_bytes);

    r.scene.remove_object(object).expect("object");
    r.scene.remove_material(material).expect("material");
    r.scene.remove_texture(texture).expect("texture");
    r.scene.remove_mesh(mesh).expect("mesh");
    render(&mut r);
    let end = r.scene.memory();
    assert_eq!(end, start, "every buffer and texture is back where it started");
    assert_no_wgpu_errors(&r);
}

#[test]
fn the_device_bindless_array_refuses_the_texture_past_its_length() {
    // The device's own limits, not a lowered cap: 1024 textures fit the binding array.
    let Some(mut r) = renderer(false, unlimited()) else { return };
    if !r.caps().bindless_textures {
        eprintln!("skipping: the adapter has no bindless textures");
        return;
    }
    let length = r.scene.limits().bindless_textures;
    assert_eq!(length, renderer::device::MAX_BINDLESS_TEXTURES);
    for i in 0..length {
        let data = TextureData::solid(&format!("t{i}"), [255, 0, 0, 255], ColorSpace::Srgb);
        r.scene.insert_texture(&data).expect("fits the array");
    }
    let data = TextureData::solid("one too many", [255, 0, 0, 255], ColorSpace::Srgb);
    let refused = r.scene.insert_texture(&data);
    assert!(matches!(refused, Err(SceneError::Limit(ref e)) if e.limit == Limit::BindlessTextures), "{refused:?}");
    render(&mut r);
    assert_no_wgpu_errors(&r);
}
