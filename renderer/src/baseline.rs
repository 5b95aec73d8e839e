//! The CPU-driven baseline (for benchmarks): the CPU tests every instance's bounding sphere
//! against the frustum and the hidden groups, uploads the visible list, and the geometry
//! passes issue one `draw_indexed` per visible instance. It produces the same image as the
//! GPU-driven path; its CPU cost grows with the scene, which is what it is there to show.

use glam::{Mat4, Vec4};

use crate::camera::frustum_planes;
use crate::gpu_types::{GpuSection, INACTIVE_SECTION};
use crate::scene::Scene;

/// One draw of one visible instance.
#[derive(Clone, Copy, Debug)]
pub struct CpuDraw {
    pub first_index: u32,
    pub index_count: u32,
    pub base_vertex: i32,
    /// Position of the instance in the uploaded visible list (drawn as `first..first+1`).
    pub visible_index: u32,
}

/// The CPU culling result of one frame.
#[derive(Debug, Default)]
pub struct CpuDraws {
    /// Draws per draw list (`crate::frame::DRAW_LISTS`: single-sided, double-sided, lines, points).
    pub draws: [Vec<CpuDraw>; crate::frame::DRAW_LISTS],
    pub visible: Vec<u32>,
}

/// Culls every instance on the CPU.
pub fn cpu_cull(scene: &Scene, clip_from_world: Mat4, out: &mut CpuDraws) {
    let planes: [Vec4; 6] = frustum_planes(clip_from_world);
    out.visible.clear();
    for draws in &mut out.draws {
        draws.clear();
    }
    let sections: &[GpuSection] = scene.sections.as_slice();
    for (index, inst) in scene.instances.as_slice().iter().enumerate() {
        if inst.bucket == INACTIVE_SECTION {
            continue;
        }
        let groups = u64::from(inst.groups_lo) | (u64::from(inst.groups_hi) << 32);
        if !scene.groups_shown(groups) {
            continue;
        }
        let [x, y, z, r] = inst.bounding_sphere;
        if planes.iter().any(|p| p.x * x + p.y * y + p.z * z + p.w < -r) {
            continue;
        }
        let Some(section) = sections.get((inst.bucket >> 1) as usize) else { continue };
        let visible_index = out.visible.len() as u32;
        out.visible.push(index as u32);
        let list = crate::frame::draw_list(inst.bucket, crate::Topology::from_gpu_code(section.topology));
        out.draws[list].push(CpuDraw {
            first_index: section.first_index,
            index_count: section.index_count,
            base_vertex: section.base_vertex,
            visible_index,
        });
    }
}
