//! The GPU path draws the right image on every device: the per-bucket fallback for adapters
//! without `INDIRECT_FIRST_INSTANCE` against the normal indirect draws, normal maps on mirrored
//! instances, bounds that hold under shear, and singular transforms that never write NaN.

use glam::{Mat4, Quat, Vec3, Vec4};
use renderer::device::DeviceOptions;
use renderer::image_diff::{Tolerance, compare};
use renderer::{
    AlphaMode, Camera, ColorSpace, DebugView, LightDesc, MaterialDesc, MaterialId, MeshId, Movability, ObjectDesc,
    Renderer, SceneActor, TextureData, TextureRef, primitives,
};

/// A renderer on the CPU adapter with `options`, or `None` (with the reason) where this machine
/// has none; under CI a missing adapter fails instead.
fn renderer_with(options: DeviceOptions) -> Option<Renderer> {
    let gpu = renderer::headless::test_gpu(options)?;
    let mut r = Renderer::new(gpu).expect("the renderer starts on the CPU adapter");
    // Stable, cheap images: no temporal AO, no sky.
    r.settings.ao.enabled = false;
    r.settings.sky.enabled = false;
    Some(r)
}

fn renderer(force_portable: bool) -> Option<Renderer> {
    renderer_with(DeviceOptions { force_portable, ..DeviceOptions::default() })
}

fn object(r: &mut Renderer, mesh: MeshId, material: MaterialId, world_from_local: Mat4) -> renderer::ObjectId {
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

fn material(r: &mut Renderer, desc: MaterialDesc) -> MaterialId {
    r.scene.insert_material(desc).expect("material")
}

/// A scene that exercises every indirectly drawn pass: several meshes and materials (one
/// double-sided, one mirrored instance, one blended), a shadow-casting sun, on a ground plane.
fn build_mixed_scene(r: &mut Renderer) -> Camera {
    let meshes = [
        r.scene.insert_mesh(&primitives::cube(0.6)).expect("cube"),
        r.scene.insert_mesh(&primitives::sphere(0.4, 16, 10)).expect("sphere"),
        r.scene.insert_mesh(&primitives::plane(0.8, 1.0)).expect("plane"),
    ];
    let colors = [Vec3::new(0.8, 0.2, 0.1), Vec3::new(0.1, 0.7, 0.2), Vec3::new(0.2, 0.3, 0.9), Vec3::splat(0.7)];
    let materials: Vec<MaterialId> = colors
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let desc = MaterialDesc { base_color: c.extend(1.0), double_sided: i == 2, ..MaterialDesc::default() };
            material(r, desc)
        })
        .collect();
    let glass = material(
        r,
        MaterialDesc {
            base_color: Vec4::new(0.9, 0.9, 0.2, 0.5),
            alpha_mode: AlphaMode::Blend,
            ..MaterialDesc::default()
        },
    );
    let ground = r.scene.insert_mesh(&primitives::plane(12.0, 1.0)).expect("ground");
    object(r, ground, materials[3], Mat4::from_translation(Vec3::new(0.0, -0.6, -4.0)));
    for i in 0..18_usize {
        let (column, row) = (i % 6, i / 6);
        let at = Vec3::new(column as f32 * 0.9 - 2.25, (row as f32 - 1.0) * 0.7, -3.5 - row as f32 * 0.8);
        let turn = Mat4::from_rotation_x(0.5 + i as f32 * 0.3) * Mat4::from_rotation_y(i as f32 * 0.7);
        // Every fifth object is mirrored: it draws in the double-sided bucket.
        let mirror = if i % 5 == 4 { Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)) } else { Mat4::IDENTITY };
        object(r, meshes[i % 3], materials[(i / 2) % 3], Mat4::from_translation(at) * turn * mirror);
    }
    let sphere = meshes[1];
    object(r, sphere, glass, Mat4::from_translation(Vec3::new(0.4, 0.2, -2.2)));
    let sun = LightDesc::directional(Vec3::new(0.4, -1.0, -0.3), Vec3::ONE, 6.0);
    r.scene.insert_actor(SceneActor::Light(sun, Movability::Movable)).expect("sun");
    Camera::look_at(Vec3::new(0.0, 0.8, 1.0), Vec3::new(0.0, -0.2, -4.2))
}

