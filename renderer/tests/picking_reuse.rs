//! GPU picking tells the truth about what the user clicked: an answer that arrives after the
//! clicked object was removed and its instance slot reused never names the newcomer (nor the
//! removed object), and blended surfaces are picked only where their alpha is visible, with
//! the nearest visible surface winning in front of and behind them.

use glam::{Mat4, Quat, Vec3, Vec4};
use renderer::{
    AlphaMode, Camera, ColorSpace, LightDesc, MaterialDesc, MaterialId, MeshId, Movability, ObjectDesc, ObjectId,
    Renderer, SamplerDesc, TextureData, TextureRef, primitives,
};

fn renderer() -> Option<Renderer> {
    renderer::headless::test_renderer(false)
}

const SIZE: (u32, u32) = (96, 64);

fn camera() -> Camera {
    Camera::look_at(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0))
}

fn place(r: &mut Renderer, mesh: MeshId, material: MaterialId, world_from_local: Mat4) -> ObjectId {
    r.scene
        .insert_object(ObjectDesc {
            mesh,
            materials: vec![material],
            world_from_local,
            movability: Movability::Movable,
            groups: 1,
        })
        .expect("object")
}

/// Pixel of a world point for the test camera at `SIZE`.
fn pixel_of(world: Vec3) -> [u32; 2] {
    let clip = camera().clip_from_world(SIZE.0 as f32 / SIZE.1 as f32) * world.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    [((ndc.x * 0.5 + 0.5) * SIZE.0 as f32) as u32, ((0.5 - ndc.y * 0.5) * SIZE.1 as f32) as u32]
}

/// Renders frames until the pick requested before them is answered.
fn answer(r: &mut Renderer) -> Option<ObjectId> {
    for _ in 0..10 {
        r.wait_idle();
        if let Some(result) = r.poll_pick() {
            return result.object;
        }
        r.render(&camera(), SIZE).expect("frame");
    }
    panic!("the pick was never answered");
}

#[test]
fn a_slot_reused_before_the_answer_never_names_the_newcomer() {
    let Some(mut r) = renderer() else { return };
    r.scene.insert_light(LightDesc::directional(Vec3::new(0.0, -1.0, -1.0), Vec3::ONE, 5.0), Movability::Movable);
    let cube = r.scene.insert_mesh(&primitives::cube(1.0)).expect("cube");
    let grey = r.scene.insert_material(MaterialDesc::default()).expect("material");
    let at = Mat4::from_translation(Vec3::new(0.0, 0.0, -4.0));
    let centre = pixel_of(Vec3::new(0.0, 0.0, -4.0));

    // The click's frame draws `old`; before its answer is read, `old` goes and `new` takes its
    // instance slot (the free list hands the slot straight back).
    let old = place(&mut r, cube, grey, at);
    r.request_pick(centre);
    r.render(&camera(), SIZE).expect("the pick frame");
    r.scene.remove_object(old).expect("remove");
    let new = place(&mut r, cube, grey, at);
    let picked = answer(&mut r);
    assert_ne!(picked, Some(new), "the pick frame drew the old object, not the newcomer in its slot");
    assert_eq!(picked, None, "the object clicked is gone: nothing is named");

    // The newcomer is picked once a frame has drawn it.
    assert_eq!(r.pick_now(&camera(), SIZE, centre).expect("pick"), Some(new));

    // An object whose instances are rebuilt between the frame and the answer (a material
    // change) is still the one named: it is the object that was drawn, and it still exists.
    let red = r
        .scene
        .insert_material(MaterialDesc { base_color: Vec4::new(1.0, 0.0, 0.0, 1.0), ..MaterialDesc::default() })
        .expect("material");
    r.request_pick(centre);
    r.render(&camera(), SIZE).expect("the pick frame");
    r.scene.set_object_material(new, 0, red).expect("rebuild");
    let other = place(&mut r, cube, grey, Mat4::from_translation(Vec3::new(0.0, 0.0, -9.0)));
    assert_eq!(answer(&mut r), Some(new), "still the object drawn there");
    assert_ne!(Some(other), Some(new));
}

/// A 16x1 texture: the left half fully transparent, the right half opaque (wide enough that
/// the portable tier's resampling into its texture arrays keeps the edge sharp).
fn half_transparent(r: &mut Renderer) -> renderer::TextureId {
    let rgba8 = (0..16).flat_map(|x| [255, 255, 255, if x < 8 { 0 } else { 255 }]).collect();
    let texture = TextureData {
        label: "half transparent".into(),
        width: 16,
        height: 1,
        rgba8,
        color_space: ColorSpace::Srgb,
        sampler: SamplerDesc { mag_linear: false, min_linear: false, mipmaps: false, ..SamplerDesc::default() },
        compressed: None,
    };
    r.scene.insert_texture(&texture).expect("texture")
}

