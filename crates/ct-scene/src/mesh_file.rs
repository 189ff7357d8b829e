//! Mesh files: binary and ASCII STL (via `stl_io`).

use ct_types::TriMesh;

/// Parses STL bytes (binary or ASCII) into a mesh in the file's units (metres for URDF).
pub fn parse_stl(bytes: &[u8]) -> Result<TriMesh, String> {
    let mut cursor = std::io::Cursor::new(bytes);
    let mesh = stl_io::read_stl(&mut cursor).map_err(|e| format!("not a readable STL file: {e}"))?;
    if mesh.faces.is_empty() {
        return Err("the STL file holds no triangles".to_string());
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
}
