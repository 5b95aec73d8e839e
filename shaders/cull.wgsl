// GPU culling: `cull` tests every instance's bounding sphere against the frustum and the hidden
// groups, appending visible ones to their draw bucket's run of the visible list; `compact` turns
// the per-bucket counts into DrawIndexedIndirect commands (compacted with a count in the full
// tier, one per bucket with zero instance counts in the portable tier). With occlusion culling
// on (renderer::occlusion), `cull` also tests frustum survivors against last frame's Hi-Z
// pyramid and lists the rejected ones; `cull_late` re-tests that list against this frame's
// pyramid and appends the survivors to their buckets, and `compact` runs again. The shadow
// cascades are culled together: `cull_cascades` reads each instance once, tests it against
// every cascade's frustum and appends it to each cascade's run of shared buffers, and
// `compact_cascades` writes every cascade's commands. Where indirect draws cannot start at an
// instance offset (no INDIRECT_FIRST_INSTANCE), `compact` and `compact_cascades` write every
// bucket's command in place with a first instance of 0, and the geometry passes draw each
// bucket on its own with its start in a uniform (renderer::passes::bucket_draws).
#import "common/camera.inc.wgsl"
#import "common/scene.inc.wgsl"

// Whether an indirect command's first_instance is honoured (set when the pipelines are made).
override indirect_first_instance: bool = true;

struct DrawCommand {
    index_count: u32,
    instance_count: u32,
    first_index: u32,
    base_vertex: i32,
    first_instance: u32,
};

// [0] single-sided draws, [1] double-sided draws, [2] visible instances, [3] occlusion culled,
// [4] line draws, [5] point draws (renderer::frame::LIST_COUNT_WORDS); for the shadow cascades,
// four words per cascade (triangles only: lines and points cast no shadow).
struct DrawCounts {
    values: array<atomic<u32>>,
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

struct Occlusion {
    prev_clip_from_world: mat4x4<f32>,
    // pyramid width and height at mip 0, mip count, phase 1 tests (0/1; 0 for shadow cascades).
    config: vec4<u32>,
    // word where the pyramid starts in `occluded.words`, unused x3.
    buffer_layout: vec4<u32>,
};

// One buffer (this shader is at the 8-storage-buffer limit): the count and indices of the
// instances phase 1 rejected, then the Hi-Z pyramid from word `occlusion.buffer_layout.x`: farthest
// (minimum, reverse-Z) depth per texel as f32 bits, mips one after the other (mip 0 first).
// A buffer, not a mipmapped texture: llvmpipe (lavapipe) fetches wrong texels when
// neighbouring invocations load from different mips.
struct OccludedList {
    count: atomic<u32>,
    words: array<u32>,
};

@group(1) @binding(0) var<uniform> occlusion: Occlusion;
@group(1) @binding(1) var<storage, read_write> occluded: OccludedList;

const CASCADES: u32 = 4u;

struct CascadeCull {
    planes: array<array<vec4<f32>, 6>, CASCADES>,
    // Words between cascades' bucket counts, slots between their visible lists, section
    // capacity, unused.
    strides: vec4<u32>,
};

// Read by the cascade entries only (the camera's group binds it too, unused).
@group(1) @binding(2) var<uniform> cascade_cull: CascadeCull;

fn hiz(texel: u32) -> f32 {
    // words[] starts after the count word.
    return bitcast<f32>(occluded.words[occlusion.buffer_layout.x - 1u + texel]);
}

// Whether the sphere lies behind everything the pyramid holds over its screen rectangle. The
// sphere's bounding box corners give a conservative rectangle and nearest depth; a box that
// reaches behind the camera is never occluded.
fn occluded_by_hiz(sphere: vec4<f32>, clip_from_world: mat4x4<f32>) -> bool {
    var uv_min = vec2<f32>(1e9);
    var uv_max = vec2<f32>(-1e9);
    var nearest = 0.0;
    for (var i = 0u; i < 8u; i = i + 1u) {
        let corner = vec3<f32>(
            select(-1.0, 1.0, (i & 1u) != 0u),
            select(-1.0, 1.0, (i & 2u) != 0u),
            select(-1.0, 1.0, (i & 4u) != 0u),
        );
        let clip = clip_from_world * vec4<f32>(sphere.xyz + corner * sphere.w, 1.0);
        if (clip.w <= 1e-4) {
            return false;
        }
        let ndc = clip.xyz / clip.w;
        let uv = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5);
        uv_min = min(uv_min, uv);
        uv_max = max(uv_max, uv);
        nearest = max(nearest, ndc.z);
    }
    if (nearest >= 1.0) {
        return false;
    }
    uv_min = clamp(uv_min, vec2<f32>(0.0), vec2<f32>(1.0));
    uv_max = clamp(uv_max, vec2<f32>(0.0), vec2<f32>(1.0));
    // The mip where the rectangle spans at most two texels per axis.
    let extent = (uv_max - uv_min) * vec2<f32>(occlusion.config.xy);
    let level = u32(clamp(ceil(log2(max(max(extent.x, extent.y), 1.0))), 0.0, f32(occlusion.config.z - 1u)));
    var offset = 0u;
    for (var l = 0u; l < level; l = l + 1u) {
        offset = offset + max(occlusion.config.x >> l, 1u) * max(occlusion.config.y >> l, 1u);
    }
    let size = vec2<u32>(max(occlusion.config.x >> level, 1u), max(occlusion.config.y >> level, 1u));
    let lo = min(vec2<u32>(uv_min * vec2<f32>(size)), size - vec2<u32>(1u));
    let hi = min(vec2<u32>(uv_max * vec2<f32>(size)), size - vec2<u32>(1u));
    let farthest = min(
        min(hiz(offset + lo.y * size.x + lo.x), hiz(offset + lo.y * size.x + hi.x)),
        min(hiz(offset + hi.y * size.x + lo.x), hiz(offset + hi.y * size.x + hi.x)),
    );
    return nearest < farthest;
}

