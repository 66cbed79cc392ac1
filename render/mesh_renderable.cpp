#include "render/mesh_renderable.h"

#include <epoxy/gl.h>

#include <Eigen/Geometry>

#include <cmath>

namespace crownprep::render {

MeshGpuData prepare_mesh_data(const geo::MeshArrays& soup) {
    MeshGpuData out;
    const std::size_t nv = soup.num_vertices();
    std::vector<Eigen::Vector3d> normals(nv, Eigen::Vector3d::Zero());
    out.indices.reserve(soup.num_triangles() * 3);
    for (const auto& f : soup.triangles) {
        if (f[0] >= nv || f[1] >= nv || f[2] >= nv) continue;  // validated upstream; never read OOB
        const Eigen::Vector3d& a = soup.positions[f[0]];
        // Unnormalised cross product = 2·area·normal: area weighting for free.
        Eigen::Vector3d n = (soup.positions[f[1]] - a).cross(soup.positions[f[2]] - a);
        for (auto v : f) normals[v] += n;
        out.indices.insert(out.indices.end(), {f[0], f[1], f[2]});
    }
    out.vertices.resize(nv * 6);
    glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
    for (std::size_t i = 0; i < nv; ++i) {
        const auto& p = soup.positions[i];
        Eigen::Vector3d n = normals[i];
        double len = n.norm();
        n = len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d(0, 0, 1);
        float* v = out.vertices.data() + 6 * i;
        v[0] = static_cast<float>(p.x());
        v[1] = static_cast<float>(p.y());
        v[2] = static_cast<float>(p.z());
        v[3] = static_cast<float>(n.x());
        v[4] = static_cast<float>(n.y());
        v[5] = static_cast<float>(n.z());
        lo = glm::min(lo, glm::vec3(v[0], v[1], v[2]));
        hi = glm::max(hi, glm::vec3(v[0], v[1], v[2]));
    }
    if (nv) {
        out.bounds_min = lo;
        out.bounds_max = hi;
    }
    return out;
}

MeshGpuData prepare_mesh_data(const geo::TriMesh& mesh) { return prepare_mesh_data(geo::to_arrays(mesh)); }

void MeshRenderable::set_data(MeshGpuData data) {
    data_ = std::move(data);
    dirty_ = true;
}

void MeshRenderable::set_field(std::vector<float> values) {
    field_ = std::move(values);
    field_dirty_ = true;
}

void MeshRenderable::upload_if_dirty() {
    if (field_dirty_ || dirty_) {
        vao_.bind();
        // Attribute 2 reads the field only when it matches the vertex count; otherwise the
        // constant 0 (and FieldStyle::None) applies.
        if (!field_.empty() && field_.size() == data_.num_vertices()) {
            field_vbo_.upload(field_.data(), field_.size() * sizeof(float));
            gl::VertexArray::float_attribute(2, 1, sizeof(float), 0);
        } else {
            glDisableVertexAttribArray(2);
            glVertexAttrib1f(2, 0.0f);
        }
        glBindVertexArray(0);
        field_dirty_ = false;
    }
    if (!dirty_) return;
    vao_.bind();
    vbo_.upload(data_.vertices.data(), data_.vertices.size() * sizeof(float));
    gl::VertexArray::float_attribute(0, 3, 6 * sizeof(float), 0);
    gl::VertexArray::float_attribute(1, 3, 6 * sizeof(float), 3 * sizeof(float));
    ebo_.upload(data_.indices.data(), data_.indices.size() * sizeof(std::uint32_t));
    glBindVertexArray(0);
    num_indices_ = data_.indices.size();
    dirty_ = false;
}

void MeshRenderable::draw() {
    upload_if_dirty();
    if (num_indices_ == 0) return;
    vao_.bind();
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(num_indices_), GL_UNSIGNED_INT, nullptr);
    glBindVertexArray(0);
}

}  // namespace crownprep::render
