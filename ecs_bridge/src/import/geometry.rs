//! Geometry shared by the importers: strip/fan triangulation, line loops and strips to lists,
//! flat normals (un-indexing), MikkTSpace tangents with a fallback, and merging primitives
//! into one sectioned `MeshData`. Lines and points get none of the triangle code: a missing
//! normal stays zero (they are then drawn unlit) and their tangents are made up.
//!
//! Inputs come from untrusted files: indices are checked and nothing here can panic.

use glam::{Vec2, Vec3, Vec4};
use renderer::{MeshData, MeshSection, Topology};

/// One primitive's triangle, line or point list with every attribute filled in (normals,
/// tangents, uvs).
pub(super) struct Primitive {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub tangents: Vec<Vec4>,
    pub uv0: Vec<Vec2>,
    /// `None` when the source had one UV set.
    pub uv1: Option<Vec<Vec2>>,
    /// `None` when the source had no vertex colours (white).
    pub colors: Option<Vec<Vec4>>,
    pub indices: Vec<u32>,
    pub topology: Topology,
}

/// A primitive as read from a file: optional attributes, indices already a triangle, line or
/// point list (`topology`).
pub(super) struct RawPrimitive {
    pub positions: Vec<Vec3>,
    pub normals: Option<Vec<Vec3>>,
    pub tangents: Option<Vec<Vec4>>,
    pub uv0: Option<Vec<Vec2>>,
    pub uv1: Option<Vec<Vec2>>,
    pub colors: Option<Vec<Vec4>>,
    pub indices: Vec<u32>,
    /// The UV set generated tangents follow: the normal map's (glTF: "the texture
    /// coordinates associated with the normal texture"); set 1 only where `uv1` is there.
    pub tangent_uv_set: u32,
    pub topology: Topology,
}

/// What happened while completing a primitive, for the importer's warnings.
#[derive(Default)]
pub(super) struct Repairs {
    pub flat_normals: bool,
    pub generated_tangents: bool,
    pub tangents_without_uvs: bool,
}

/// Triangle-strip indices to a list; odd triangles are flipped to keep the winding.
pub(super) fn strip_to_list(strip: &[u32]) -> Vec<u32> {
    let mut list = Vec::with_capacity(strip.len().saturating_sub(2).saturating_mul(3));
    for (i, w) in strip.windows(3).enumerate() {
        if let [a, b, c] = *w {
            if i % 2 == 0 {
                list.extend([a, b, c]);
            } else {
                list.extend([b, a, c]);
            }
        }
    }
    list
}

/// Line-strip indices to a line list: each index joined to the next.
pub(super) fn line_strip_to_list(strip: &[u32]) -> Vec<u32> {
    let mut list = Vec::with_capacity(strip.len().saturating_sub(1).saturating_mul(2));
    for w in strip.windows(2) {
        list.extend_from_slice(w);
    }
    list
}

/// Line-loop indices to a line list: the strip, closed back to the first index (a loop of
/// fewer than two indices draws nothing).
pub(super) fn line_loop_to_list(looped: &[u32]) -> Vec<u32> {
    let mut list = line_strip_to_list(looped);
    if let ([first, ..], [.., last]) = (looped, looped)
        && looped.len() >= 2
    {
        list.extend([*last, *first]);
    }
    list
}

/// Triangle-fan indices to a list.
pub(super) fn fan_to_list(fan: &[u32]) -> Vec<u32> {
    let Some((&hub, rest)) = fan.split_first() else {
        return Vec::new();
    };
    let mut list = Vec::with_capacity(rest.len().saturating_sub(1).saturating_mul(3));
    for w in rest.windows(2) {
        if let [b, c] = *w {
            list.extend([hub, b, c]);
        }
    }
    list
}

/// Working memory of MikkTSpace per triangle (its triangle, group, edge and tangent-space
/// tables: about 400 bytes, rounded up).
const MIKKTSPACE_BYTES_PER_TRIANGLE: u64 = 512;

/// What [`completion_bytes`] needs to know of a primitive: counts and which attributes it has.
#[derive(Clone, Copy, Debug)]
pub(super) struct Shape {
    pub vertices: u64,
    pub indices: u64,
    pub normals: bool,
    pub tangents: bool,
    pub uv: bool,
    pub uv1: bool,
    pub colors: bool,
    pub topology: Topology,
}

