#pragma once
// Mesh files in and out: STL (binary and ASCII), PLY, OBJ, OFF, glTF and GLB, in millimetres.
// Every reader validates what it reads (finite coordinates, index range, counts against the file
// size) and either returns a clear Error naming the file, or repairs and says so in a Report.
// Every writer is atomic: the file appears whole under its name or not at all.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/report.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

enum class MeshFormat { Stl, Ply, Obj, Off, Gltf, Glb };

/// Short lower-case name of a format ("stl", "glb"), for messages and JSON.
const char* to_string(MeshFormat format);

/// The format of a mesh file, by extension (case-insensitive: .stl .ply .obj .off .gltf .glb).
/// A path without an extension is sniffed from its first bytes (binary STL by size 84 + 50·n,
/// ASCII STL by "solid", "ply", "OFF", the glTF magic, a JSON object, OBJ "v " lines).
/// Errors: Unsupported (unknown extension, unrecognised content), Io (no extension and the file
/// cannot be read).
[[nodiscard]] Result<MeshFormat> mesh_format_for(const std::filesystem::path& path);

struct MeshReadOptions {
    /// Merge vertices with identical coordinates (STL and glTF store them once per corner).
    bool weld_stl = true;
    /// 0 merges exact float triples only; > 0 merges a corner into an earlier vertex within this
    /// distance (mm; greedy, in file order).
    double weld_tolerance_mm = 0.0;
    /// Files larger than this are refused before any byte is read (bytes).
    std::uintmax_t max_file_bytes = 4ull << 30;
    /// Re-orient faces consistently per connected component (BFS over faces) and flip closed
    /// components whose signed volume is negative. Reported in the Report when it changes faces.
    bool repair_orientation = true;
};

/// Reads a triangle mesh (mm). Polygons are fan-triangulated; a multi-object glTF or a
/// multi-solid STL is merged into one mesh. Stored normals are ignored and recomputed.
/// Repairs (each counted in `report`): faces repeating a vertex dropped, duplicated faces dropped,
/// faces that would make a non-manifold edge dropped, inconsistent orientation fixed, extra
/// trailing bytes after a binary STL ignored.
/// Errors: Io (missing, unreadable, larger than `max_file_bytes`), InvalidInput (truncated or
/// malformed file, NaN/Inf coordinate naming the vertex or facet, index out of range, header
/// counts the file cannot hold, no triangles), Unsupported (unknown format, binary OFF, sparse or
/// quantized glTF accessors).
[[nodiscard]] Result<TriMesh> read_mesh(const std::filesystem::path& path, Report* report = nullptr,
                                        const MeshReadOptions& options = {});

/// Parses a mesh file into a welded soup without building the TriMesh and without the repairs of
/// read_mesh (for tools and benchmarks that only need arrays). Faces are not deduplicated.
/// Errors: as read_mesh, except that "no triangles" is not checked.
[[nodiscard]] Result<MeshArrays> read_mesh_arrays(const std::filesystem::path& path,
                                                  Report* report = nullptr,
                                                  const MeshReadOptions& options = {});

/// One named, coloured mesh of a scene.
struct SceneObject {
    std::string name;
    TriMesh mesh;
    std::array<float, 4> rgba{0.85f, 0.85f, 0.85f, 1.f};  ///< linear RGBA in [0, 1]
};

/// Reads every object of a file. glTF/GLB: one object per mesh primitive in TRIANGLES mode
/// reached from the scene's nodes (node transforms applied; other modes skipped with a warning),
/// named after the node (or mesh) with "#k" for extra primitives, coloured by the material's
/// baseColorFactor. Other formats: one object named after the file stem.
/// Errors: as read_mesh; InvalidInput when no object has triangles.
[[nodiscard]] Result<std::vector<SceneObject>> read_scene(const std::filesystem::path& path,
                                                          Report* report = nullptr,
                                                          const MeshReadOptions& options = {});

struct MeshWriteOptions {
    /// STL and PLY: binary (float32, little endian) or ASCII. OBJ/OFF are always text (shortest
    /// round-trip decimal of the double); glTF/GLB always store float32.
    bool binary = true;
    /// Binary PLY only: store the coordinates as float64, exactly as computed (a saved plan reads
    /// back what it computed; float32 can make neighbouring vertices of a fine cut coincide).
    bool double_precision = false;
};

/// Writes a mesh, the format chosen by extension (.stl .ply .obj .off .gltf .glb), atomically.
/// Deleted elements are skipped; indices are compacted.
/// Errors: Unsupported (unknown extension), InvalidInput (empty mesh, more than 2^32-1 vertices),
/// Io (folder missing, disk full, rename failed; the old file is then left untouched).
[[nodiscard]] Result<void> write_mesh(const std::filesystem::path& path, const TriMesh& mesh,
                                      const MeshWriteOptions& options = {});

/// Writes several named, coloured meshes to one .gltf (buffer embedded as base64) or .glb file,
/// atomically: one node, mesh and material (baseColorFactor = rgba) per object.
/// Errors: Unsupported (extension other than .gltf/.glb), InvalidInput (no objects), Io.
[[nodiscard]] Result<void> write_scene(const std::filesystem::path& path,
                                       const std::vector<SceneObject>& objects);

}  // namespace crownprep::geo