fn sphere_in_planes(sphere: vec4<f32>, planes: array<vec4<f32>, 6>) -> bool {
    for (var i = 0u; i < 6u; i = i + 1u) {
        let plane = planes[i];
        if (dot(plane.xyz, sphere.xyz) + plane.w < -sphere.w) {
            return false;
        }
    }
    return true;
}

fn sphere_visible(sphere: vec4<f32>) -> bool {
    return sphere_in_planes(sphere, view.frustum_planes);
}

// Appending is aggregated per workgroup: each invocation takes a rank among its workgroup's
// survivors of the same draw bucket (a small hash table in workgroup memory), then one
// invocation per bucket reserves the whole run with a single global atomic. In a wide view
// nearly every instance survives into a handful of buckets, and one global atomic per instance
// would serialise on those few addresses. Each invocation inserts at most one key per view it
// is culled for, so a table of views x `WORKGROUP` slots never fills. The camera's entries
// and `cull_cascades` have tables of their own, so each entry allocates only its own.
const WORKGROUP: u32 = 64u;
const CASCADE_SLOTS: u32 = CASCADES * WORKGROUP;
const EMPTY_SLOT: u32 = 0xffffffffu;

// Key (bucket counter index + 1; 0 is empty), survivors and reserved base of each table slot.
var<workgroup> wg_bucket: array<atomic<u32>, WORKGROUP>;
var<workgroup> wg_count: array<atomic<u32>, WORKGROUP>;
var<workgroup> wg_base: array<u32, WORKGROUP>;
var<workgroup> wg_cascade_bucket: array<atomic<u32>, CASCADE_SLOTS>;
var<workgroup> wg_cascade_count: array<atomic<u32>, CASCADE_SLOTS>;
var<workgroup> wg_cascade_base: array<u32, CASCADE_SLOTS>;
// Phase 1's occlusion rejects: how many, and where their run starts in the occluded list.
var<workgroup> wg_occluded_count: atomic<u32>;
var<workgroup> wg_occluded_base: u32;

// The first slot to probe for bucket counter `bucket` in a table of `size` slots.
fn home_slot(bucket: u32, size: u32) -> u32 {
    return (bucket * 2654435761u) % size;
}

// Both claims below insert `key` (bucket counter + 1) by linear probing from the home slot. A
// weak exchange may fail spuriously while the slot is still empty, so it is retried.

// The camera's table slot of bucket counter `bucket`.
fn claim_slot(bucket: u32) -> u32 {
    let key = bucket + 1u;
    var slot = home_slot(bucket, WORKGROUP);
    for (var probe = 0u; probe < WORKGROUP; probe = probe + 1u) {
        var result = atomicCompareExchangeWeak(&wg_bucket[slot], 0u, key);
        while (!result.exchanged && result.old_value == 0u) {
            result = atomicCompareExchangeWeak(&wg_bucket[slot], 0u, key);
        }
        if (result.exchanged || result.old_value == key) {
            return slot;
        }
        slot = (slot + 1u) % WORKGROUP;
    }
    return EMPTY_SLOT;
}

// The cascades' table slot of bucket counter `bucket` (cascade * bucket stride + bucket).
fn claim_cascade_slot(bucket: u32) -> u32 {
    let key = bucket + 1u;
    var slot = home_slot(bucket, CASCADE_SLOTS);
    for (var probe = 0u; probe < CASCADE_SLOTS; probe = probe + 1u) {
        var result = atomicCompareExchangeWeak(&wg_cascade_bucket[slot], 0u, key);
        while (!result.exchanged && result.old_value == 0u) {
            result = atomicCompareExchangeWeak(&wg_cascade_bucket[slot], 0u, key);
        }
        if (result.exchanged || result.old_value == key) {
            return slot;
        }
        slot = (slot + 1u) % CASCADE_SLOTS;
    }
    return EMPTY_SLOT;
}