/// Renders a few frames (so occlusion culling has a pyramid) and reads the last one back.
fn settle(r: &mut Renderer, camera: &Camera, size: (u32, u32)) -> image::RgbaImage {
    for _ in 0..2 {
        r.render(camera, size).expect("frame");
    }
    let image = r.render_to_image(camera, size).expect("image");
    r.wait_idle();
    image
}

/// Pixels whose colour differs between two images.
fn differing_pixels(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    a.pixels().zip(b.pixels()).filter(|(x, y)| x != y).count()
}

/// The same image with and without `INDIRECT_FIRST_INSTANCE`, in both tiers: the fallback
/// (one indirect draw per bucket, the bucket's start in a uniform) covers the depth prepass,
/// the G-buffer, the shadow cascades and picking. Without it, wgpu's indirect validation skips
/// every draw whose first instance is not 0, so all but the first bucket's objects vanish.
#[test]
fn draws_without_indirect_first_instance_match_the_normal_path() {
    let size = (128, 96);
    for force_portable in [false, true] {
        let tier = if force_portable { "portable" } else { "full" };
        let Some(mut normal) = renderer(force_portable) else { return };
        let fallback_options =
            DeviceOptions { force_portable, force_no_first_instance: true, ..DeviceOptions::default() };
        let Some(mut fallback) = renderer_with(fallback_options) else { return };
        assert!(!fallback.gpu.caps.indirect_first_instance, "{tier}: the fallback is forced");
        assert!(fallback.gpu.describe().contains("per-bucket"), "{}", fallback.gpu.describe());
        let camera = build_mixed_scene(&mut normal);
        build_mixed_scene(&mut fallback);
        let expected = settle(&mut normal, &camera, size);
        let actual = settle(&mut fallback, &camera, size);
        let (cmp, _) = compare(&actual, &expected, &Tolerance::default());
        let differing = differing_pixels(&actual, &expected);
        println!("{tier}: {differing} pixels differ, {cmp:?}; {}", fallback.gpu.describe());
        assert!(cmp.within(&Tolerance::default()) && cmp.max_delta_e < 3.0, "{tier}: {cmp:?}");
        let survivors = |r: &Renderer| r.stats().visible_instances + r.stats().occlusion_culled;
        assert_eq!(survivors(&fallback), survivors(&normal), "{tier}: the same frustum survivors");
        // The CPU-driven baseline draws directly, but its shadow cascades still go per bucket.
        fallback.settings.cpu_driven = true;
        let (cmp, _) = compare(&settle(&mut fallback, &camera, size), &expected, &Tolerance::default());
        assert!(cmp.within(&Tolerance::default()) && cmp.max_delta_e < 3.0, "{tier}, CPU-driven: {cmp:?}");
        fallback.settings.cpu_driven = false;
        // Picking draws the same buckets: both scenes, built alike, name the same object.
        let pixel = [size.0 / 2, size.1 / 2];
        let picked = fallback.pick_now(&camera, size, pixel).expect("pick");
        assert!(picked.is_some(), "{tier}: something is drawn at the centre");
        assert_eq!(picked, normal.pick_now(&camera, size, pixel).expect("pick"), "{tier}");
        assert_eq!(fallback.gpu.error_count(), 0, "{tier}: no wgpu validation errors");
        assert_eq!(normal.gpu.error_count(), 0, "{tier}: no wgpu validation errors");
    }
}

