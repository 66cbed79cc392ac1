// glTF 2.0 (.gltf with embedded or external buffers, .glb) through tinygltf: every TRIANGLES
// primitive reached from the scene's nodes, node transforms applied, named and coloured. Accessor
// ranges are bounds-checked here; tinygltf's bool + err/warn become an Error + warnings.
// Images are never decoded (the loader callback is a no-op): meshes only.

#include <cmath>
#include <cstring>
#include <functional>
#include <sstream>
#include <string>

#include <tiny_gltf.h>

#include <Eigen/Geometry>

#include "geometry/io/mesh_io_detail.h"

namespace crownprep::geo::io_detail {
namespace {

bool skip_image(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                const unsigned char*, int, void*) {
    return true;
}

std::size_t component_bytes(int type) {
    switch (type) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            return 1;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
            return 2;
        case TINYGLTF_COMPONENT_TYPE_INT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        case TINYGLTF_COMPONENT_TYPE_FLOAT:
            return 4;
        default:
            return 0;
    }
}

/// Pointer to element i of an accessor after checking the whole range lies inside the buffer.
struct AccessorView {
    const unsigned char* base = nullptr;
    std::size_t stride = 0;
    std::size_t count = 0;
    int component_type = 0;
};

Result<AccessorView> view_of(const tinygltf::Model& model, int accessor_index, int components,
                             const std::string& what) {
    if (accessor_index < 0 || accessor_index >= static_cast<int>(model.accessors.size()))
        return make_error(
            ErrorCode::InvalidInput,
            what + ": accessor " + std::to_string(accessor_index) + " does not exist");
    const auto& acc = model.accessors[static_cast<std::size_t>(accessor_index)];
    if (acc.sparse.isSparse)
        return make_error(ErrorCode::Unsupported, what + ": sparse accessors are not supported");
    if (acc.bufferView < 0 || acc.bufferView >= static_cast<int>(model.bufferViews.size()))
        return make_error(ErrorCode::InvalidInput, what + ": accessor has no valid bufferView");
    const auto& bv = model.bufferViews[static_cast<std::size_t>(acc.bufferView)];
    if (bv.buffer < 0 || bv.buffer >= static_cast<int>(model.buffers.size()))
        return make_error(ErrorCode::InvalidInput, what + ": bufferView has no valid buffer");
    const auto& buf = model.buffers[static_cast<std::size_t>(bv.buffer)];
    const std::size_t cbytes = component_bytes(acc.componentType);
    if (cbytes == 0) return make_error(ErrorCode::InvalidInput, what + ": unknown component type");
    const std::size_t elem = cbytes * static_cast<std::size_t>(components);
    const std::size_t stride = bv.byteStride ? bv.byteStride : elem;
    const std::size_t start = bv.byteOffset + acc.byteOffset;
    if (acc.count > 0) {
        const double last = double(start) + double(stride) * double(acc.count - 1) + double(elem);
        if (stride < elem || last > double(bv.byteOffset + bv.byteLength) ||
            last > double(buf.data.size()))
            return make_error(ErrorCode::InvalidInput,
                              what + ": accessor range lies outside its buffer");
    }
    return AccessorView{buf.data.data() + start, stride, acc.count, acc.componentType};
}

Eigen::Matrix4d node_matrix(const tinygltf::Node& node) {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    if (node.matrix.size() == 16) {
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r) m(r, c) = node.matrix[static_cast<std::size_t>(4 * c + r)];
        return m;
    }
    Eigen::Affine3d t = Eigen::Affine3d::Identity();
    if (node.translation.size() == 3)
        t.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
    if (node.rotation.size() == 4)
        t.rotate(Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1],
                                    node.rotation[2])
                     .normalized());
    if (node.scale.size() == 3)
        t.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
    return t.matrix();
}

