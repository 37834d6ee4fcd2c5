//! Triangle meshes from OBJ (via `tobj`) and STL (via `stl_io`) files. A mesh file is read
//! whole, after its size is checked against [`MAX_MESH_BYTES`]; an OBJ's `mtllib` lines are not
//! followed (materials play no part in collision; a `mtllib` naming a device or a FIFO made the
//! reader abort or hang).

use std::io::Read;
use std::path::Path;

/// The largest mesh file read (bytes): 256 MiB, some millions of triangles.
pub const MAX_MESH_BYTES: u64 = 256 << 20;

use super::SceneError;
use crate::geometry::Shape;

/// Reads an `.obj` or `.stl` file into a [`Shape::Mesh`], every coordinate multiplied by `scale`.
pub fn load_mesh(path: &Path, scale: f64) -> Result<Shape, SceneError> {
    let shown = path.display().to_string();
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if !path.is_file() {
        return Err(SceneError::MissingAsset {
            path: shown,
            reason: if path.exists() {
                "it is not a file".into()
            } else {
                "no such file".into()
            },
        });
    }
    let broken = |reason: String| SceneError::BrokenAsset {
        path: shown.clone(),
        reason,
    };
    let missing = |reason: String| SceneError::MissingAsset {
        path: shown.clone(),
        reason,
    };
    let size = std::fs::metadata(path)
        .map_err(|e| missing(e.to_string()))?
        .len();
    if size > MAX_MESH_BYTES {
        return Err(broken(format!(
            "it is {size} bytes, more than the {MAX_MESH_BYTES} a mesh file may have; simplify the mesh"
        )));
    }
    let mut bytes = Vec::with_capacity(size as usize);
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_MESH_BYTES + 1).read_to_end(&mut bytes))
        .map_err(|e| missing(e.to_string()))?;
    if bytes.len() as u64 > MAX_MESH_BYTES {
        return Err(broken(format!(
            "it grew past {MAX_MESH_BYTES} bytes while read"
        )));
    }
    let (vertices, triangles) = match ext.as_str() {
        "obj" => {
            let opts = tobj::LoadOptions {
                triangulate: true,
                single_index: true,
                ..Default::default()
            };
            let mut reader = std::io::Cursor::new(&bytes);
            let (models, _) =
                tobj::load_obj_buf(&mut reader, &opts, |_| Err(tobj::LoadError::OpenFileFailed))
                    .map_err(|e| broken(e.to_string()))?;
            let mut vertices = Vec::new();
            let mut triangles = Vec::new();
            for m in models {
                let base = vertices.len() as u32;
                let p = &m.mesh.positions;
                for c in p.chunks_exact(3) {
                    vertices.push([
                        c[0] as f64 * scale,
                        c[1] as f64 * scale,
                        c[2] as f64 * scale,
                    ]);
                }
                for t in m.mesh.indices.chunks_exact(3) {
                    triangles.push([base + t[0], base + t[1], base + t[2]]);
                }
            }
            (vertices, triangles)
        }
        "stl" => {
            let mut reader = std::io::Cursor::new(&bytes);
            let m = stl_io::read_stl(&mut reader).map_err(|e| broken(e.to_string()))?;
            let vertices = m
                .vertices
                .iter()
                .map(|v| {
                    [
                        v[0] as f64 * scale,
                        v[1] as f64 * scale,
                        v[2] as f64 * scale,
                    ]
                })
                .collect();
            let triangles = m
                .faces
                .iter()
                .map(|f| {
                    [
                        f.vertices[0] as u32,
                        f.vertices[1] as u32,
                        f.vertices[2] as u32,
                    ]
                })
                .collect();
            (vertices, triangles)
        }
        other => {
            return Err(broken(format!(
                "unknown mesh format `.{other}`; use an .obj or .stl file"
            )))
        }
    };
    if triangles.is_empty() {
        return Err(broken("it holds no triangles".into()));
    }
    let shape = Shape::Mesh {
        vertices,
        triangles,
    };
    shape.to_collider().map_err(|e| broken(e.to_string()))?;
    Ok(shape)
}
