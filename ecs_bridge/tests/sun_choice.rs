//! The sun (the one shadowed directional light, also the sky's sun) is chosen by a rule the
//! user can see and keep: the highest illuminance among shadow-casting directional lights,
//! ties to the entity created first. Edits that re-create a renderer light (every edit of a
//! Static light, hiding and showing) move it to another slot but never hand the sun over.

use renderer::{LightKind, Renderer};

use ecs_bridge::{
    AssetLibrary, EntityRecord, Light, LightKindDef, LightRecord, MovabilityDef, RenderLink, SyncSystem, TrackedWorld,
};

fn renderer() -> Option<Renderer> {
    renderer::headless::test_renderer(false)
}

fn directional(name: &str, lux: f32, movability: MovabilityDef) -> EntityRecord {
    let mut r = EntityRecord::named(0, name);
    r.rotation = glam::Quat::from_rotation_x(-1.0).to_array();
    r.light = Some(LightRecord {
        kind: LightKindDef::Directional { illuminance_lux: lux },
        color: [1.0; 3],
        casts_shadows: true,
    });
    r.movability = movability;
    r
}

struct Bench {
    r: Renderer,
    world: TrackedWorld,
    assets: AssetLibrary,
    sync: SyncSystem,
}

impl Bench {
    fn sync(&mut self) {
        let report = self.sync.sync(&mut self.world, &mut self.r.scene, &mut self.assets);
        assert!(report.errors.is_empty(), "{:?}", report.errors);
    }

    /// The entity whose renderer light is the sun.
    fn sun(&self) -> Option<hecs::Entity> {
        let sun = self.r.scene.sun_light_id()?;
        let world = self.world.world();
        world.query::<&RenderLink>().iter().find(|(_, link)| link.light == Some(sun)).map(|(e, _)| e)
    }

    fn set_lux(&mut self, e: hecs::Entity, lux: f32) {
        let mut light: Light = self.world.get(e).expect("light");
        light.kind = LightKind::Directional { illuminance_lux: lux };
        self.world.set_light(e, Some(light)).expect("edit");
        self.sync();
    }
}

#[test]
fn the_sun_is_the_brightest_shadowed_directional_light_ties_to_the_older_entity() {
    let Some(r) = renderer() else { return };
    let mut b = Bench {
        r,
        world: TrackedWorld::new(),
        assets: AssetLibrary::new(std::env::temp_dir()),
        sync: SyncSystem::new(),
    };
    let fixed = b.world.spawn(directional("fixed sun", 10.0, MovabilityDef::Static)).expect("spawn");
    let moving = b.world.spawn(directional("moving sun", 10.0, MovabilityDef::Movable)).expect("spawn");
    b.sync();
    assert_eq!(b.sun(), Some(fixed), "equal illuminance: the entity created first");

    // Hide the Static light, let another light take its renderer slot, show it again: it comes
    // back in a later slot than the Movable one, and is still the sun.
    b.world.set_visible(fixed, false).expect("hide");
    b.sync();
    assert_eq!(b.sun(), Some(moving), "the only shadowed directional light left");
    let mut lamp = EntityRecord::named(0, "lamp");
    lamp.light = Some(LightRecord {
        kind: LightKindDef::Point { intensity_cd: 5.0, range_m: 4.0 },
        color: [1.0; 3],
        casts_shadows: false,
    });
    b.world.spawn(lamp).expect("spawn");
    b.sync();
    b.world.set_visible(fixed, true).expect("show");
    b.sync();
    assert_eq!(b.sun(), Some(fixed), "slot order does not decide");

    // Editing the Static light (which re-creates it in the renderer) keeps it the sun.
    let mut light: Light = b.world.get(fixed).expect("light");
    light.color = glam::Vec3::new(1.0, 0.9, 0.8);
    b.world.set_light(fixed, Some(light)).expect("edit");
    b.sync();
    assert_eq!(b.sun(), Some(fixed), "an edit of the Static light keeps the sun");

    // The brighter light wins, whichever it is.
    b.set_lux(moving, 20.0);
    assert_eq!(b.sun(), Some(moving), "brighter");
    b.set_lux(fixed, 30.0);
    assert_eq!(b.sun(), Some(fixed), "brighter again");

    // A light that casts no shadows is never the sun, however bright.
    let mut light: Light = b.world.get(fixed).expect("light");
    light.casts_shadows = false;
    b.world.set_light(fixed, Some(light)).expect("edit");
    b.sync();
    assert_eq!(b.sun(), Some(moving));
}