/// A flat normal map tilted toward +green (the bitangent), on a plane lit from that side.
/// Mirroring the plane across its tangent axis (scale -1 on x, as a glTF node may) leaves the
/// surface, its uv layout along the bitangent and the light where they were, so it must light
/// the same; with the bitangent's handedness taken from the mirrored axes instead, the tilt
/// flips away from the light and the plane goes dark.
#[test]
fn normal_maps_on_mirrored_instances_tilt_the_same_way() {
    let size = (64, 64);
    let Some(mut r) = renderer(false) else { return };
    // (0, 0.7, 0.7) in tangent space.
    let tilted = TextureData::solid("tilted normal", [128, 217, 217, 255], ColorSpace::Linear);
    let texture = r.scene.insert_texture(&tilted).expect("texture");
    let mapped = material(
        &mut r,
        MaterialDesc { normal_texture: Some(TextureRef::new(texture)), roughness: 0.6, ..MaterialDesc::default() },
    );
    let flat = material(&mut r, MaterialDesc { roughness: 0.6, ..MaterialDesc::default() });
    let plane = r.scene.insert_mesh(&primitives::plane(2.0, 1.0)).expect("plane");
    // The plane's bitangent, cross(n, t) * w, is world -Z: light grazing in from there.
    let sun = LightDesc { casts_shadows: false, ..LightDesc::directional(Vec3::new(0.0, -0.3, 0.95), Vec3::ONE, 5.0) };
    r.scene.insert_actor(SceneActor::Light(sun, Movability::Movable)).expect("sun");
    r.settings.ambient_intensity = 0.0;
    let camera = Camera::look_at(Vec3::new(0.0, 2.0, 1.0), Vec3::ZERO);
    let draw = |r: &mut Renderer, material: MaterialId, world_from_local: Mat4| {
        let id = object(r, plane, material, world_from_local);
        let image = settle(r, &camera, size);
        r.scene.remove_object(id).expect("remove");
        image
    };
    let plain = draw(&mut r, flat, Mat4::IDENTITY);
    let upright = draw(&mut r, mapped, Mat4::IDENTITY);
    let mirrored = draw(&mut r, mapped, Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)));
    let luma = |image: &image::RgbaImage| {
        let p = image.get_pixel(size.0 / 2, size.1 / 2);
        (u32::from(p[0]) + u32::from(p[1]) + u32::from(p[2])) / 3
    };
    println!("centre luma: plain {}, mapped {}, mirrored {}", luma(&plain), luma(&upright), luma(&mirrored));
    assert!(luma(&upright) > luma(&plain) + 40, "the map tilts the plane toward the light");
    let (cmp, _) = compare(&mirrored, &upright, &Tolerance::default());
    assert!(cmp.within(&Tolerance::default()), "the mirrored plane shades like the upright one: {cmp:?}");
    assert_eq!(r.gpu.error_count(), 0);
}

/// A non-uniform parent scale over a rotated child shears the world matrix: its longest column
/// then falls short of how far the object reaches. A sphere stretched that way (an ellipsoid
/// eight times as tall as wide) just above the top of the view, whose longest-column bound lies
/// wholly outside the frustum but whose lower end reaches into it, is drawn by both the
/// GPU-driven and the CPU-driven paths.
#[test]
fn sheared_objects_at_the_frustum_edge_are_drawn() {
    let size = (128, 128);
    let Some(mut r) = renderer(false) else { return };
    let camera = Camera::look_at(Vec3::ZERO, Vec3::new(0.0, 0.0, -1.0));
    let sphere = primitives::sphere(0.5, 24, 16);
    let (_, local_radius) = sphere.bounding_sphere();
    let mesh = r.scene.insert_mesh(&sphere).expect("sphere");
    let white = material(&mut r, MaterialDesc::default());
    let sun = LightDesc::directional(Vec3::new(0.2, -0.5, -1.0), Vec3::ONE, 5.0);
    r.scene.insert_actor(SceneActor::Light(sun, Movability::Movable)).expect("sun");
    let shear = Mat4::from_scale(Vec3::new(1.0, 8.0, 1.0)) * Mat4::from_rotation_z(std::f32::consts::FRAC_PI_4);
    let longest_column = (0..3).map(|i| shear.col(i).truncate().length()).fold(0.0_f32, f32::max);
    let old_radius = local_radius * longest_column;
    // Top frustum plane (n, d), inside where n.p + d >= 0: the centre goes where the
    // longest-column sphere misses the frustum by 0.1 m.
    let planes = renderer::camera::frustum_planes(camera.clip_from_world(size.0 as f32 / size.1 as f32));
    let top = planes[3];
    let z = -6.0;
    let y = (-(old_radius + 0.1) - top.z * z - top.w) / top.y;
    let world_from_local = Mat4::from_translation(Vec3::new(0.0, y, z)) * shear;
    let corners_inside = sphere
        .positions
        .iter()
        .map(|p| world_from_local.transform_point3(*p))
        .filter(|p| planes.iter().all(|plane| plane.truncate().dot(*p) + plane.w > 0.05))
        .count();
    assert!(corners_inside > 0, "the case needs vertices inside the view");
    let empty = settle(&mut r, &camera, size);
    object(&mut r, mesh, white, world_from_local);
    for cpu_driven in [false, true] {
        r.settings.cpu_driven = cpu_driven;
        let image = settle(&mut r, &camera, size);
        let drawn = differing_pixels(&image, &empty);
        println!("cpu_driven {cpu_driven}: {drawn} pixels show the sheared sphere");
        assert!(drawn >= 50, "cpu_driven {cpu_driven}: the sheared sphere is culled while on screen ({drawn} pixels)");
        assert_eq!(r.stats().visible_instances, 1, "cpu_driven {cpu_driven}");
    }
    assert_eq!(r.gpu.error_count(), 0);
}

