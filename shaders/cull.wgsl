// GPU culling: `cull` tests every instance's bounding sphere against the frustum and the hidden
// groups, appending visible ones to their draw bucket's run of the visible list; `compact` turns
// the per-bucket counts into DrawIndexedIndirect commands (compacted with a count in the full
// tier, one per bucket with zero instance counts in the portable tier).
#import "common/camera.inc.wgsl"
#import "common/scene.inc.wgsl"

struct DrawCommand {
    index_count: u32,
    instance_count: u32,
    first_index: u32,
    base_vertex: i32,
    first_instance: u32,
};

// [0] single-sided draws, [1] double-sided draws, [2] visible instances, [3] unused.
struct DrawCounts {
    values: array<atomic<u32>, 4>,
};

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<storage, read> instances: array<Instance>;
@group(0) @binding(2) var<storage, read> sections: array<Section>;
@group(0) @binding(3) var<storage, read_write> bucket_counts: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read> bucket_offsets: array<u32>;
@group(0) @binding(5) var<storage, read_write> visible_instances: array<u32>;
@group(0) @binding(6) var<storage, read_write> draw_commands: array<DrawCommand>;
@group(0) @binding(7) var<storage, read_write> draw_counts: DrawCounts;
// The culled view: the camera's frame again, or a shadow cascade's (only its planes are read,
// so hidden groups and counts always come from the camera's frame above).
@group(0) @binding(8) var<uniform> view: Frame;

fn sphere_visible(sphere: vec4<f32>) -> bool {
    for (var i = 0u; i < 6u; i = i + 1u) {
        let plane = view.frustum_planes[i];
        if (dot(plane.xyz, sphere.xyz) + plane.w < -sphere.w) {
            return false;
        }
    }
    return true;
}

@compute @workgroup_size(64)
fn cull(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let index = id.x + id.y * groups.x * 64u;
    if (index >= frame.counts.z) {
        return;
    }
    let inst = instances[index];
    if (inst.bucket == INACTIVE_SECTION) {
        return;
    }
    if ((inst.groups_lo & frame.counts.x) != 0u || (inst.groups_hi & frame.counts.y) != 0u) {
        return;
    }
    if (!sphere_visible(inst.bounding_sphere)) {
        return;
    }
    let slot = atomicAdd(&bucket_counts[inst.bucket], 1u);
    visible_instances[bucket_offsets[inst.bucket] + slot] = index;
}

@compute @workgroup_size(64)
fn compact(@builtin(global_invocation_id) id: vec3<u32>) {
    let bucket = id.x;
    let section_capacity = frame.debug.z;
    if (bucket >= section_capacity * 2u) {
        return;
    }
    let count = atomicLoad(&bucket_counts[bucket]);
    let section_index = bucket >> 1u;
    let double_sided = bucket & 1u;
    let section = sections[section_index];
    var cmd: DrawCommand;
    cmd.index_count = section.index_count;
    cmd.instance_count = count;
    cmd.first_index = section.first_index;
    cmd.base_vertex = section.base_vertex;
    cmd.first_instance = bucket_offsets[bucket];
#if FULL_TIER
    if (count == 0u) {
        return;
    }
    let slot = atomicAdd(&draw_counts.values[double_sided], 1u);
    draw_commands[double_sided * section_capacity + slot] = cmd;
#else
    draw_commands[double_sided * section_capacity + section_index] = cmd;
    if (count != 0u) {
        atomicAdd(&draw_counts.values[double_sided], 1u);
    }
#endif
    atomicAdd(&draw_counts.values[2], count);
}
