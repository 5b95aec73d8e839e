// Atmosphere model (Hillaire 2020; mirrors renderer::gpu_types::GpuAtmosphere): participating
// media, ray/sphere tests, the LUT parameterisations and their look-ups. Distances in km,
// positions relative to the planet's centre, +y up. LUT radiance is for a unit-illuminance sun.
const ATMOSPHERE_PI: f32 = 3.14159265359;

struct Atmosphere {
    // planet radius, top radius, observer radius, Mie g.
    radii: vec4<f32>,
    // Rayleigh scattering rgb, w scale height.
    rayleigh_scattering: vec4<f32>,
    // Mie scattering, Mie extinction, scale height, unused.
    mie: vec4<f32>,
    // ozone absorption rgb, w peak altitude.
    ozone_absorption: vec4<f32>,
    // ground albedo rgb, w ozone half width.
    ground_albedo: vec4<f32>,
    // xyz toward the sun, w cos(disk radius).
    sun_direction: vec4<f32>,
    // sun colour * lux, w disk on.
    sun_illuminance: vec4<f32>,
    // enabled, sun light index, unused, unused.
    config: vec4<u32>,
};

struct Medium {
    scattering_rayleigh: vec3<f32>,
    scattering_mie: vec3<f32>,
    extinction: vec3<f32>,
};

fn sample_medium(atm: Atmosphere, radius_km: f32) -> Medium {
    let h = max(radius_km - atm.radii.x, 0.0);
    let rayleigh_density = exp(-h / atm.rayleigh_scattering.w);
    let mie_density = exp(-h / atm.mie.z);
    let ozone_density = max(0.0, 1.0 - abs(h - atm.ozone_absorption.w) / atm.ground_albedo.w);
    var m: Medium;
    m.scattering_rayleigh = atm.rayleigh_scattering.rgb * rayleigh_density;
    m.scattering_mie = vec3<f32>(atm.mie.x * mie_density);
    m.extinction = m.scattering_rayleigh + vec3<f32>(atm.mie.y * mie_density)
        + atm.ozone_absorption.rgb * ozone_density;
    return m;
}

// Distance to the nearest intersection ahead with a sphere at the origin, or -1.
fn ray_sphere(origin: vec3<f32>, dir: vec3<f32>, radius: f32) -> f32 {
    let b = dot(origin, dir);
    let c = dot(origin, origin) - radius * radius;
    let disc = b * b - c;
    if (disc < 0.0) {
        return -1.0;
    }
    let s = sqrt(disc);
    let near = -b - s;
    let far = -b + s;
    if (near > 0.0) {
        return near;
    }
    if (far > 0.0) {
        return far;
    }
    return -1.0;
}

fn rayleigh_phase(cos_theta: f32) -> f32 {
    return 3.0 / (16.0 * ATMOSPHERE_PI) * (1.0 + cos_theta * cos_theta);
}

// Cornette-Shanks, a better fit of Mie scattering than Henyey-Greenstein.
fn mie_phase(g: f32, cos_theta: f32) -> f32 {
    let k = 3.0 / (8.0 * ATMOSPHERE_PI) * (1.0 - g * g) / (2.0 + g * g);
    return k * (1.0 + cos_theta * cos_theta) / pow(max(1.0 + g * g - 2.0 * g * cos_theta, 1e-4), 1.5);
}

// Bruneton's transmittance parameterisation: (r, mu) <-> uv.
fn transmittance_uv(atm: Atmosphere, r: f32, mu: f32) -> vec2<f32> {
    let bottom = atm.radii.x;
    let top = atm.radii.y;
    let h = sqrt(top * top - bottom * bottom);
    let rho = sqrt(max(r * r - bottom * bottom, 0.0));
    let disc = r * r * (mu * mu - 1.0) + top * top;
    let d = max(0.0, -r * mu + sqrt(max(disc, 0.0)));
    let d_min = top - r;
    let d_max = rho + h;
    return vec2<f32>((d - d_min) / max(d_max - d_min, 1e-6), rho / h);
}

fn transmittance_r_mu(atm: Atmosphere, uv: vec2<f32>) -> vec2<f32> {
    let bottom = atm.radii.x;
    let top = atm.radii.y;
    let h = sqrt(top * top - bottom * bottom);
    let rho = h * uv.y;
    let r = sqrt(rho * rho + bottom * bottom);
    let d_min = top - r;
    let d_max = rho + h;
    let d = d_min + uv.x * (d_max - d_min);
    var mu = 1.0;
    if (d > 0.0) {
        mu = clamp((h * h - rho * rho - d * d) / (2.0 * r * d), -1.0, 1.0);
    }
    return vec2<f32>(r, mu);
}

fn sample_transmittance(atm: Atmosphere, lut: texture_2d<f32>, s: sampler, r: f32, mu: f32) -> vec3<f32> {
    return textureSampleLevel(lut, s, transmittance_uv(atm, r, mu), 0.0).rgb;
}