// Appends `index` to `bucket`'s run of the visible list if `visible`, or to the occluded list
// if `rejected`. Every invocation of the workgroup must call it (it has barriers).
fn append(local: u32, index: u32, bucket: u32, visible: bool, rejected: bool) {
    var slot = EMPTY_SLOT;
    var rank = 0u;
    if (visible) {
        slot = claim_slot(bucket);
        rank = atomicAdd(&wg_count[slot], 1u);
    } else if (rejected) {
        rank = atomicAdd(&wg_occluded_count, 1u);
    }
    workgroupBarrier();
    let key = atomicLoad(&wg_bucket[local]);
    if (key != 0u) {
        wg_base[local] = atomicAdd(&bucket_counts[key - 1u], atomicLoad(&wg_count[local]));
    }
    if (local == 0u) {
        let rejects = atomicLoad(&wg_occluded_count);
        if (rejects != 0u) {
            wg_occluded_base = atomicAdd(&occluded.count, rejects);
            atomicAdd(&draw_counts.values[3], rejects);
        }
    }
    workgroupBarrier();
    if (visible) {
        visible_instances[bucket_offsets[bucket] + wg_base[slot] + rank] = index;
    } else if (rejected) {
        occluded.words[wg_occluded_base + rank] = index;
    }
}

@compute @workgroup_size(WORKGROUP)
fn cull(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let index = id.x + id.y * groups.x * WORKGROUP;
    var visible = false;
    var occluded_now = false;
    var bucket = 0u;
    if (index < frame.counts.z) {
        let inst = instances[index];
        bucket = inst.bucket;
        visible = inst.bucket != INACTIVE_SECTION
            && groups_shown(inst.groups_lo, inst.groups_hi, frame.counts.xy, frame.solo)
            && sphere_visible(inst.bounding_sphere);
        if (visible && occlusion.config.w != 0u && occluded_by_hiz(inst.bounding_sphere, occlusion.prev_clip_from_world)) {
            visible = false;
            occluded_now = true;
        }
    }
    append(local, index, bucket, visible, occluded_now);
}

// The workgroup count of `cull_late`, written by `late_args` from phase 1's reject count so
// phase 2 costs what was rejected, not what exists. Split over x and y like every dispatch.
struct DispatchArgs {
    x: u32,
    y: u32,
    z: u32,
};

@group(2) @binding(0) var<storage, read_write> late_dispatch: DispatchArgs;

const MAX_WORKGROUPS_PER_DIMENSION: u32 = 65535u;

@compute @workgroup_size(1)
fn late_args() {
    let groups = (atomicLoad(&occluded.count) + WORKGROUP - 1u) / WORKGROUP;
    let y = (groups + MAX_WORKGROUPS_PER_DIMENSION - 1u) / MAX_WORKGROUPS_PER_DIMENSION;
    late_dispatch = DispatchArgs(select(0u, (groups + y - 1u) / max(y, 1u), groups != 0u), y, 1u);
}

// Phase 2: the instances phase 1 rejected, against this frame's pyramid and matrix.
@compute @workgroup_size(WORKGROUP)
fn cull_late(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let i = id.x + id.y * groups.x * WORKGROUP;
    var visible = false;
    var index = 0u;
    var bucket = 0u;
    if (i < atomicLoad(&occluded.count)) {
        index = occluded.words[i];
        let inst = instances[index];
        bucket = inst.bucket;
        visible = !occluded_by_hiz(inst.bounding_sphere, frame.clip_from_world);
    }
    if (visible) {
        atomicSub(&draw_counts.values[3], 1u);
    }
    append(local, index, bucket, visible, false);
}

