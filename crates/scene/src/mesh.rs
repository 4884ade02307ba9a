//! Reading OBJ (tobj) and STL (stl_io) files into vertices and polygonal faces, merging
//! duplicated vertices and coplanar adjacent faces.

use std::collections::BTreeMap;
use std::io::{BufReader, Cursor};
use std::path::Path;

use glam::DVec3;

use crate::error::SceneError;

/// A raw polygon soup: vertices and faces as vertex-index lists.
pub(crate) type RawMesh = (Vec<DVec3>, Vec<Vec<usize>>);

/// Reads `.obj` or `.stl` (ASCII or binary) from `mesh`; `scene` and `object` label errors.
pub(crate) fn load_mesh_file(
    mesh: &Path,
    scene: &Path,
    object: &str,
) -> Result<RawMesh, SceneError> {
    let err = |message: String| SceneError::MeshFile {
        path: scene.to_path_buf(),
        object: object.to_string(),
        mesh: mesh.to_path_buf(),
        message,
    };
    let bytes = std::fs::read(mesh).map_err(|e| err(format!("cannot read: {e}")))?;
    let ext = mesh
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let (vertices, faces) = match ext.as_str() {
        "obj" => read_obj(&bytes).map_err(err)?,
        "stl" => read_stl(&bytes).map_err(err)?,
        other => {
            return Err(err(format!(
                "unsupported extension `{other}`; use .obj or .stl"
            )));
        }
    };
    if let Some((i, _)) = vertices.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(err(format!("vertex {i} has a non-finite coordinate")));
    }
    let (vertices, faces) = weld_vertices(&vertices, &faces);
    Ok(merge_coplanar_faces(vertices, faces))
}

fn read_obj(bytes: &[u8]) -> Result<RawMesh, String> {
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = BufReader::new(Cursor::new(bytes));
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| format!("not a valid OBJ file: {e}"))?;
    let mut vertices = Vec::new();
    let mut faces = Vec::new();
    for model in &models {
        let m = &model.mesh;
        let base = vertices.len();
        for p in m.positions.chunks_exact(3) {
            vertices.push(DVec3::new(
                f64::from(p[0]),
                f64::from(p[1]),
                f64::from(p[2]),
            ));
        }
        let arities: Vec<usize> = if m.face_arities.is_empty() {
            vec![3; m.indices.len() / 3]
        } else {
            m.face_arities.iter().map(|a| *a as usize).collect()
        };
        let mut k = 0;
        for a in arities {
            let Some(idx) = m.indices.get(k..k + a) else {
                return Err("face indices run past the end of the index list".into());
            };
            faces.push(idx.iter().map(|i| base + *i as usize).collect());
            k += a;
        }
    }
    if faces.is_empty() {
        return Err("contains no faces".into());
    }
    Ok((vertices, faces))
}

fn read_stl(bytes: &[u8]) -> Result<RawMesh, String> {
    let mut cursor = Cursor::new(bytes);
    let mesh = stl_io::read_stl(&mut cursor).map_err(|e| format!("not a valid STL file: {e}"))?;
    let vertices = mesh
        .vertices
        .iter()
        .map(|v| DVec3::new(f64::from(v.0[0]), f64::from(v.0[1]), f64::from(v.0[2])))
        .collect();
    let faces: Vec<Vec<usize>> = mesh.faces.iter().map(|f| f.vertices.to_vec()).collect();
    if faces.is_empty() {
        return Err("contains no triangles".into());
    }
    Ok((vertices, faces))
}

