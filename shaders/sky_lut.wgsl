// Sky LUTs (Hillaire 2020), three fullscreen passes: `fs_transmittance` (256x64, optical depth
// to the top of the atmosphere), `fs_multi_scattering` (32x32, isotropic infinite-order
// scattering psi_ms = L2 / (1 - f_ms) from 64 directions) and `fs_sky_view` (192x108, single
// scattering plus psi_ms along view rays from the observer, and the lit ground below the
// horizon). Radiance is for a unit sun.
#import "common/fullscreen.inc.wgsl"
#import "common/atmosphere.inc.wgsl"

@group(0) @binding(0) var<uniform> atm: Atmosphere;
@group(0) @binding(1) var lut_sampler: sampler;
@group(0) @binding(2) var transmittance_lut: texture_2d<f32>;
@group(0) @binding(3) var multi_scattering_lut: texture_2d<f32>;

const TRANSMITTANCE_STEPS: u32 = 40u;
const MULTI_SCATTERING_STEPS: u32 = 20u;
const SKY_VIEW_STEPS: u32 = 30u;

@fragment
fn fs_transmittance(in: FullscreenOut) -> @location(0) vec4<f32> {
    let r_mu = transmittance_r_mu(atm, in.uv);
    let r = r_mu.x;
    let mu = r_mu.y;
    let origin = vec3<f32>(0.0, r, 0.0);
    let dir = vec3<f32>(sqrt(max(1.0 - mu * mu, 0.0)), mu, 0.0);
    let length_km = max(ray_sphere(origin, dir, atm.radii.y), 0.0);
    let dt = length_km / f32(TRANSMITTANCE_STEPS);
    var optical_depth = vec3<f32>(0.0);
    for (var i = 0u; i < TRANSMITTANCE_STEPS; i = i + 1u) {
        let p = origin + dir * (f32(i) + 0.5) * dt;
        optical_depth = optical_depth + sample_medium(atm, length(p)).extinction * dt;
    }
    return vec4<f32>(exp(-optical_depth), 1.0);
}

// Transmittance from `p` toward the sun, zero when the planet is in the way.
fn sun_transmittance(p: vec3<f32>, sun: vec3<f32>) -> vec3<f32> {
    let r = length(p);
    let up = p / r;
    if (ray_sphere(p, sun, atm.radii.x) > 0.0) {
        return vec3<f32>(0.0);
    }
    return sample_transmittance(atm, transmittance_lut, lut_sampler, r, dot(up, sun));
}

@fragment
fn fs_multi_scattering(in: FullscreenOut) -> @location(0) vec4<f32> {
    let mu_sun = in.uv.x * 2.0 - 1.0;
    let r = atm.radii.x + clamp(in.uv.y, 0.001, 0.999) * (atm.radii.y - atm.radii.x);
    let origin = vec3<f32>(0.0, r, 0.0);
    let sun = vec3<f32>(sqrt(max(1.0 - mu_sun * mu_sun, 0.0)), mu_sun, 0.0);
    var luminance = vec3<f32>(0.0);
    var f_ms = vec3<f32>(0.0);
    let sqrt_samples = 8u;
    for (var j = 0u; j < sqrt_samples; j = j + 1u) {
        for (var i = 0u; i < sqrt_samples; i = i + 1u) {
            // Uniform directions on the sphere.
            let u = (f32(i) + 0.5) / f32(sqrt_samples);
            let v = (f32(j) + 0.5) / f32(sqrt_samples);
            let cos_theta = 1.0 - 2.0 * v;
            let sin_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0));
            let phi = 2.0 * ATMOSPHERE_PI * u;
            let dir = vec3<f32>(sin_theta * cos(phi), cos_theta, sin_theta * sin(phi));
            let ground = ray_sphere(origin, dir, atm.radii.x);
            let top = ray_sphere(origin, dir, atm.radii.y);
            var length_km = max(top, 0.0);
            if (ground > 0.0) {
                length_km = ground;
            }
            let dt = length_km / f32(MULTI_SCATTERING_STEPS);
            var throughput = vec3<f32>(1.0);
            var l = vec3<f32>(0.0);
            var ms = vec3<f32>(0.0);
            for (var s = 0u; s < MULTI_SCATTERING_STEPS; s = s + 1u) {
                let p = origin + dir * (f32(s) + 0.5) * dt;
                let m = sample_medium(atm, length(p));
                let scattering = m.scattering_rayleigh + m.scattering_mie;
                let step_t = exp(-m.extinction * dt);
                let extinction = max(m.extinction, vec3<f32>(1e-7));
                // Isotropic phase for the second order.
                let in_scatter = sun_transmittance(p, sun) * scattering / (4.0 * ATMOSPHERE_PI);
                l = l + throughput * (in_scatter - in_scatter * step_t) / extinction;
                ms = ms + throughput * (scattering - scattering * step_t) / extinction;
                throughput = throughput * step_t;
            }
            if (ground > 0.0) {
                let p = origin + dir * ground;
                let n = normalize(p);
                let lit = sample_transmittance(atm, transmittance_lut, lut_sampler, length(p), dot(n, sun));
                l = l + throughput * lit * clamp(dot(n, sun), 0.0, 1.0) * atm.ground_albedo.rgb / ATMOSPHERE_PI;
            }
            luminance = luminance + l;
            f_ms = f_ms + ms;
        }
    }
    let n = f32(sqrt_samples * sqrt_samples);
    // Uniform sphere samples times the isotropic phase: the mean.
    let l2 = luminance / n;
    let f = f_ms / n;
    return vec4<f32>(l2 / max(vec3<f32>(1.0) - f, vec3<f32>(1e-3)), 1.0);
}

