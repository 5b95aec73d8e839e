//! Static cost of a shader as a driver without uniform branching runs it: texture samples
//! counted with every call inlined and every branch taken (Mesa 22's llvmpipe executes both
//! sides of each `if` and every `switch` case under a mask). Tests bound the G-buffer's count.

use wgpu::naga;

/// Texture samples one invocation of `entry_point` executes when every call is inlined and
/// every branch runs.
pub fn inlined_texture_samples(module: &naga::Module, entry_point: &str) -> Option<usize> {
    let entry = module.entry_points.iter().find(|e| e.name == entry_point)?;
    Some(function_samples(module, &entry.function))
}

fn function_samples(module: &naga::Module, function: &naga::Function) -> usize {
    let own = function.expressions.iter().filter(|(_, e)| matches!(e, naga::Expression::ImageSample { .. })).count();
    own + block_call_samples(module, &function.body)
}

fn block_call_samples(module: &naga::Module, block: &naga::Block) -> usize {
    block
        .iter()
        .map(|statement| match statement {
            naga::Statement::Call { function, .. } => function_samples(module, &module.functions[*function]),
            naga::Statement::Block(inner) => block_call_samples(module, inner),
            naga::Statement::If { accept, reject, .. } => {
                block_call_samples(module, accept) + block_call_samples(module, reject)
            }
            naga::Statement::Switch { cases, .. } => cases.iter().map(|c| block_call_samples(module, &c.body)).sum(),
            naga::Statement::Loop { body, continuing, .. } => {
                block_call_samples(module, body) + block_call_samples(module, continuing)
            }
            _ => 0,
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::PORTABLE_ARRAYS;
    use crate::shader::ShaderSource;

    /// Texture slots of a material (base colour, metallic-roughness, normal, occlusion,
    /// emissive and the layers' seven).
    const MATERIAL_SLOTS: usize = crate::MATERIAL_TEXTURE_SLOTS;

    fn samples(shader: &str, defines: &[&str]) -> usize {
        let pre = ShaderSource::embedded().validated(shader, defines).expect("shader validates");
        let module = naga::front::wgsl::parse_str(&pre.source).expect("parses");
        inlined_texture_samples(&module, "fs_main").expect("fs_main")
    }

    #[test]
    fn each_material_slot_samples_once_per_bound_texture() {
        // Full tier: one sample per slot. Portable tier: one per slot and texture array, the
        // least a switch over the arrays can do; a second call site per slot (the seed's
        // emulated-filter branch) doubled the G-buffer's texture work on Mesa 22 lavapipe.
        assert_eq!(samples("gbuffer.wgsl", &["FULL_TIER"]), MATERIAL_SLOTS, "full tier");
        assert_eq!(samples("gbuffer.wgsl", &[]), MATERIAL_SLOTS * PORTABLE_ARRAYS, "portable tier");
    }

    #[test]
    fn the_portable_material_sampler_is_not_anisotropic() {
        assert_eq!(crate::passes::material_sampler_descriptor(false).anisotropy_clamp, 1);
        assert_eq!(crate::passes::material_sampler_descriptor(true).anisotropy_clamp, 8);
    }
}