/// A scale of 0 is valid in glTF and in the inspector. A cube with x scaled to 0 is a flat
/// square facing +-x: it must shade like a cube flattened to 1 mm (normal +x), not with the
/// NaN normals a division by its zero determinant gives, also through GTAO's temporal history.
/// A cube scaled to 0 on every axis draws nothing: the image equals one without it.
#[test]
fn singular_transforms_draw_without_nan() {
    let size = (96, 96);
    for force_portable in [false, true] {
        let tier = if force_portable { "portable" } else { "full" };
        let Some(mut r) = renderer(force_portable) else { return };
        let cube = r.scene.insert_mesh(&primitives::cube(1.0)).expect("cube");
        let ground = r.scene.insert_mesh(&primitives::plane(6.0, 1.0)).expect("ground");
        let red =
            material(&mut r, MaterialDesc { base_color: Vec4::new(0.8, 0.2, 0.1, 1.0), ..MaterialDesc::default() });
        let grey = material(&mut r, MaterialDesc::default());
        object(&mut r, ground, grey, Mat4::from_translation(Vec3::new(0.0, -0.5, 0.0)));
        let sun = LightDesc::directional(Vec3::new(-0.6, -1.0, -0.2), Vec3::ONE, 5.0);
        r.scene.insert_actor(SceneActor::Light(sun, Movability::Movable)).expect("sun");
        let camera = Camera::look_at(Vec3::new(3.0, 0.6, 0.8), Vec3::ZERO);
        let place = |scale: Vec3| Mat4::from_scale_rotation_translation(scale, Quat::IDENTITY, Vec3::ZERO);
        let frames = |r: &mut Renderer, view: DebugView| {
            r.settings.debug_view = view;
            // Several frames: NaN in the AO history would spread from frame to frame.
            for _ in 0..4 {
                r.render(&camera, size).expect("frame");
            }
            settle(r, &camera, size)
        };
        // Without AO first: its noise pattern turns from frame to frame, so only then do two
        // images of the same scene match to the pixel.
        let without = frames(&mut r, DebugView::Lit);
        let vanished = object(&mut r, cube, red, place(Vec3::ZERO));
        let with_zero = frames(&mut r, DebugView::Lit);
        assert_eq!(differing_pixels(&with_zero, &without), 0, "{tier}: a cube of scale 0 draws nothing");
        r.scene.remove_object(vanished).expect("remove");
        r.settings.ao.enabled = true;
        let thin = object(&mut r, cube, red, place(Vec3::new(1e-3, 1.0, 1.0)));
        let thin_lit = frames(&mut r, DebugView::Lit);
        let thin_normals = frames(&mut r, DebugView::Normals);
        r.scene.remove_object(thin).expect("remove");
        object(&mut r, cube, red, place(Vec3::new(0.0, 1.0, 1.0)));
        let flat_lit = frames(&mut r, DebugView::Lit);
        let flat_normals = frames(&mut r, DebugView::Normals);
        assert!(differing_pixels(&flat_lit, &without) > 500, "{tier}: the flat square is drawn");
        for (name, flat, thin) in [("lit", &flat_lit, &thin_lit), ("normals", &flat_normals, &thin_normals)] {
            let (cmp, _) = compare(flat, thin, &Tolerance::default());
            println!("{tier} {name}: {cmp:?}");
            assert!(cmp.within(&Tolerance::default()), "{tier} {name}: the flat cube shades like a thin one: {cmp:?}");
        }
        assert_eq!(r.gpu.error_count(), 0, "{tier}");
    }
}

