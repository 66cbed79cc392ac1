#pragma once
// MeshRenderable: a triangle mesh on the GPU (float positions + smooth vertex normals, uint32
// indices). The CPU-side arrays can be prepared on any thread (prepare_mesh_data); the upload
// happens lazily on the GL thread the next time the mesh is drawn after a change.

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

#include "geometry/core/mesh.h"
#include "render/gl/buffers.h"

namespace crownprep::render {

/// Interleaved vertices (px py pz nx ny nz, float) and triangle indices, ready for upload.
struct MeshGpuData {
    std::vector<float> vertices;
    std::vector<std::uint32_t> indices;
    glm::vec3 bounds_min{0.0f}, bounds_max{0.0f};
    std::size_t num_vertices() const { return vertices.size() / 6; }
    std::size_t num_triangles() const { return indices.size() / 3; }
};

/// Converts to floats with area-weighted smooth vertex normals. Thread-safe, GL-free.
MeshGpuData prepare_mesh_data(const geo::MeshArrays& soup);
MeshGpuData prepare_mesh_data(const geo::TriMesh& mesh);

class MeshRenderable {
public:
    MeshRenderable() = default;
    explicit MeshRenderable(MeshGpuData data) { set_data(std::move(data)); }

    /// Replaces the geometry; uploaded on the next upload_if_dirty()/draw().
    void set_data(MeshGpuData data);
    void set_mesh(const geo::TriMesh& mesh) { set_data(prepare_mesh_data(mesh)); }
    void mark_dirty() { dirty_ = true; }
    /// One scalar per vertex (deviation in mm, normalised geodesic distance, ...), coloured by
    /// DrawObject::field; kFieldNoData marks vertices without a value. Empty clears it.
    void set_field(std::vector<float> values);
    bool has_field() const { return !field_.empty(); }

    /// Uploads if the data changed since the last upload; needs a current GL context.
    void upload_if_dirty();
    /// Binds the VAO and issues one glDrawElements (GL thread).
    void draw();

    std::size_t num_triangles() const { return num_indices_ / 3; }
    glm::vec3 bounds_min() const { return data_.bounds_min; }
    glm::vec3 bounds_max() const { return data_.bounds_max; }
    /// The CPU copy (kept for re-upload after a context loss and for bounds).
    const MeshGpuData& data() const { return data_; }

private:
    MeshGpuData data_;
    gl::VertexArray vao_;
    gl::Buffer vbo_{GL_ARRAY_BUFFER};
    gl::Buffer ebo_{GL_ELEMENT_ARRAY_BUFFER};
    gl::Buffer field_vbo_{GL_ARRAY_BUFFER};
    std::vector<float> field_;
    std::size_t num_indices_ = 0;
    bool dirty_ = false;
    bool field_dirty_ = false;
};

}  // namespace crownprep::render