// Multiple-scattering LUT: u = cos(sun zenith) * 0.5 + 0.5, v = altitude / thickness.
fn multi_scattering_uv(atm: Atmosphere, r: f32, mu_sun: f32) -> vec2<f32> {
    let v = clamp((r - atm.radii.x) / (atm.radii.y - atm.radii.x), 0.0, 1.0);
    return vec2<f32>(clamp(mu_sun * 0.5 + 0.5, 0.0, 1.0), v);
}

// Sky-view LUT (Hillaire): v packs the view zenith angle non-linearly around the horizon,
// u = sqrt of the azimuth from the sun mapped to 0..1 (symmetric about the sun's plane).
fn sky_view_uv(atm: Atmosphere, r: f32, view_zenith_cos: f32, light_view_cos: f32, hits_ground: bool) -> vec2<f32> {
    let bottom = atm.radii.x;
    let horizon = sqrt(max(r * r - bottom * bottom, 0.0));
    let beta = acos(clamp(horizon / r, -1.0, 1.0));
    let zenith_horizon = ATMOSPHERE_PI - beta;
    let view_zenith = acos(clamp(view_zenith_cos, -1.0, 1.0));
    var v: f32;
    if (!hits_ground) {
        let coord = 1.0 - sqrt(max(1.0 - view_zenith / zenith_horizon, 0.0));
        v = coord * 0.5;
    } else {
        let coord = sqrt(clamp((view_zenith - zenith_horizon) / beta, 0.0, 1.0));
        v = coord * 0.5 + 0.5;
    }
    let u = sqrt(clamp(-light_view_cos * 0.5 + 0.5, 0.0, 1.0));
    return vec2<f32>(u, v);
}

// Inverse of sky_view_uv: (cos view zenith, cos azimuth from the sun).
fn sky_view_angles(atm: Atmosphere, r: f32, uv: vec2<f32>) -> vec2<f32> {
    let bottom = atm.radii.x;
    let horizon = sqrt(max(r * r - bottom * bottom, 0.0));
    let beta = acos(clamp(horizon / r, -1.0, 1.0));
    let zenith_horizon = ATMOSPHERE_PI - beta;
    var view_zenith: f32;
    if (uv.y < 0.5) {
        var coord = 1.0 - 2.0 * uv.y;
        coord = 1.0 - coord * coord;
        view_zenith = zenith_horizon * coord;
    } else {
        let coord = uv.y * 2.0 - 1.0;
        view_zenith = zenith_horizon + beta * coord * coord;
    }
    let coord = uv.x * uv.x;
    return vec2<f32>(cos(view_zenith), -(coord * 2.0 - 1.0));
}

// Sky radiance toward world direction `dir` for a unit sun, from the sky-view LUT.
fn sky_radiance_unit(atm: Atmosphere, lut: texture_2d<f32>, s: sampler, dir: vec3<f32>) -> vec3<f32> {
    let r = atm.radii.z;
    let origin = vec3<f32>(0.0, r, 0.0);
    let hits_ground = ray_sphere(origin, dir, atm.radii.x) > 0.0;
    let sun = atm.sun_direction.xyz;
    let view_h = dir.xz;
    let sun_h = sun.xz;
    var light_view_cos = 1.0;
    if (dot(view_h, view_h) > 1e-8 && dot(sun_h, sun_h) > 1e-8) {
        light_view_cos = dot(normalize(view_h), normalize(sun_h));
    }
    let uv = sky_view_uv(atm, r, dir.y, light_view_cos, hits_ground);
    return textureSampleLevel(lut, s, uv, 0.0).rgb;
}

// The sky toward `dir` in the scene's units, with the sun disk when `with_sun` is set.
fn sky_radiance(atm: Atmosphere, sky_view: texture_2d<f32>, transmittance: texture_2d<f32>, s: sampler, dir: vec3<f32>, with_sun: bool) -> vec3<f32> {
    var radiance = sky_radiance_unit(atm, sky_view, s, dir) * atm.sun_illuminance.rgb;
    let cos_sun = dot(dir, atm.sun_direction.xyz);
    let cos_disk = atm.sun_direction.w;
    // Antialiasing band just inside the disk's edge.
    let band = (1.0 - cos_disk) * 0.3;
    if (with_sun && atm.sun_illuminance.w > 0.5 && cos_sun > cos_disk - band) {
        let origin = vec3<f32>(0.0, atm.radii.z, 0.0);
        if (ray_sphere(origin, dir, atm.radii.x) < 0.0) {
            // Radiance of a uniform disk of this solid angle, limb-darkened.
            let solid_angle = 2.0 * ATMOSPHERE_PI * (1.0 - cos_disk);
            let t = sample_transmittance(atm, transmittance, s, atm.radii.z, dir.y);
            let sin_disk = sqrt(max(1.0 - cos_disk * cos_disk, 1e-8));
            let sin_view = sqrt(max(1.0 - cos_sun * cos_sun, 0.0));
            let x = clamp(sin_view / sin_disk, 0.0, 1.0);
            let limb = 0.6 + 0.4 * sqrt(1.0 - x * x);
            let edge = smoothstep(cos_disk - band, cos_disk + band, cos_sun);
            radiance = radiance + atm.sun_illuminance.rgb * t * limb * edge / solid_angle;
        }
    }
    return radiance;
}