#[test]
fn blended_surfaces_pick_only_where_their_alpha_is_visible() {
    let Some(mut r) = renderer() else { return };
    r.scene.insert_light(LightDesc::directional(Vec3::new(0.0, -1.0, -1.0), Vec3::ONE, 5.0), Movability::Movable);
    let plane = r.scene.insert_mesh(&primitives::plane(2.0, 1.0)).expect("plane");
    let cube = r.scene.insert_mesh(&primitives::cube(1.0)).expect("cube");
    let grey = r.scene.insert_material(MaterialDesc::default()).expect("material");
    let texture = half_transparent(&mut r);
    let glass = r
        .scene
        .insert_material(MaterialDesc {
            base_color_texture: Some(TextureRef::new(texture)),
            alpha_mode: AlphaMode::Blend,
            ..MaterialDesc::default()
        })
        .expect("material");
    // The quad faces the camera at z = -4: its left half (u < 0.5) is see-through.
    let facing = Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
    let quad = place(&mut r, plane, glass, Mat4::from_rotation_translation(facing, Vec3::new(0.0, 0.0, -4.0)));
    // An opaque cube behind the middle of the quad, behind both halves.
    let behind = place(&mut r, cube, grey, Mat4::from_translation(Vec3::new(0.0, 0.0, -6.0)));

    let pick = |r: &mut Renderer, p: Vec3| r.pick_now(&camera(), SIZE, pixel_of(p)).expect("pick");
    assert_eq!(pick(&mut r, Vec3::new(-0.2, 0.0, -4.0)), Some(behind), "through the transparent half: the cube");
    assert_eq!(pick(&mut r, Vec3::new(-0.8, 0.7, -4.0)), None, "through the transparent half: nothing");
    assert_eq!(pick(&mut r, Vec3::new(0.2, 0.0, -4.0)), Some(quad), "the opaque half in front of the cube");
    assert_eq!(pick(&mut r, Vec3::new(0.8, 0.7, -4.0)), Some(quad), "the opaque half over nothing");

    // An opaque object in front of the blended quad still wins over it.
    let front = place(
        &mut r,
        cube,
        grey,
        Mat4::from_scale_rotation_translation(Vec3::splat(0.3), Quat::IDENTITY, Vec3::new(0.5, 0.0, -3.0)),
    );
    assert_eq!(pick(&mut r, Vec3::new(0.5, 0.0, -3.0)), Some(front));

    // A fully transparent base colour factor leaves nothing to click anywhere on it.
    let clear = r
        .scene
        .insert_material(MaterialDesc {
            base_color: Vec4::new(1.0, 1.0, 1.0, 0.0),
            alpha_mode: AlphaMode::Blend,
            ..MaterialDesc::default()
        })
        .expect("material");
    r.scene.set_object_material(quad, 0, clear).expect("material");
    assert_eq!(pick(&mut r, Vec3::new(0.2, 0.0, -4.0)), Some(behind));
    assert_eq!(pick(&mut r, Vec3::new(0.8, 0.7, -4.0)), None);
}

/// A pick in flight when the scene is replaced (File > Open, restoring a recovery file) is
/// dropped: its slot number means nothing in the new scene.
#[test]
fn a_pick_in_flight_across_clear_scene_names_nothing_in_the_new_scene() {
    let Some(mut r) = renderer() else { return };
    let light = LightDesc::directional(Vec3::new(0.0, -1.0, -1.0), Vec3::ONE, 5.0);
    r.scene.insert_light(light, Movability::Movable);
    let cube = r.scene.insert_mesh(&primitives::cube(1.0)).expect("cube");
    let grey = r.scene.insert_material(MaterialDesc::default()).expect("material");
    let at = Mat4::from_translation(Vec3::new(0.0, 0.0, -4.0));
    let centre = pixel_of(Vec3::new(0.0, 0.0, -4.0));
    place(&mut r, cube, grey, at);
    r.request_pick(centre);
    r.render(&camera(), SIZE).expect("the pick frame");

    r.clear_scene().expect("a new scene");
    r.scene.insert_light(light, Movability::Movable);
    let cube = r.scene.insert_mesh(&primitives::cube(1.0)).expect("cube");
    let grey = r.scene.insert_material(MaterialDesc::default()).expect("material");
    let newcomer = place(&mut r, cube, grey, at);
    for _ in 0..5 {
        r.wait_idle();
        if let Some(result) = r.poll_pick() {
            assert_ne!(result.object, Some(newcomer), "the old scene's click never names a new object");
        }
        r.render(&camera(), SIZE).expect("frame");
    }
    assert!(!r.pick_pending(), "nothing is left waiting");
    assert_eq!(r.pick_now(&camera(), SIZE, centre).expect("pick"), Some(newcomer), "new clicks work");
}