/// The normal path's renderer and the forced fallback's, alike but for the feature.
fn normal_and_fallback(force_portable: bool) -> Option<(Renderer, Renderer)> {
    let normal = renderer(force_portable)?;
    let fallback =
        renderer_with(DeviceOptions { force_portable, force_no_first_instance: true, ..DeviceOptions::default() })?;
    assert!(!fallback.gpu.caps.indirect_first_instance, "the fallback is forced");
    Some((normal, fallback))
}

/// Inserts `count` new meshes (each its own section, so new buckets) with an object each.
fn add_meshes(r: &mut Renderer, count: usize, material: MaterialId) {
    for i in 0..count {
        let mesh = r.scene.insert_mesh(&primitives::cube(0.05 + i as f32 * 1e-3)).expect("cube");
        let at = Vec3::new((i % 10) as f32 * 0.3 - 1.35, (i / 10) as f32 * 0.25 - 0.4, -2.5);
        object(r, mesh, material, Mat4::from_translation(at));
    }
}

/// The fallback's uploads are what the normal path uploads, plus the draw bases, counted, when
/// they grow: a steady frame uploads nothing, adding or removing an object (which moves every
/// later bucket's start) uploads the same as the normal path, and growing past the section
/// capacity uploads exactly the new draw bases.
#[test]
fn fallback_uploads_are_small_and_counted() {
    let size = (64, 48);
    let Some((mut normal, mut fallback)) = normal_and_fallback(false) else { return };
    let camera = build_mixed_scene(&mut normal);
    build_mixed_scene(&mut fallback);
    let stride = u64::from(fallback.gpu.device.limits().min_uniform_buffer_offset_alignment).max(16);
    let bases = |sections: u64| (2 * sections + 1) * stride;
    let first = |r: &mut Renderer| r.render(&camera, size).expect("frame").bytes_uploaded;
    let (n, f) = (first(&mut normal), first(&mut fallback));
    assert_eq!(f, n + bases(64), "the first frame creates the draw bases of 64 sections");
    for _ in 0..2 {
        normal.render(&camera, size).expect("frame");
        fallback.render(&camera, size).expect("frame");
    }
    let steady = fallback.render(&camera, size).expect("frame");
    assert_eq!((steady.bytes_uploaded, steady.upload_writes), (0, 0), "a steady frame uploads nothing");
    let white = material(&mut normal, MaterialDesc::default());
    material(&mut fallback, MaterialDesc::default());
    let cube = |r: &mut Renderer| r.scene.insert_mesh(&primitives::cube(0.3)).expect("cube");
    let (cube_n, cube_f) = (cube(&mut normal), cube(&mut fallback));
    let at = Mat4::from_translation(Vec3::new(0.0, 0.0, -2.0));
    let ids = (object(&mut normal, cube_n, white, at), object(&mut fallback, cube_f, white, at));
    let frame = |r: &mut Renderer| r.render(&camera, size).expect("frame");
    let (n, f) = (frame(&mut normal), frame(&mut fallback));
    assert!(f.bytes_uploaded > 0, "the add is uploaded");
    assert_eq!((f.bytes_uploaded, f.upload_writes), (n.bytes_uploaded, n.upload_writes), "an add");
    normal.scene.remove_object(ids.0).expect("remove");
    fallback.scene.remove_object(ids.1).expect("remove");
    let (n, f) = (frame(&mut normal), frame(&mut fallback));
    assert_eq!((f.bytes_uploaded, f.upload_writes), (n.bytes_uploaded, n.upload_writes), "a remove");
    // 70 more meshes: past 64 sections, so the capacity doubles to 128.
    add_meshes(&mut normal, 70, white);
    add_meshes(&mut fallback, 70, white);
    let (n, f) = (frame(&mut normal), frame(&mut fallback));
    assert_eq!(f.bytes_uploaded, n.bytes_uploaded + bases(128), "growth uploads the new draw bases");
    assert_eq!(f.upload_writes, n.upload_writes + 1, "in one write");
    assert_eq!(fallback.gpu.error_count(), 0);
}

