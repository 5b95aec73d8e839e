//! Procedural meshes the editor ships: cube, UV sphere and plane, with normals, tangents and
//! UVs, as [`MeshData`].

use glam::{Vec2, Vec3, Vec4};

use crate::assets::{MeshData, MeshSection, Topology};

fn finish(
    label: &str,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    tangents: Vec<Vec4>,
    uv0: Vec<Vec2>,
    indices: Vec<u32>,
) -> MeshData {
    let count = indices.len() as u32;
    MeshData {
        label: label.to_owned(),
        positions,
        normals,
        tangents,
        uv0,
        uv1: Vec::new(),
        colors: Vec::new(),
        indices,
        sections: vec![MeshSection { first_index: 0, index_count: count, topology: Topology::Triangles }],
    }
}

/// An axis-aligned cube of edge `size` centred on the origin.
pub fn cube(size: f32) -> MeshData {
    let h = size * 0.5;
    let faces = [
        (Vec3::X, Vec3::NEG_Z),
        (Vec3::NEG_X, Vec3::Z),
        (Vec3::Y, Vec3::X),
        (Vec3::NEG_Y, Vec3::X),
        (Vec3::Z, Vec3::X),
        (Vec3::NEG_Z, Vec3::NEG_X),
    ];
    let (mut p, mut n, mut t, mut uv, mut idx) = (vec![], vec![], vec![], vec![], vec![]);
    for (normal, tangent) in faces {
        let bitangent = normal.cross(tangent);
        let base = p.len() as u32;
        for (u, v) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            let corner = normal + tangent * (u * 2.0 - 1.0) + bitangent * (v * 2.0 - 1.0);
            p.push(corner * h);
            n.push(normal);
            t.push(tangent.extend(1.0));
            uv.push(Vec2::new(u, 1.0 - v));
        }
        idx.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    finish("cube", p, n, t, uv, idx)
}

/// A UV sphere of `radius` with `segments` around and `rings` from pole to pole.
pub fn sphere(radius: f32, segments: u32, rings: u32) -> MeshData {
    let (segments, rings) = (segments.max(3), rings.max(2));
    let (mut p, mut n, mut t, mut uv, mut idx) = (vec![], vec![], vec![], vec![], vec![]);
    for ring in 0..=rings {
        let v = ring as f32 / rings as f32;
        let theta = v * std::f32::consts::PI;
        for seg in 0..=segments {
            let u = seg as f32 / segments as f32;
            let phi = u * std::f32::consts::TAU;
            let normal = Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin());
            p.push(normal * radius);
            n.push(normal);
            t.push(Vec3::new(-phi.sin(), 0.0, -phi.cos()).extend(1.0));
            uv.push(Vec2::new(u, v));
        }
    }
    let stride = segments + 1;
    for ring in 0..rings {
        for seg in 0..segments {
            let a = ring * stride + seg;
            let b = a + stride;
            idx.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    finish("sphere", p, n, t, uv, idx)
}

/// A square in the XZ plane facing +Y, `size` on a side, UVs tiled `uv_repeat` times.
pub fn plane(size: f32, uv_repeat: f32) -> MeshData {
    let h = size * 0.5;
    let p = vec![Vec3::new(-h, 0.0, -h), Vec3::new(-h, 0.0, h), Vec3::new(h, 0.0, h), Vec3::new(h, 0.0, -h)];
    let uv = vec![Vec2::ZERO, Vec2::new(0.0, uv_repeat), Vec2::splat(uv_repeat), Vec2::new(uv_repeat, 0.0)];
    finish("plane", p, vec![Vec3::Y; 4], vec![Vec4::new(1.0, 0.0, 0.0, 1.0); 4], uv, vec![0, 1, 2, 0, 2, 3])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primitives_are_valid_and_wound_outwards() {
        for mesh in [cube(1.0), sphere(1.0, 16, 8), plane(2.0, 1.0)] {
            mesh.validate().expect("valid");
            // Counter-clockwise triangles have geometric normals agreeing with vertex normals.
            for tri in mesh.indices.chunks(3) {
                let [a, b, c] = [tri[0], tri[1], tri[2]].map(|i| mesh.positions[i as usize]);
                let geometric = (b - a).cross(c - a);
                if geometric.length_squared() < 1e-10 {
                    continue;
                }
                let normal =
                    mesh.normals[tri[0] as usize] + mesh.normals[tri[1] as usize] + mesh.normals[tri[2] as usize];
                assert!(geometric.dot(normal) > 0.0, "{} has an inward triangle", mesh.label);
            }
        }
    }
}