impl Shape {
    pub fn of(raw: &RawPrimitive) -> Self {
        Self {
            vertices: raw.positions.len() as u64,
            indices: raw.indices.len() as u64,
            normals: raw.normals.is_some(),
            tangents: raw.tangents.is_some(),
            uv: raw.uv0.is_some(),
            uv1: raw.uv1.is_some(),
            colors: raw.colors.is_some(),
            topology: raw.topology,
        }
    }
}

/// An upper bound of the bytes [`complete`] allocates for a primitive of `shape`, to reserve
/// beforehand.
pub(super) fn completion_bytes(shape: Shape) -> u64 {
    // Position, normal, tangent and index, then the optional attributes.
    let per_vertex = 12
        + 12
        + 16
        + 4
        + if shape.uv { 8 } else { 0 }
        + if shape.uv1 { 8 } else { 0 }
        + if shape.colors { 16 } else { 0 };
    // Flat shading un-indexes every triangle; otherwise normals and tangents are rebuilt.
    // Lines and points are never un-indexed nor given MikkTSpace tangents.
    let triangles = shape.topology == Topology::Triangles;
    let vertices = if shape.normals || !triangles { shape.vertices } else { shape.indices };
    let mikktspace = if triangles && !shape.tangents && shape.uv {
        (shape.indices / 3).saturating_mul(MIKKTSPACE_BYTES_PER_TRIANGLE)
    } else {
        0
    };
    vertices.saturating_mul(per_vertex).saturating_add(mikktspace)
}

/// The bytes [`merge`] allocates for `prims` (nothing for a single primitive: it is moved).
pub(super) fn merge_bytes(prims: &[Primitive]) -> u64 {
    if prims.len() < 2 {
        return 0;
    }
    let vertices: u64 = prims.iter().map(|p| p.positions.len() as u64).sum();
    let indices: u64 = prims.iter().map(|p| p.indices.len() as u64).sum();
    vertices.saturating_mul(12 + 12 + 16 + 8 + 8 + 16).saturating_add(indices.saturating_mul(4))
}

/// Checks the primitive (counts and indices) and fills in missing normals and tangents.
/// Errors are plain messages; the caller adds the file and primitive.
pub(super) fn complete(raw: RawPrimitive, repairs: &mut Repairs) -> Result<Primitive, String> {
    let n = raw.positions.len();
    let check = |len: Option<usize>, what: &str| match len {
        Some(len) if len != n => Err(format!("{len} {what} for {n} positions")),
        _ => Ok(()),
    };
    check(raw.normals.as_ref().map(Vec::len), "normals")?;
    check(raw.tangents.as_ref().map(Vec::len), "tangents")?;
    check(raw.uv0.as_ref().map(Vec::len), "texture coordinates")?;
    check(raw.uv1.as_ref().map(Vec::len), "second-set texture coordinates")?;
    check(raw.colors.as_ref().map(Vec::len), "colours")?;
    let per = raw.topology.indices_per_primitive() as usize;
    if !raw.indices.len().is_multiple_of(per) {
        let what = if raw.topology == Topology::Lines { "lines" } else { "triangles" };
        return Err(format!("{} indices is not a whole number of {what}", raw.indices.len()));
    }
    // Every topology: the renderer refuses meshes with either (MeshData::validate).
    if let Some(bad) = raw.indices.iter().find(|&&i| i as usize >= n) {
        return Err(format!("index {bad} is out of range ({n} vertices)"));
    }
    if let Some(i) = raw.positions.iter().position(|p| !p.is_finite()) {
        return Err(format!("vertex {i} has a non-finite position"));
    }
    if raw.topology != Topology::Triangles {
        return Ok(complete_lines_or_points(raw));
    }
    let tangent_uv1 = raw.tangent_uv_set == 1 && raw.uv1.is_some();
    let mut prim = match raw.normals {
        Some(normals) => Primitive {
            normals: normals.into_iter().map(|v| sanitize_direction(v, Vec3::Z)).collect(),
            positions: raw.positions,
            tangents: raw.tangents.unwrap_or_default(),
            uv0: raw.uv0.unwrap_or_default(),
            uv1: raw.uv1,
            colors: raw.colors,
            indices: raw.indices,
            topology: Topology::Triangles,
        },
        None => {
            repairs.flat_normals = true;
            flat_shaded(raw)
        }
    };
    let has_uvs = !prim.uv0.is_empty() || tangent_uv1;
    if prim.uv0.is_empty() {
        prim.uv0 = vec![Vec2::ZERO; prim.positions.len()];
    }
    if prim.tangents.len() != prim.positions.len() {
        if has_uvs {
            repairs.generated_tangents = true;
            prim.tangents = mikktspace_tangents(&prim, tangent_uv1);
        } else {
            repairs.tangents_without_uvs = true;
            prim.tangents = prim.normals.iter().map(|&n| any_tangent(n)).collect();
        }
    } else {
        for (t, &n) in prim.tangents.iter_mut().zip(&prim.normals) {
            if !t.is_finite() || t.truncate().length_squared() < 1e-12 {
                *t = any_tangent(n);
            }
        }
    }
    Ok(prim)
}