Result<RawObject> primitive_object(const tinygltf::Model& model, const tinygltf::Primitive& prim,
                                   const Eigen::Matrix4d& xf, const std::string& name) {
    RawObject obj;
    obj.name = name;
    auto pos_it = prim.attributes.find("POSITION");
    if (pos_it == prim.attributes.end())
        return make_error(ErrorCode::InvalidInput, name + ": primitive has no POSITION attribute");
    auto pv = view_of(model, pos_it->second, 3, name + " POSITION");
    if (!pv) return pv.error();
    if (pv->component_type != TINYGLTF_COMPONENT_TYPE_FLOAT)
        return make_error(ErrorCode::Unsupported,
                          name + ": quantized (non-float) positions are not supported");
    obj.soup.positions.resize(pv->count);
    for (std::size_t i = 0; i < pv->count; ++i) {
        float f[3];
        std::memcpy(f, pv->base + i * pv->stride, sizeof f);
        const Eigen::Vector4d p = xf * Eigen::Vector4d(f[0], f[1], f[2], 1.0);
        obj.soup.positions[i] = p.head<3>();
        if (!obj.soup.positions[i].allFinite())
            return make_error(ErrorCode::InvalidInput,
                              name + ": vertex " + std::to_string(i) +
                                  " has a non-finite coordinate (NaN or Inf)");
    }
    std::vector<std::uint32_t> idx;
    if (prim.indices >= 0) {
        auto iv = view_of(model, prim.indices, 1, name + " indices");
        if (!iv) return iv.error();
        idx.resize(iv->count);
        for (std::size_t i = 0; i < iv->count; ++i) {
            const unsigned char* p = iv->base + i * iv->stride;
            switch (iv->component_type) {
                case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
                    idx[i] = *p;
                    break;
                case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
                    std::uint16_t u;
                    std::memcpy(&u, p, 2);
                    idx[i] = u;
                    break;
                }
                case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
                    std::uint32_t u;
                    std::memcpy(&u, p, 4);
                    idx[i] = u;
                    break;
                }
                default:
                    return make_error(ErrorCode::InvalidInput,
                                      name + ": indices must be unsigned integers");
            }
        }
    } else {
        idx.resize(pv->count);
        for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<std::uint32_t>(i);
    }
    if (idx.size() % 3)
        return make_error(
            ErrorCode::InvalidInput,
            name + ": index count " + std::to_string(idx.size()) + " is not a multiple of 3");
    obj.soup.triangles.resize(idx.size() / 3);
    for (std::size_t t = 0; t < obj.soup.triangles.size(); ++t)
        obj.soup.triangles[t] = {idx[3 * t], idx[3 * t + 1], idx[3 * t + 2]};
    // A mirroring transform turns the faces inside out; undo that.
    if (xf.topLeftCorner<3, 3>().determinant() < 0)
        for (auto& t : obj.soup.triangles) std::swap(t[1], t[2]);
    if (prim.material >= 0 && prim.material < static_cast<int>(model.materials.size())) {
        const auto& c = model.materials[static_cast<std::size_t>(prim.material)]
                            .pbrMetallicRoughness.baseColorFactor;
        if (c.size() == 4)
            for (int k = 0; k < 4; ++k)
                obj.rgba[static_cast<std::size_t>(k)] =
                    static_cast<float>(c[static_cast<std::size_t>(k)]);
    }
    return obj;
}

}  // namespace

