//! Mesh files: binary and ASCII STL (via `stl_io`), at most
//! [`MAX_MESH_TRIANGLES`](crate::bounds::MAX_MESH_TRIANGLES) triangles.

use ct_types::TriMesh;

use crate::bounds::MAX_MESH_TRIANGLES;

/// Bytes of a binary STL: an 80-byte header, a triangle count, 50 bytes per triangle.
const BINARY_HEADER: usize = 84;
const BINARY_TRIANGLE: usize = 50;

/// Parses STL bytes (binary or ASCII) into a mesh in the file's units (metres for URDF).
/// A mesh of more than [`MAX_MESH_TRIANGLES`] triangles is refused (a binary file by its
/// size, before it is parsed; what parsing allocates is bounded by the file's size, which
/// readers bound by [`MAX_FILE_BYTES`](crate::bounds::MAX_FILE_BYTES)).
pub fn parse_stl(bytes: &[u8]) -> Result<TriMesh, String> {
    parse_stl_at_most(bytes, MAX_MESH_TRIANGLES)
}

fn parse_stl_at_most(bytes: &[u8], max_triangles: usize) -> Result<TriMesh, String> {
    let too_many = |n: usize| format!("the STL file holds {n} triangles, more than the {max_triangles} a mesh may have (simplify it)");
    if let Some(c) = bytes.get(80..BINARY_HEADER) {
        let n = u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as usize;
        if n > max_triangles && (bytes.len() - BINARY_HEADER) / BINARY_TRIANGLE == n {
            return Err(too_many(n));
        }
    }
    let mut cursor = std::io::Cursor::new(bytes);
    let mesh = stl_io::read_stl(&mut cursor).map_err(|e| format!("not a readable STL file: {e}"))?;
    if mesh.faces.is_empty() {
        return Err("the STL file holds no triangles".to_string());
    }
    if mesh.faces.len() > max_triangles {
        return Err(too_many(mesh.faces.len()));
    }
    let positions: Vec<[f32; 3]> = mesh.vertices.iter().map(|v| [v[0], v[1], v[2]]).collect();
    let triangles: Vec<[u32; 3]> = mesh.faces.iter().map(|f| f.vertices.map(|i| i as u32)).collect();
    let out = TriMesh { positions, triangles };
    out.check()?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_ascii_stl_and_rejects_garbage() {
        let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        let m = parse_stl(ascii.as_bytes()).expect("valid");
        assert_eq!(m.triangles.len(), 1);
        assert_eq!(m.positions.len(), 3);
        assert!(parse_stl(b"definitely not a mesh").is_err());
    }

    fn binary(triangles: usize) -> Vec<u8> {
        let mut b = vec![0u8; 80];
        b.extend_from_slice(&(triangles as u32).to_le_bytes());
        for k in 0..triangles {
            b.extend_from_slice(&[0u8; 12]);
            for v in [[0.0f32, 0.0, k as f32], [1.0, 0.0, k as f32], [0.0, 1.0, k as f32]] {
                v.iter().for_each(|c| b.extend_from_slice(&c.to_le_bytes()));
            }
            b.extend_from_slice(&[0, 0]);
        }
        b
    }

    #[test]
    fn meshes_over_the_triangle_limit_are_refused_by_count() {
        assert_eq!(parse_stl_at_most(&binary(3), 3).expect("at the limit").triangles.len(), 3);
        let msg = parse_stl_at_most(&binary(4), 3).expect_err("over");
        assert!(msg.contains("4 triangles, more than the 3"), "{msg}");
        // A header claiming more than the limit is refused only when the file is that long;
        // a short one is an ordinary read error.
        let mut short = binary(2);
        short[80..84].copy_from_slice(&4_000_000u32.to_le_bytes());
        assert!(parse_stl(&short).expect_err("truncated").contains("not a readable STL"));
    }
}