/// Lines and points: given normals are kept (sanitised), missing ones stay zero, the
/// renderer's sign for "draw unlit" (a line has no face to take a normal from); tangents are
/// any perpendicular to the normal, since no normal map can apply along a line.
fn complete_lines_or_points(raw: RawPrimitive) -> Primitive {
    let n = raw.positions.len();
    let normals = match raw.normals {
        Some(normals) => normals.into_iter().map(|v| sanitize_direction(v, Vec3::Z)).collect(),
        None => vec![Vec3::ZERO; n],
    };
    let tangents = match raw.tangents {
        Some(t) if t.iter().all(|t| t.is_finite()) => t,
        _ => normals.iter().map(|&n| any_tangent(n)).collect(),
    };
    Primitive {
        uv0: raw.uv0.unwrap_or_else(|| vec![Vec2::ZERO; n]),
        uv1: raw.uv1,
        colors: raw.colors,
        indices: raw.indices,
        topology: raw.topology,
        positions: raw.positions,
        normals,
        tangents,
    }
}

/// Un-indexes the triangles and gives each its face normal.
fn flat_shaded(raw: RawPrimitive) -> Primitive {
    let pick = |i: u32| i as usize;
    let positions: Vec<Vec3> =
        raw.indices.iter().map(|&i| raw.positions.get(pick(i)).copied().unwrap_or(Vec3::ZERO)).collect();
    let mut normals = Vec::with_capacity(positions.len());
    for tri in positions.chunks_exact(3) {
        let normal = if let [a, b, c] = *tri { (b - a).cross(c - a) } else { Vec3::Z };
        let normal = sanitize_direction(normal, Vec3::Z);
        normals.extend([normal; 3]);
    }
    let gather2 = |v: &Vec<Vec2>| raw.indices.iter().map(|&i| v.get(pick(i)).copied().unwrap_or(Vec2::ZERO)).collect();
    let gather4 = |v: &Vec<Vec4>, d: Vec4| raw.indices.iter().map(|&i| v.get(pick(i)).copied().unwrap_or(d)).collect();
    Primitive {
        uv0: raw.uv0.as_ref().map(gather2).unwrap_or_default(),
        uv1: raw.uv1.as_ref().map(gather2),
        tangents: raw.tangents.as_ref().map(|t| gather4(t, Vec4::X)).unwrap_or_default(),
        colors: raw.colors.as_ref().map(|c| gather4(c, Vec4::ONE)),
        indices: (0..positions.len()).map(|i| u32::try_from(i).unwrap_or(0)).collect(),
        topology: Topology::Triangles,
        normals,
        positions,
    }
}

fn sanitize_direction(v: Vec3, fallback: Vec3) -> Vec3 {
    if v.is_finite() { v.normalize_or(fallback) } else { fallback }
}

/// A unit tangent perpendicular to `normal`, for meshes without texture coordinates.
fn any_tangent(normal: Vec3) -> Vec4 {
    let helper = if normal.y.abs() < 0.99 { Vec3::Y } else { Vec3::X };
    helper.cross(normal).normalize_or(Vec3::X).extend(1.0)
}

struct MikkInput<'a> {
    prim: &'a Primitive,
    /// The UV set the tangents follow.
    uvs: &'a [Vec2],
    tangents: Vec<Vec4>,
}

impl MikkInput<'_> {
    fn vertex(&self, face: usize, vert: usize) -> usize {
        face.checked_mul(3)
            .and_then(|f| f.checked_add(vert))
            .and_then(|i| self.prim.indices.get(i))
            .map_or(0, |&i| i as usize)
    }
}