@fragment
fn fs_sky_view(in: FullscreenOut) -> @location(0) vec4<f32> {
    let r = atm.radii.z;
    let origin = vec3<f32>(0.0, r, 0.0);
    let angles = sky_view_angles(atm, r, in.uv);
    let cos_zenith = angles.x;
    let cos_azimuth = angles.y;
    let sin_zenith = sqrt(max(1.0 - cos_zenith * cos_zenith, 0.0));
    let sin_azimuth = sqrt(max(1.0 - cos_azimuth * cos_azimuth, 0.0));
    let dir = vec3<f32>(sin_zenith * cos_azimuth, cos_zenith, sin_zenith * sin_azimuth);
    // The sun in the same frame: azimuth 0.
    let to_sun = atm.sun_direction.xyz;
    let sun_h = length(to_sun.xz);
    let sun = vec3<f32>(sun_h, to_sun.y, 0.0);
    let ground = ray_sphere(origin, dir, atm.radii.x);
    let top = ray_sphere(origin, dir, atm.radii.y);
    var length_km = max(top, 0.0);
    if (ground > 0.0) {
        length_km = ground;
    }
    let cos_theta = dot(dir, sun);
    let phase_r = rayleigh_phase(cos_theta);
    let phase_m = mie_phase(atm.radii.w, cos_theta);
    var throughput = vec3<f32>(1.0);
    var radiance = vec3<f32>(0.0);
    var t_prev = 0.0;
    for (var s = 0u; s < SKY_VIEW_STEPS; s = s + 1u) {
        // Quadratic step distribution: short steps near the viewer where the air is dense.
        let x = (f32(s) + 0.3) / f32(SKY_VIEW_STEPS);
        let t = length_km * x * x;
        let x_next = (f32(s) + 1.0) / f32(SKY_VIEW_STEPS);
        let t_end = length_km * x_next * x_next;
        let dt = t_end - t_prev;
        t_prev = t_end;
        let p = origin + dir * t;
        let pr = length(p);
        let up = p / pr;
        let m = sample_medium(atm, pr);
        let step_t = exp(-m.extinction * dt);
        let extinction = max(m.extinction, vec3<f32>(1e-7));
        let mu_sun = dot(up, sun);
        let psi_ms = textureSampleLevel(multi_scattering_lut, lut_sampler, multi_scattering_uv(atm, pr, mu_sun), 0.0).rgb;
        let scattering = m.scattering_rayleigh + m.scattering_mie;
        let single = sun_transmittance(p, sun) * (m.scattering_rayleigh * phase_r + m.scattering_mie * phase_m);
        let in_scatter = single + psi_ms * scattering;
        radiance = radiance + throughput * (in_scatter - in_scatter * step_t) / extinction;
        throughput = throughput * step_t;
    }
    if (ground > 0.0) {
        // The lit planet surface below the horizon (Lambertian, ground albedo).
        let p = origin + dir * ground;
        let n = normalize(p);
        let lit = sample_transmittance(atm, transmittance_lut, lut_sampler, length(p), dot(n, sun));
        radiance = radiance + throughput * lit * clamp(dot(n, sun), 0.0, 1.0) * atm.ground_albedo.rgb / ATMOSPHERE_PI;
    }
    return vec4<f32>(radiance, 1.0);
}