// The shadow cascades, all in one pass: each instance is read once and appended to the run of
// every cascade whose frustum it touches (frustum only: no occlusion test for shadows).
@compute @workgroup_size(WORKGROUP)
fn cull_cascades(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let index = id.x + id.y * groups.x * WORKGROUP;
    let bucket_stride = cascade_cull.strides.x;
    let visible_stride = cascade_cull.strides.y;
    var bucket = 0u;
    var slots = array<u32, CASCADES>(EMPTY_SLOT, EMPTY_SLOT, EMPTY_SLOT, EMPTY_SLOT);
    var ranks = array<u32, CASCADES>(0u, 0u, 0u, 0u);
    if (index < frame.counts.z) {
        let inst = instances[index];
        bucket = inst.bucket;
        if (inst.bucket != INACTIVE_SECTION && groups_shown(inst.groups_lo, inst.groups_hi, frame.counts.xy, frame.solo)) {
            for (var c = 0u; c < CASCADES; c = c + 1u) {
                if (sphere_in_planes(inst.bounding_sphere, cascade_cull.planes[c])) {
                    slots[c] = claim_cascade_slot(c * bucket_stride + bucket);
                    ranks[c] = atomicAdd(&wg_cascade_count[slots[c]], 1u);
                }
            }
        }
    }
    workgroupBarrier();
    for (var k = 0u; k < CASCADES; k = k + 1u) {
        let slot = local + k * WORKGROUP;
        let key = atomicLoad(&wg_cascade_bucket[slot]);
        if (key != 0u) {
            wg_cascade_base[slot] = atomicAdd(&bucket_counts[key - 1u], atomicLoad(&wg_cascade_count[slot]));
        }
    }
    workgroupBarrier();
    for (var c = 0u; c < CASCADES; c = c + 1u) {
        if (slots[c] != EMPTY_SLOT) {
            visible_instances[c * visible_stride + bucket_offsets[bucket] + wg_cascade_base[slots[c]] + ranks[c]] = index;
        }
    }
}

// Whether `compact` and `compact_cascades` pack the non-empty commands at the front (drawn with a count). Without a
// usable first instance every bucket keeps its own command, since each is drawn on its own.
fn compacted() -> bool {
#if FULL_TIER
    return indirect_first_instance;
#else
    return false;
#endif
}

// Every cascade's draw commands from its bucket counts: cascade c's commands start at
// c * 2 * section capacity, its counts at word 4c, and its instances at c * visible stride.
@compute @workgroup_size(64)
fn compact_cascades(@builtin(global_invocation_id) id: vec3<u32>) {
    let bucket_stride = cascade_cull.strides.x;
    let section_capacity = cascade_cull.strides.z;
    let cascade = id.x / bucket_stride;
    let bucket = id.x % bucket_stride;
    if (cascade >= CASCADES) {
        return;
    }
    let count = atomicLoad(&bucket_counts[cascade * bucket_stride + bucket]);
    let double_sided = bucket & 1u;
    let section_index = bucket >> 1u;
    let section = sections[section_index];
    if (section.topology != 0u) {
        // Lines and points cast no shadow; in the portable tier the cleared command stays empty.
        return;
    }
    var cmd: DrawCommand;
    cmd.index_count = section.index_count;
    cmd.instance_count = count;
    cmd.first_index = section.first_index;
    cmd.base_vertex = section.base_vertex;
    // Counted from the cascade's own run: the geometry passes bind just that run of the list.
    cmd.first_instance = select(0u, bucket_offsets[bucket], indirect_first_instance);
    let commands = (cascade * 2u + double_sided) * section_capacity;
    var slot = section_index;
#if FULL_TIER
    if (indirect_first_instance) {
        if (count == 0u) {
            return;
        }
        slot = atomicAdd(&draw_counts.values[cascade * 4u + double_sided], 1u);
    }
#endif
    draw_commands[commands + slot] = cmd;
    if (count != 0u && !compacted()) {
        atomicAdd(&draw_counts.values[cascade * 4u + double_sided], 1u);
    }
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
    let section = sections[section_index];
    let list = draw_list(bucket, section.topology);
    let count_word = list_count_word(list);
    var cmd: DrawCommand;
    cmd.index_count = section.index_count;
    cmd.instance_count = count;
    cmd.first_index = section.first_index;
    cmd.base_vertex = section.base_vertex;
    cmd.first_instance = select(0u, bucket_offsets[bucket], indirect_first_instance);
    var slot = section_index;
#if FULL_TIER
    if (indirect_first_instance) {
        if (count == 0u) {
            return;
        }
        slot = atomicAdd(&draw_counts.values[count_word], 1u);
    }
#endif
    // A line or point section's double-sided bucket is never filled; its command would take
    // the single-sided one's place in the list.
    if (list < 2u || (bucket & 1u) == 0u) {
        draw_commands[list * section_capacity + slot] = cmd;
    }
    if (count != 0u && !compacted()) {
        atomicAdd(&draw_counts.values[count_word], 1u);
    }
    atomicAdd(&draw_counts.values[2], count);
}

// The camera's draw lists (renderer::frame::draw_list): single- and double-sided triangles,
// then lines and points, each drawn with its own pipeline. A section's command lies in exactly
// one list, at its section index where commands are not compacted.
fn draw_list(bucket: u32, topology: u32) -> u32 {
    return select(bucket & 1u, topology + 1u, topology != 0u);
}

fn list_count_word(list: u32) -> u32 {
    return select(list, list + 2u, list >= 2u);
}