impl mikktspace::Geometry for MikkInput<'_> {
    fn num_faces(&self) -> usize {
        self.prim.indices.len() / 3
    }
    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }
    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.prim.positions.get(self.vertex(face, vert)).map_or([0.0; 3], Vec3::to_array)
    }
    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.prim.normals.get(self.vertex(face, vert)).map_or([0.0, 0.0, 1.0], Vec3::to_array)
    }
    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        let uv = self.uvs.get(self.vertex(face, vert)).copied().unwrap_or(Vec2::ZERO);
        // glTF's v runs down the image; MikkTSpace expects it up (as Blender's exporter flips
        // it), so the bitangent sign comes out as glTF's normal maps expect (+Y up).
        if uv.is_finite() { [uv.x, 1.0 - uv.y] } else { [0.0; 2] }
    }
    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        let v = self.vertex(face, vert);
        if let Some(slot) = self.tangents.get_mut(v) {
            *slot = Vec4::from_array(tangent);
        }
    }
}

/// MikkTSpace tangents along UV set 0 (or set 1 with `from_uv1`); vertices it could not
/// handle get a tangent perpendicular to the normal.
fn mikktspace_tangents(prim: &Primitive, from_uv1: bool) -> Vec<Vec4> {
    let uvs = match &prim.uv1 {
        Some(uv1) if from_uv1 => uv1.as_slice(),
        _ => prim.uv0.as_slice(),
    };
    let mut input = MikkInput { prim, uvs, tangents: vec![Vec4::ZERO; prim.positions.len()] };
    // mikktspace 0.3 indexes out of bounds when the used vertices span no volume along their
    // widest axis (all equal) or an infinite one; such meshes get the fallback tangents.
    let (lo, hi) = prim
        .indices
        .iter()
        .filter_map(|&i| prim.positions.get(i as usize))
        .fold((Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    let extent = hi - lo;
    let usable = !prim.indices.is_empty() && extent.is_finite() && extent.max_element() > 0.0;
    // Last line of defence: a panic inside the crate becomes the fallback, not a crash.
    let generated = usable
        && std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| mikktspace::generate_tangents(&mut input)))
            .unwrap_or(false);
    if !generated {
        input.tangents.fill(Vec4::ZERO);
    }
    let mut tangents = input.tangents;
    for (t, &n) in tangents.iter_mut().zip(&prim.normals) {
        if !t.is_finite() || t.truncate().length_squared() < 1e-12 {
            *t = any_tangent(n);
        } else {
            let w = if t.w < 0.0 { -1.0 } else { 1.0 };
            *t = t.truncate().normalize_or(Vec3::X).extend(w);
        }
    }
    tangents
}