/// New buckets after the bind groups exist: both paths render, 70 meshes are added (so the
/// section capacity, the draw bases and the bucket offsets all grow), and the fallback still
/// draws what the normal path draws.
#[test]
fn fallback_draws_buckets_added_after_the_first_frames() {
    let size = (96, 72);
    for force_portable in [false, true] {
        let tier = if force_portable { "portable" } else { "full" };
        let Some((mut normal, mut fallback)) = normal_and_fallback(force_portable) else { return };
        let camera = build_mixed_scene(&mut normal);
        build_mixed_scene(&mut fallback);
        settle(&mut normal, &camera, size);
        let before = settle(&mut fallback, &camera, size);
        for r in [&mut normal, &mut fallback] {
            let red =
                material(r, MaterialDesc { base_color: Vec4::new(0.9, 0.1, 0.1, 1.0), ..MaterialDesc::default() });
            add_meshes(r, 70, red);
        }
        let expected = settle(&mut normal, &camera, size);
        let actual = settle(&mut fallback, &camera, size);
        assert!(differing_pixels(&expected, &before) > 200, "{tier}: the new meshes are on screen");
        let (cmp, _) = compare(&actual, &expected, &Tolerance::default());
        println!("{tier}: {} pixels differ, {cmp:?}", differing_pixels(&actual, &expected));
        assert!(cmp.within(&Tolerance::default()) && cmp.max_delta_e < 3.0, "{tier}: {cmp:?}");
        assert_eq!(fallback.gpu.error_count(), 0, "{tier}");
    }
}

/// A plane whose authored normals lie in the plane (+x) keeps its area under a scale of 0 on y
/// but loses its normals: the normal matrix maps +x to zero, and the shaders fall back to one
/// facing the camera. Seen from below (its back, double-sided) and lit from the camera's side,
/// it must light like the same plane with its true normals; flipping the camera-facing stand-in
/// as a back face's normal would turn it away from the light, and the plane would go black.
#[test]
fn missing_normals_face_the_camera_on_back_faces() {
    let size = (64, 64);
    let Some(mut r) = renderer(false) else { return };
    let sun = LightDesc { casts_shadows: false, ..LightDesc::directional(Vec3::new(0.0, 1.0, -0.3), Vec3::ONE, 5.0) };
    r.scene.insert_actor(SceneActor::Light(sun, Movability::Movable)).expect("sun");
    r.settings.ambient_intensity = 0.0;
    let two_sided = material(&mut r, MaterialDesc { double_sided: true, roughness: 0.8, ..MaterialDesc::default() });
    let true_normals = primitives::plane(2.0, 1.0);
    let no_normals = renderer::MeshData { normals: vec![Vec3::X; true_normals.normals.len()], ..true_normals.clone() };
    let camera = Camera::look_at(Vec3::new(0.0, -2.0, 0.6), Vec3::ZERO);
    let flat = Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0));
    let mut centre_luma = |mesh: &renderer::MeshData| {
        let mesh = r.scene.insert_mesh(mesh).expect("plane");
        let id = object(&mut r, mesh, two_sided, flat);
        let image = settle(&mut r, &camera, size);
        r.scene.remove_object(id).expect("remove");
        let p = image.get_pixel(size.0 / 2, size.1 / 2);
        (u32::from(p[0]) + u32::from(p[1]) + u32::from(p[2])) / 3
    };
    let (lit, stand_in) = (centre_luma(&true_normals), centre_luma(&no_normals));
    println!("centre luma: true normals {lit}, camera-facing stand-in {stand_in}");
    assert!(lit > 60, "the back of the plane faces the light");
    assert!(stand_in * 10 > lit * 7, "the stand-in normal faces the camera, lit like the true one");
    assert_eq!(r.gpu.error_count(), 0);
}

