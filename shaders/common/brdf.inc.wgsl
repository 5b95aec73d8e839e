// Cook-Torrance BRDF: GGX distribution, height-correlated Smith visibility, Schlick Fresnel,
// metal and dielectric mixed by metallic as the glTF specification's appendix B does, with
// glTF's layered extensions: the dielectric's F0 colour and specular strength
// (KHR_materials_ior, KHR_materials_specular), a sheen lobe (KHR_materials_sheen: Charlie
// distribution, Neubelt visibility) and a clear coat on top (KHR_materials_clearcoat: a GGX
// lobe with F0 0.04 that takes its Fresnel share from everything under it).
const PI: f32 = 3.14159265359;

fn d_ggx(n_dot_h: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let f = (n_dot_h * a2 - n_dot_h) * n_dot_h + 1.0;
    return a2 / (PI * f * f);
}

fn v_smith_ggx_correlated(n_dot_v: f32, n_dot_l: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let gv = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
    let gl = n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
    return 0.5 / max(gv + gl, 1e-5);
}

fn f_schlick(f0: vec3<f32>, v_dot_h: f32) -> vec3<f32> {
    let f = pow(1.0 - v_dot_h, 5.0);
    return f0 + (vec3<f32>(1.0) - f0) * f;
}

// The layered extensions at one surface point.
struct Layers {
    // F0 of the dielectric (0.04 for ior 1.5 and a white specular colour).
    f0_dielectric: vec3<f32>,
    // KHR_materials_specular's strength: scales the dielectric's specular lobe (and F90).
    specular_weight: f32,
    clearcoat: f32,
    clearcoat_roughness: f32,
    clearcoat_normal: vec3<f32>,
    sheen_color: vec3<f32>,
    sheen_roughness: f32,
};

// A plain metallic-roughness surface.
fn plain_layers(n: vec3<f32>) -> Layers {
    return Layers(vec3<f32>(0.04), 1.0, 0.0, 0.0, n, vec3<f32>(0.0), 0.0);
}

fn max3(v: vec3<f32>) -> f32 {
    return max(v.x, max(v.y, v.z));
}

// Charlie sheen distribution (Estevez and Kulla 2017) for alpha = roughness^2.
fn d_charlie(n_dot_h: f32, alpha: f32) -> f32 {
    let inv_alpha = 1.0 / alpha;
    let sin2 = max(1.0 - n_dot_h * n_dot_h, 0.0078125);
    return (2.0 + inv_alpha) * pow(sin2, inv_alpha * 0.5) / (2.0 * PI);
}

// Neubelt and Pettineo's visibility for cloth (Filament's sheen uses it too).
fn v_neubelt(n_dot_v: f32, n_dot_l: f32) -> f32 {
    return 1.0 / max(4.0 * (n_dot_l + n_dot_v - n_dot_l * n_dot_v), 1e-5);
}

// Sheen roughness as the lobes use it: squared, away from the distribution's singular zero.
fn sheen_alpha(perceptual_roughness: f32) -> f32 {
    let r = clamp(perceptual_roughness, 0.07, 1.0);
    return r * r;
}

// Fresnel share the clear coat takes from the layers under it, seen along `v`.
fn clearcoat_fresnel(layers: Layers, v: vec3<f32>) -> f32 {
    let n_dot_v = clamp(dot(layers.clearcoat_normal, v), 0.0, 1.0);
    return layers.clearcoat * (0.04 + 0.96 * pow(1.0 - n_dot_v, 5.0));
}

// Outgoing radiance factor for unit irradiance from direction l (already times n_dot_l).
// `sheen_scaling` is 1 - max(sheen colour) times the sheen's directional albedo along the
// view (the energy the sheen takes from the base; 1 without sheen).
fn brdf(n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, albedo: vec3<f32>, metallic: f32, perceptual_roughness: f32, layers: Layers, sheen_scaling: f32) -> vec3<f32> {
    let h = normalize(v + l);
    let n_dot_v = max(dot(n, v), 1e-4);
    let n_dot_l = clamp(dot(n, l), 0.0, 1.0);
    let n_dot_h = clamp(dot(n, h), 0.0, 1.0);
    let v_dot_h = clamp(dot(v, h), 0.0, 1.0);
    let roughness = clamp(perceptual_roughness, 0.045, 1.0);
    let alpha = roughness * roughness;
    let dv = d_ggx(n_dot_h, alpha) * v_smith_ggx_correlated(n_dot_v, n_dot_l, alpha);
    // glTF's metal/dielectric mix: the metal's lobe has F0 = base colour; the dielectric's
    // has its own F0 scaled by the specular strength, and its diffuse keeps what that
    // Fresnel (its largest channel, as KHR_materials_specular says) leaves.
    let f_dielectric = f_schlick(layers.f0_dielectric, v_dot_h);
    let dielectric = layers.specular_weight * dv * f_dielectric
        + (1.0 - layers.specular_weight * max3(f_dielectric)) * albedo / PI;
    let metal = dv * f_schlick(albedo, v_dot_h);
    var color = mix(dielectric, metal, metallic) * n_dot_l;
    if (max3(layers.sheen_color) > 0.0) {
        let sheen = layers.sheen_color * d_charlie(n_dot_h, sheen_alpha(layers.sheen_roughness)) * v_neubelt(n_dot_v, n_dot_l);
        color = color * sheen_scaling + sheen * n_dot_l;
    }
    if (layers.clearcoat > 0.0) {
        let nc = layers.clearcoat_normal;
        let c_dot_l = clamp(dot(nc, l), 0.0, 1.0);
        let c_dot_v = max(dot(nc, v), 1e-4);
        let c_rough = clamp(layers.clearcoat_roughness, 0.045, 1.0);
        let c_alpha = c_rough * c_rough;
        let coat = d_ggx(clamp(dot(nc, h), 0.0, 1.0), c_alpha) * v_smith_ggx_correlated(c_dot_v, c_dot_l, c_alpha)
            * (0.04 + 0.96 * pow(1.0 - v_dot_h, 5.0));
        color = color * (1.0 - clearcoat_fresnel(layers, v)) + layers.clearcoat * coat * c_dot_l;
    }
    return color;
}