Result<std::vector<RawObject>> parse_gltf(const std::filesystem::path& path, std::string_view bytes,
                                          bool binary, Report& report,
                                          const MeshReadOptions& options) {
    tinygltf::Model model;
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(&skip_image, nullptr);
    std::string err, warn;
    const std::string base_dir = path.has_parent_path() ? path.parent_path().string() : ".";
    bool ok = false;
    try {
        // tinygltf may throw from its JSON parser on hostile input: convert here.
        ok = binary ? loader.LoadBinaryFromMemory(
                          &model, &err, &warn, reinterpret_cast<const unsigned char*>(bytes.data()),
                          static_cast<unsigned int>(bytes.size()), base_dir)
                    : loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(),
                                                 static_cast<unsigned int>(bytes.size()), base_dir);
    } catch (const std::exception& e) {
        return make_error(ErrorCode::InvalidInput, std::string("glTF parse failed: ") + e.what());
    }
    if (!warn.empty()) report.warn("glTF: " + warn.substr(0, 300));
    if (!ok)
        return make_error(ErrorCode::InvalidInput,
                          "glTF: " + (err.empty() ? std::string("parse failed") : err));

    std::vector<RawObject> objects;
    std::size_t skipped_modes = 0;
    auto add_mesh = [&](int mesh_index, const Eigen::Matrix4d& xf,
                        const std::string& node_name) -> Result<void> {
        const auto& mesh = model.meshes[static_cast<std::size_t>(mesh_index)];
        const std::string base = !node_name.empty()   ? node_name
                                 : !mesh.name.empty() ? mesh.name
                                                      : "mesh" + std::to_string(mesh_index);
        for (std::size_t p = 0; p < mesh.primitives.size(); ++p) {
            const auto& prim = mesh.primitives[p];
            if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) {
                ++skipped_modes;
                continue;
            }
            auto obj = primitive_object(model, prim, xf, p ? base + "#" + std::to_string(p) : base);
            if (!obj) return obj.error();
            if (options.weld_stl) weld_positions(obj->soup, options.weld_tolerance_mm);
            objects.push_back(std::move(obj).value());
        }
        return {};
    };
    // Depth-first over the scene graph; the depth limit guards against cycles in hostile files.
    std::function<Result<void>(int, const Eigen::Matrix4d&, int)> visit =
        [&](int node_index, const Eigen::Matrix4d& parent, int depth) -> Result<void> {
        if (node_index < 0 || node_index >= static_cast<int>(model.nodes.size()))
            return make_error(ErrorCode::InvalidInput,
                              "glTF: node " + std::to_string(node_index) + " does not exist");
        if (depth > 64)
            return make_error(ErrorCode::InvalidInput,
                              "glTF: node hierarchy deeper than 64 (a cycle?)");
        const auto& node = model.nodes[static_cast<std::size_t>(node_index)];
        const Eigen::Matrix4d xf = parent * node_matrix(node);
        if (node.mesh >= 0) {
            if (node.mesh >= static_cast<int>(model.meshes.size()))
                return make_error(ErrorCode::InvalidInput,
                                  "glTF: node refers to missing mesh " + std::to_string(node.mesh));
            auto r = add_mesh(node.mesh, xf, node.name);
            if (!r) return r;
        }
        for (int child : node.children) {
            auto r = visit(child, xf, depth + 1);
            if (!r) return r;
        }
        return {};
    };
    if (!model.scenes.empty()) {
        const int s =
            model.defaultScene >= 0 && model.defaultScene < static_cast<int>(model.scenes.size())
                ? model.defaultScene
                : 0;
        for (int n : model.scenes[static_cast<std::size_t>(s)].nodes) {
            auto r = visit(n, Eigen::Matrix4d::Identity(), 0);
            if (!r) return r.error();
        }
    } else {
        for (int m = 0; m < static_cast<int>(model.meshes.size()); ++m) {
            auto r = add_mesh(m, Eigen::Matrix4d::Identity(), {});
            if (!r) return r.error();
        }
    }
    if (skipped_modes)
        report.warn("glTF: " + std::to_string(skipped_modes) +
                    " primitives that are not triangles skipped");
    return objects;
}