/// `FrameStats::draw_calls` counts what is issued: two indirect draws per geometry pass and
/// shadow cascade on the normal path, one per non-empty bucket in the fallback.
#[test]
fn draw_calls_count_one_per_bucket_in_the_fallback() {
    let size = (32, 32);
    let Some((mut normal, mut fallback)) = normal_and_fallback(false) else { return };
    let camera = Camera::look_at(Vec3::new(0.0, 1.0, 3.0), Vec3::ZERO);
    let mut last = None;
    for r in [&mut normal, &mut fallback] {
        let sun = LightDesc::directional(Vec3::new(0.3, -1.0, -0.2), Vec3::ONE, 5.0);
        r.scene.insert_actor(SceneActor::Light(sun, Movability::Movable)).expect("sun");
        let one_sided = material(r, MaterialDesc::default());
        let two_sided = material(r, MaterialDesc { double_sided: true, ..MaterialDesc::default() });
        let meshes = [primitives::cube(0.5), primitives::sphere(0.3, 8, 6), primitives::plane(1.0, 1.0)]
            .map(|mesh| r.scene.insert_mesh(&mesh).expect("mesh"));
        // Buckets (cube, one-sided), (sphere, one-sided), (plane, one-sided), (cube, two-sided).
        for (i, mesh) in meshes.into_iter().enumerate() {
            object(r, mesh, one_sided, Mat4::from_translation(Vec3::new(i as f32 - 1.0, 0.0, 0.0)));
        }
        last = Some(object(r, meshes[0], two_sided, Mat4::from_translation(Vec3::Y)));
    }
    let views = 2 + 4; // depth prepass, G-buffer, four cascades
    assert_eq!(normal.render(&camera, size).expect("frame").draw_calls, 2 * views);
    assert_eq!(fallback.render(&camera, size).expect("frame").draw_calls, 4 * views);
    fallback.scene.remove_object(last.expect("inserted")).expect("remove");
    assert_eq!(fallback.render(&camera, size).expect("frame").draw_calls, 3 * views, "an emptied bucket is skipped");
}

/// A mirrored instance at a scale whose raw determinant underflows to -0.0 (three factors of
/// 1e-16) still lands in the mirrored bucket: culling and the shader's winding come from the
/// same unit-scaled determinant, so it draws like the same cube mirrored at scale 1 instead
/// of inside out.
#[test]
fn tiny_mirrored_scales_cull_and_shade_like_mirrored_ones() {
    let size = (64, 64);
    let Some(mut r) = renderer(false) else { return };
    let sun = LightDesc::directional(Vec3::new(-0.6, -1.0, -0.2), Vec3::ONE, 5.0);
    r.scene.insert_actor(SceneActor::Light(sun, Movability::Movable)).expect("sun");
    let red = material(&mut r, MaterialDesc { base_color: Vec4::new(0.8, 0.2, 0.1, 1.0), ..MaterialDesc::default() });
    let camera = Camera::look_at(Vec3::new(2.0, 1.5, 2.5), Vec3::ZERO);
    let unit = r.scene.insert_mesh(&primitives::cube(1.0)).expect("cube");
    let mirrored = object(&mut r, unit, red, Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)));
    let expected = settle(&mut r, &camera, size);
    r.scene.remove_object(mirrored).expect("remove");
    let huge = r.scene.insert_mesh(&primitives::cube(1e16)).expect("huge cube");
    let tiny = Mat4::from_scale(Vec3::new(-1e-16, 1e-16, 1e-16));
    assert_eq!(tiny.determinant(), 0.0, "the raw determinant underflows");
    object(&mut r, huge, red, tiny);
    let actual = settle(&mut r, &camera, size);
    let (cmp, _) = compare(&expected, &actual, &Tolerance::default());
    assert!(cmp.within(&Tolerance::default()), "the tiny mirrored cube draws like the mirrored one: {cmp:?}");
    assert_eq!(r.gpu.error_count(), 0);
}
