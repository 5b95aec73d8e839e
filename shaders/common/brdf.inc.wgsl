// Cook-Torrance BRDF: GGX distribution, height-correlated Smith visibility, Schlick Fresnel,
// metal and dielectric mixed by metallic as the glTF specification's appendix B does.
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

// Outgoing radiance factor for unit irradiance from direction l (already times n_dot_l).
fn brdf(n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, albedo: vec3<f32>, metallic: f32, perceptual_roughness: f32, f0_dielectric: f32) -> vec3<f32> {
    let h = normalize(v + l);
    let n_dot_v = max(dot(n, v), 1e-4);
    let n_dot_l = clamp(dot(n, l), 0.0, 1.0);
    let n_dot_h = clamp(dot(n, h), 0.0, 1.0);
    let v_dot_h = clamp(dot(v, h), 0.0, 1.0);
    let roughness = clamp(perceptual_roughness, 0.045, 1.0);
    let alpha = roughness * roughness;
    let f0 = mix(vec3<f32>(f0_dielectric), albedo, metallic);
    let f = f_schlick(f0, v_dot_h);
    let specular = d_ggx(n_dot_h, alpha) * v_smith_ggx_correlated(n_dot_v, n_dot_l, alpha) * f;
    // glTF's metal/dielectric mix: the diffuse lobe is the dielectric's, weighted by its own
    // Fresnel (F0 0.04), not by the metal-mixed one.
    let f_dielectric = f_schlick(vec3<f32>(f0_dielectric), v_dot_h);
    let diffuse = (vec3<f32>(1.0) - f_dielectric) * (1.0 - metallic) * albedo / PI;
    return (diffuse + specular) * n_dot_l;
}