Result<std::string> gltf_bytes(const std::vector<RawObject>& objects, bool glb) {
    tinygltf::Model model;
    model.asset.version = "2.0";
    model.asset.generator = "crownprep";
    tinygltf::Buffer buffer;
    tinygltf::Scene scene;
    for (const auto& obj : objects) {
        if (obj.soup.positions.size() > 0xffffffffu)
            return make_error(ErrorCode::InvalidInput, obj.name + ": too many vertices for glTF");
        // Positions (float32 VEC3, with the min/max glTF requires), then indices (uint32).
        auto align4 = [&]() {
            while (buffer.data.size() % 4) buffer.data.push_back(0);
        };
        align4();
        const std::size_t pos_offset = buffer.data.size();
        std::vector<double> lo(3, std::numeric_limits<double>::infinity()),
            hi(3, -std::numeric_limits<double>::infinity());
        for (const auto& p : obj.soup.positions)
            for (int k = 0; k < 3; ++k) {
                const float f = static_cast<float>(p[k]);
                const auto* b = reinterpret_cast<const unsigned char*>(&f);
                buffer.data.insert(buffer.data.end(), b, b + 4);
                lo[static_cast<std::size_t>(k)] =
                    std::min(lo[static_cast<std::size_t>(k)], double(f));
                hi[static_cast<std::size_t>(k)] =
                    std::max(hi[static_cast<std::size_t>(k)], double(f));
            }
        const std::size_t idx_offset = buffer.data.size();
        for (const auto& t : obj.soup.triangles) {
            const auto* b = reinterpret_cast<const unsigned char*>(t.data());
            buffer.data.insert(buffer.data.end(), b, b + 12);
        }
        tinygltf::BufferView pos_view;
        pos_view.buffer = 0;
        pos_view.byteOffset = pos_offset;
        pos_view.byteLength = idx_offset - pos_offset;
        pos_view.target = TINYGLTF_TARGET_ARRAY_BUFFER;
        tinygltf::BufferView idx_view;
        idx_view.buffer = 0;
        idx_view.byteOffset = idx_offset;
        idx_view.byteLength = buffer.data.size() - idx_offset;
        idx_view.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
        const int pos_view_index = static_cast<int>(model.bufferViews.size());
        model.bufferViews.push_back(pos_view);
        model.bufferViews.push_back(idx_view);

        tinygltf::Accessor pos_acc;
        pos_acc.bufferView = pos_view_index;
        pos_acc.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
        pos_acc.count = obj.soup.positions.size();
        pos_acc.type = TINYGLTF_TYPE_VEC3;
        if (!obj.soup.positions.empty()) {
            pos_acc.minValues = lo;
            pos_acc.maxValues = hi;
        }
        tinygltf::Accessor idx_acc;
        idx_acc.bufferView = pos_view_index + 1;
        idx_acc.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
        idx_acc.count = 3 * obj.soup.triangles.size();
        idx_acc.type = TINYGLTF_TYPE_SCALAR;
        const int pos_acc_index = static_cast<int>(model.accessors.size());
        model.accessors.push_back(pos_acc);
        model.accessors.push_back(idx_acc);

        tinygltf::Material material;
        material.name = obj.name;
        material.pbrMetallicRoughness.baseColorFactor = {obj.rgba[0], obj.rgba[1], obj.rgba[2],
                                                         obj.rgba[3]};
        material.pbrMetallicRoughness.metallicFactor = 0.0;
        material.doubleSided = false;
        if (obj.rgba[3] < 1.f) material.alphaMode = "BLEND";
        const int material_index = static_cast<int>(model.materials.size());
        model.materials.push_back(material);

        tinygltf::Primitive prim;
        prim.attributes["POSITION"] = pos_acc_index;
        prim.indices = pos_acc_index + 1;
        prim.material = material_index;
        prim.mode = TINYGLTF_MODE_TRIANGLES;
        tinygltf::Mesh mesh;
        mesh.name = obj.name;
        mesh.primitives.push_back(prim);
        const int mesh_index = static_cast<int>(model.meshes.size());
        model.meshes.push_back(mesh);

        tinygltf::Node node;
        node.name = obj.name;
        node.mesh = mesh_index;
        scene.nodes.push_back(static_cast<int>(model.nodes.size()));
        model.nodes.push_back(node);
    }
    model.buffers.push_back(std::move(buffer));
    model.scenes.push_back(scene);
    model.defaultScene = 0;
    tinygltf::TinyGLTF writer;
    std::ostringstream out;
    try {
        if (!writer.WriteGltfSceneToStream(&model, out, /*prettyPrint=*/!glb, /*writeBinary=*/glb))
            return make_error(ErrorCode::Io, "tinygltf could not serialise the scene");
    } catch (const std::exception& e) {
        return make_error(ErrorCode::Internal,
                          std::string("glTF serialisation failed: ") + e.what());
    }
    return out.str();
}

}  // namespace crownprep::geo::io_detail