/// Merges vertices with bit-identical coordinates (STL repeats every vertex per triangle).
fn weld_vertices(vertices: &[DVec3], faces: &[Vec<usize>]) -> RawMesh {
    let mut index: BTreeMap<[u64; 3], usize> = BTreeMap::new();
    let mut remap = Vec::with_capacity(vertices.len());
    let mut out = Vec::new();
    for v in vertices {
        // +0.0 and -0.0 are the same point.
        let key = [v.x + 0.0, v.y + 0.0, v.z + 0.0].map(f64::to_bits);
        let i = *index.entry(key).or_insert_with(|| {
            out.push(*v);
            out.len() - 1
        });
        remap.push(i);
    }
    let faces = faces
        .iter()
        .map(|f| {
            f.iter()
                .map(|&i| remap.get(i).copied().unwrap_or(usize::MAX))
                .collect()
        })
        .collect();
    (out, faces)
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// Merges edge-adjacent coplanar faces (normals within 1e-5 rad, planes within 1e-7 × the
/// diameter) into one polygon when their union's boundary is a single loop; otherwise leaves
/// them as they are. Faces with out-of-range indices or zero area are left alone for the
/// validation to report.
pub(crate) fn merge_coplanar_faces(vertices: Vec<DVec3>, faces: Vec<Vec<usize>>) -> RawMesh {
    let nv = vertices.len();
    let valid = |f: &Vec<usize>| f.len() >= 3 && f.iter().all(|&i| i < nv);
    let (lo, hi) = vertices.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), v| (lo.min(*v), hi.max(*v)),
    );
    let diameter = (hi - lo).length();
    let planes: Vec<Option<(DVec3, f64)>> = faces
        .iter()
        .map(|f| {
            if !valid(f) {
                return None;
            }
            let pts: Vec<DVec3> = f.iter().map(|&i| vertices[i]).collect();
            let mut s = DVec3::ZERO;
            for k in 0..pts.len() {
                s += pts[k].cross(pts[(k + 1) % pts.len()]);
            }
            let len = s.length();
            if len <= 1e-24 {
                return None;
            }
            let n = s / len;
            Some((n, n.dot(pts[0])))
        })
        .collect();
    let mut edges: BTreeMap<(usize, usize), Vec<usize>> = BTreeMap::new();
    for (fi, f) in faces.iter().enumerate() {
        if planes[fi].is_none() {
            continue;
        }
        for k in 0..f.len() {
            let (a, b) = (f[k], f[(k + 1) % f.len()]);
            edges.entry((a.min(b), a.max(b))).or_default().push(fi);
        }
    }
    let mut parent: Vec<usize> = (0..faces.len()).collect();
    let cos_tol = (1e-5f64).cos();
    for users in edges.values() {
        if let [f, g] = users[..]
            && let (Some((nf, of)), Some((ng, og))) = (planes[f], planes[g])
            && nf.dot(ng) >= cos_tol
            && (of - og).abs() <= 1e-7 * diameter
        {
            let (rf, rg) = (find(&mut parent, f), find(&mut parent, g));
            if rf != rg {
                parent[rf.max(rg)] = rf.min(rg);
            }
        }
    }
    let mut groups: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for fi in 0..faces.len() {
        let r = find(&mut parent, fi);
        groups.entry(r).or_default().push(fi);
    }
    let mut out = Vec::with_capacity(groups.len());
    for members in groups.values() {
        if let [only] = members[..] {
            out.push(faces[only].clone());
            continue;
        }
        match boundary_loop(&faces, members) {
            Some(poly) => out.push(poly),
            None => out.extend(members.iter().map(|&m| faces[m].clone())),
        }
    }
    (vertices, out)
}

/// The single boundary loop of a group of faces, or `None` if there are holes or pinches.
fn boundary_loop(faces: &[Vec<usize>], members: &[usize]) -> Option<Vec<usize>> {
    let mut directed: BTreeMap<(usize, usize), usize> = BTreeMap::new();
    for &m in members {
        let f = &faces[m];
        for k in 0..f.len() {
            *directed.entry((f[k], f[(k + 1) % f.len()])).or_default() += 1;
        }
    }
    let mut next: BTreeMap<usize, usize> = BTreeMap::new();
    for (&(a, b), &count) in &directed {
        if directed.contains_key(&(b, a)) {
            continue;
        }
        if count != 1 || next.insert(a, b).is_some() {
            return None;
        }
    }
    let (&start, _) = next.iter().next()?;
    let mut poly = vec![start];
    let mut cur = *next.get(&start)?;
    while cur != start {
        if poly.len() > next.len() {
            return None;
        }
        poly.push(cur);
        cur = *next.get(&cur)?;
    }
    (poly.len() == next.len()).then_some(poly)
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn two_triangles_merge_into_a_quad() {
        let v = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::Y,
            DVec3::Z,
        ];
        let f = vec![vec![0, 1, 2], vec![0, 2, 3], vec![0, 4, 1]];
        let (_, out) = merge_coplanar_faces(v, f);
        assert_eq!(out.len(), 2);
        assert_eq!(out[0], vec![0, 1, 2, 3]);
    }
}