/// Concatenates primitives into one mesh with one section per primitive.
/// Returns `None` when there is no primitive; fails if the mesh outgrows u32 indices.
pub(super) fn merge(label: String, mut prims: Vec<Primitive>) -> Result<Option<MeshData>, String> {
    if prims.is_empty() {
        return Ok(None);
    }
    let vertex_count: usize = prims.iter().map(|p| p.positions.len()).sum();
    let index_count: usize = prims.iter().map(|p| p.indices.len()).sum();
    if u32::try_from(vertex_count).is_err() || u32::try_from(index_count).is_err() {
        return Err(format!("mesh '{label}' has {vertex_count} vertices, more than 32-bit indices hold"));
    }
    let any_colors = prims.iter().any(|p| p.colors.is_some());
    let any_uv1 = prims.iter().any(|p| p.uv1.is_some());
    if let [_] = prims.as_slice()
        && let Some(prim) = prims.pop()
    {
        // One primitive (the common case): its arrays become the mesh's without a copy.
        let index_count = u32::try_from(prim.indices.len()).unwrap_or(u32::MAX);
        return Ok(Some(MeshData {
            label,
            positions: prim.positions,
            normals: prim.normals,
            tangents: prim.tangents,
            uv0: prim.uv0,
            uv1: prim.uv1.unwrap_or_default(),
            colors: prim.colors.unwrap_or_default(),
            indices: prim.indices,
            sections: vec![MeshSection { first_index: 0, index_count, topology: prim.topology }],
        }));
    }
    let mut mesh = MeshData {
        label,
        positions: Vec::with_capacity(vertex_count),
        normals: Vec::with_capacity(vertex_count),
        tangents: Vec::with_capacity(vertex_count),
        uv0: Vec::with_capacity(vertex_count),
        uv1: Vec::with_capacity(if any_uv1 { vertex_count } else { 0 }),
        colors: Vec::with_capacity(if any_colors { vertex_count } else { 0 }),
        indices: Vec::with_capacity(index_count),
        sections: Vec::with_capacity(prims.len()),
    };
    for prim in prims {
        // Both fit in u32: checked above against the totals.
        let base = u32::try_from(mesh.positions.len()).unwrap_or(u32::MAX);
        let first_index = u32::try_from(mesh.indices.len()).unwrap_or(u32::MAX);
        let index_count = u32::try_from(prim.indices.len()).unwrap_or(u32::MAX);
        let vertices = prim.positions.len();
        if any_colors {
            match prim.colors {
                Some(c) => mesh.colors.extend(c),
                None => mesh.colors.extend(std::iter::repeat_n(Vec4::ONE, vertices)),
            }
        }
        mesh.positions.extend(prim.positions);
        mesh.normals.extend(prim.normals);
        mesh.tangents.extend(prim.tangents);
        if any_uv1 {
            // A primitive with one set reads it for set 1, as it would on its own.
            mesh.uv1.extend(prim.uv1.as_ref().unwrap_or(&prim.uv0));
        }
        mesh.uv0.extend(prim.uv0);
        mesh.indices.extend(prim.indices.iter().map(|&i| i.saturating_add(base)));
        mesh.sections.push(MeshSection { first_index, index_count, topology: prim.topology });
    }
    Ok(Some(mesh))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_become_lists() {
        assert_eq!(strip_to_list(&[0, 1, 2, 3]), vec![0, 1, 2, 2, 1, 3]);
        assert_eq!(fan_to_list(&[0, 1, 2, 3]), vec![0, 1, 2, 0, 2, 3]);
        assert!(strip_to_list(&[0, 1]).is_empty());
        assert!(fan_to_list(&[]).is_empty());
    }

    #[test]
    fn line_strips_and_loops_become_lists() {
        assert_eq!(line_strip_to_list(&[0, 3, 2, 1]), vec![0, 3, 3, 2, 2, 1]);
        assert_eq!(line_loop_to_list(&[0, 3, 2, 1]), vec![0, 3, 3, 2, 2, 1, 1, 0]);
        assert_eq!(line_loop_to_list(&[4, 5]), vec![4, 5, 5, 4]);
        assert!(line_strip_to_list(&[7]).is_empty() && line_loop_to_list(&[7]).is_empty());
    }

    #[test]
    fn lines_and_points_get_no_triangle_code() {
        for topology in [Topology::Lines, Topology::Points] {
            let raw = RawPrimitive {
                positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE],
                normals: None,
                tangents: None,
                uv0: Some(vec![Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::ONE]),
                uv1: None,
                colors: None,
                indices: vec![0, 1, 2, 3, 3, 0],
                tangent_uv_set: 0,
                topology,
            };
            let shape = Shape::of(&raw);
            assert_eq!(
                completion_bytes(shape),
                4 * (12 + 12 + 16 + 4 + 8),
                "{topology:?}: no un-indexing, no MikkTSpace"
            );
            let mut repairs = Repairs::default();
            let prim = complete(raw, &mut repairs).expect("valid");
            assert!(!repairs.flat_normals && !repairs.generated_tangents, "{topology:?}");
            assert_eq!((prim.positions.len(), prim.indices.len()), (4, 6), "{topology:?}: not un-indexed");
            assert!(prim.normals.iter().all(|n| *n == Vec3::ZERO), "{topology:?}: a missing normal stays zero");
            let mesh = merge("m".into(), vec![prim]).expect("fits").expect("one primitive");
            assert_eq!(mesh.sections[0].topology, topology);
            assert_eq!(mesh.validate(), Ok(()));
        }
        let odd = RawPrimitive {
            positions: vec![Vec3::ZERO; 3],
            normals: None,
            tangents: None,
            uv0: None,
            uv1: None,
            colors: None,
            indices: vec![0, 1, 2],
            tangent_uv_set: 0,
            topology: Topology::Lines,
        };
        assert!(complete(odd, &mut Repairs::default()).is_err(), "an odd line list is not whole lines");
    }

    #[test]
    fn flat_normals_and_tangents_are_filled_in() {
        let raw = RawPrimitive {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE],
            normals: None,
            tangents: None,
            uv0: Some(vec![Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::ONE]),
            uv1: None,
            colors: None,
            indices: vec![0, 1, 2, 2, 1, 3],
            tangent_uv_set: 0,
            topology: Topology::Triangles,
        };
        let mut repairs = Repairs::default();
        let prim = complete(raw, &mut repairs).expect("valid primitive");
        assert!(repairs.flat_normals && repairs.generated_tangents);
        assert_eq!(prim.positions.len(), 6);
        assert!((prim.normals[0] - Vec3::Z).length() < 1e-5);
        assert!((prim.tangents[0].truncate() - Vec3::X).length() < 1e-3, "{:?}", prim.tangents[0]);
        let mesh = merge("m".into(), vec![prim]).expect("fits").expect("one primitive");
        assert_eq!(mesh.validate(), Ok(()));
    }

    #[test]
    fn bad_indices_are_errors() {
        let raw = RawPrimitive {
            positions: vec![Vec3::ZERO; 3],
            normals: None,
            tangents: None,
            uv0: None,
            uv1: None,
            colors: None,
            indices: vec![0, 1, 7],
            tangent_uv_set: 0,
            topology: Topology::Triangles,
        };
        assert!(complete(raw, &mut Repairs::default()).is_err());
    }

    /// A quad whose set 0 runs u along +X and set 1 runs u along +Y.
    fn two_set_quad(tangent_uv_set: u32) -> RawPrimitive {
        let positions = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE.with_z(0.0)];
        RawPrimitive {
            uv0: Some(positions.iter().map(|p| Vec2::new(p.x, p.y)).collect()),
            uv1: Some(positions.iter().map(|p| Vec2::new(p.y, p.x)).collect()),
            normals: Some(vec![Vec3::Z; 4]),
            tangents: None,
            colors: None,
            indices: vec![0, 1, 2, 2, 1, 3],
            tangent_uv_set,
            topology: Topology::Triangles,
            positions,
        }
    }

    #[test]
    fn generated_tangents_follow_the_normal_maps_uv_set() {
        for (set, along) in [(0, Vec3::X), (1, Vec3::Y)] {
            let prim = complete(two_set_quad(set), &mut Repairs::default()).expect("valid primitive");
            for t in &prim.tangents {
                assert!((t.truncate() - along).length() < 1e-3, "set {set}: tangent {t:?}, expected {along}");
            }
        }
    }

    #[test]
    fn merged_primitives_keep_both_sets_and_one_set_stands_in_for_two() {
        let two = complete(two_set_quad(0), &mut Repairs::default()).expect("valid");
        let one = complete(RawPrimitive { uv1: None, ..two_set_quad(0) }, &mut Repairs::default()).expect("valid");
        let mesh = merge("m".into(), vec![two, one]).expect("fits").expect("two primitives");
        assert_eq!(mesh.validate(), Ok(()));
        assert_eq!(mesh.uv1.len(), 8);
        assert_eq!(mesh.uv1[1], Vec2::new(0.0, 1.0), "the first primitive's own set 1");
        assert_eq!(mesh.uv1[5], mesh.uv0[5], "the second reads its set 0 for set 1");
        let alone = complete(RawPrimitive { uv1: None, ..two_set_quad(0) }, &mut Repairs::default()).expect("valid");
        let mesh = merge("m".into(), vec![alone]).expect("fits").expect("one primitive");
        assert!(mesh.uv1.is_empty(), "a mesh with one set stores none for set 1");
    }

    #[test]
    fn lines_and_points_with_bad_indices_or_positions_are_errors() {
        for topology in [Topology::Lines, Topology::Points] {
            let raw = |indices: Vec<u32>, far: f32| RawPrimitive {
                positions: vec![Vec3::ZERO, Vec3::new(far, 0.0, 0.0)],
                normals: None,
                tangents: None,
                uv0: None,
                uv1: None,
                colors: None,
                indices,
                tangent_uv_set: 0,
                topology,
            };
            let out_of_range = complete(raw(vec![0, 9], 1.0), &mut Repairs::default());
            assert!(out_of_range.is_err_and(|e| e.contains("out of range")), "{topology:?}");
            let infinite = complete(raw(vec![0, 1], f32::INFINITY), &mut Repairs::default());
            assert!(infinite.is_err_and(|e| e.contains("non-finite")), "{topology:?}");
        }
    }
}
