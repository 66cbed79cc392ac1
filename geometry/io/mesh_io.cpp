// read_mesh / read_scene / write_mesh / write_scene: format dispatch, the file-size guard, one
// read of the whole file, and the error prefix naming the file. The per-format work lives in
// stl_io.cpp, ply_io.cpp, obj_io.cpp, off_io.cpp and gltf_io.cpp; the repairs in soup_repair.cpp.

#include "geometry/io/mesh_io.h"

#include <fstream>
#include <system_error>

#include "geometry/io/atomic_file.h"
#include "geometry/io/mesh_io_detail.h"

namespace crownprep::geo {
namespace fs = std::filesystem;
using namespace io_detail;

namespace {

Error prefixed(const fs::path& path, const Error& e) {
    return Error{e.code, path.string() + ": " + e.message};
}

/// Reads the whole file after checking its size against the limit.
Result<std::string> read_bytes(const fs::path& path, std::uintmax_t max_bytes) {
    std::error_code ec;
    if (fs::is_directory(path, ec))
        return make_error(ErrorCode::Io, path.string() + ": is a folder, not a mesh file");
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec) {
        const bool missing = !fs::exists(path, ec);
        return make_error(ErrorCode::Io, path.string() + (missing ? ": no such file"
                                                                  : ": cannot read the file size"));
    }
    if (size > max_bytes)
        return make_error(ErrorCode::Io, path.string() + ": file is " + std::to_string(size) +
                                             " bytes, over the limit of " +
                                             std::to_string(max_bytes) +
                                             " (MeshReadOptions::max_file_bytes)");
    std::ifstream in(path, std::ios::binary);
    if (!in) return make_error(ErrorCode::Io, path.string() + ": cannot open (permissions?)");
    std::string bytes(static_cast<std::size_t>(size), '\0');
    in.read(bytes.data(), static_cast<std::streamsize>(size));
    if (static_cast<std::uintmax_t>(in.gcount()) != size)
        return make_error(ErrorCode::Io, path.string() + ": read failed after " +
                                             std::to_string(in.gcount()) + " bytes");
    return bytes;
}

bool is_binary_stl_size(std::string_view head, std::uintmax_t size) {
    if (size < 84 || head.size() < 84) return false;
    const auto* u = reinterpret_cast<const unsigned char*>(head.data() + 80);
    const std::uint64_t n = std::uint64_t(u[0]) | (std::uint64_t(u[1]) << 8) |
                            (std::uint64_t(u[2]) << 16) | (std::uint64_t(u[3]) << 24);
    return 84 + 50 * n == size;
}

/// Guesses the format from the first bytes and the size.
Result<MeshFormat> sniff(const fs::path& path) {
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(path, ec);
    std::ifstream in(path, std::ios::binary);
    if (ec || !in)
        return make_error(
            ErrorCode::Io,
            path.string() + ": has no extension and cannot be read to guess its format");
    std::string head(512, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(in.gcount()));
    std::size_t i = 0;
    while (i < head.size() && is_space(head[i])) ++i;
    const std::string_view text = std::string_view(head).substr(i);
    if (head.compare(0, 4, "glTF") == 0) return MeshFormat::Glb;
    if (is_binary_stl_size(head, size)) return MeshFormat::Stl;
    if (head.compare(0, 3, "ply") == 0) return MeshFormat::Ply;
    if (lower(text.substr(0, 5)) == "solid") return MeshFormat::Stl;
    if (text.substr(0, 3) == "OFF" || text.substr(0, 4) == "COFF" || text.substr(0, 4) == "NOFF")
        return MeshFormat::Off;
    if (!text.empty() && text[0] == '{') return MeshFormat::Gltf;
    if (text.substr(0, 2) == "v " || text.substr(0, 1) == "#" ||
        head.find("\nv ") != std::string::npos)
        return MeshFormat::Obj;
    if (size >= 84) return MeshFormat::Stl;  // binary STL with a wrong count: the reader says so
    return make_error(
        ErrorCode::Unsupported,
        path.string() + ": has no extension and its content is not a recognised mesh format");
}

Result<std::vector<RawObject>> parse_objects(const fs::path& path, Report& report,
                                             const MeshReadOptions& options) {
    auto format = mesh_format_for(path);
    if (!format) return format.error();
    auto bytes = read_bytes(path, options.max_file_bytes);
    if (!bytes) return bytes.error();
    const std::string_view b = *bytes;
    Result<MeshArrays> soup = MeshArrays{};
    switch (*format) {
        case MeshFormat::Stl:
            soup = parse_stl(b, report, options);
            break;
        case MeshFormat::Ply:
            soup = parse_ply(b, report);
            break;
        case MeshFormat::Obj:
            soup = parse_obj(b, report);
            break;
        case MeshFormat::Off:
            soup = parse_off(b, report);
            break;
        case MeshFormat::Gltf:
        case MeshFormat::Glb: {
            auto objects = parse_gltf(path, b, *format == MeshFormat::Glb, report, options);
            if (!objects) return prefixed(path, objects.error());
            return objects;
        }
    }
    if (!soup) return prefixed(path, soup.error());
    std::vector<RawObject> one(1);
    one[0].name = path.stem().string();
    one[0].soup = std::move(soup).value();
    return one;
}

/// Concatenates the soups of several objects.
MeshArrays merged(std::vector<RawObject>& objects) {
    if (objects.size() == 1) return std::move(objects[0].soup);
    MeshArrays all;
    for (const auto& o : objects) append(all, o.soup);
    return all;
}

Result<MeshFormat> format_from_extension(const fs::path& path) {
    const std::string ext = lower(path.extension().string());
    if (ext == ".stl") return MeshFormat::Stl;
    if (ext == ".ply") return MeshFormat::Ply;
    if (ext == ".obj") return MeshFormat::Obj;
    if (ext == ".off") return MeshFormat::Off;
    if (ext == ".gltf") return MeshFormat::Gltf;
    if (ext == ".glb") return MeshFormat::Glb;
    return make_error(ErrorCode::Unsupported,
                      path.string() + ": unknown mesh extension '" + path.extension().string() +
                          "' (expected .stl, .ply, .obj, .off, .gltf or .glb)");
}

}  // namespace

const char* to_string(MeshFormat format) {
    switch (format) {
        case MeshFormat::Stl:
            return "stl";
        case MeshFormat::Ply:
            return "ply";
        case MeshFormat::Obj:
            return "obj";
        case MeshFormat::Off:
            return "off";
        case MeshFormat::Gltf:
            return "gltf";
        case MeshFormat::Glb:
            return "glb";
    }
    return "unknown";
}

Result<MeshFormat> mesh_format_for(const fs::path& path) {
    if (path.extension().empty()) return sniff(path);
    return format_from_extension(path);
}

Result<MeshArrays> read_mesh_arrays(const fs::path& path, Report* report,
                                    const MeshReadOptions& options) {
    Report local;
    auto objects = parse_objects(path, local, options);
    if (report) report->merge(local);
    if (!objects) return objects.error();
    return merged(*objects);
}

Result<TriMesh> read_mesh(const fs::path& path, Report* report, const MeshReadOptions& options) {
    Report local;
    auto objects = parse_objects(path, local, options);
    if (!objects) {
        if (report) report->merge(local);
        return objects.error();
    }
    if (objects->size() > 1)
        local.warn(std::to_string(objects->size()) + " glTF objects merged into one mesh");
    auto mesh = finish_mesh(merged(*objects), local, options);
    if (report) report->merge(local);
    if (!mesh) return prefixed(path, mesh.error());
    return mesh;
}

Result<std::vector<SceneObject>> read_scene(const fs::path& path, Report* report,
                                            const MeshReadOptions& options) {
    Report local;
    auto objects = parse_objects(path, local, options);
    if (!objects) {
        if (report) report->merge(local);
        return objects.error();
    }
    std::vector<SceneObject> scene;
    Error last{ErrorCode::InvalidInput, "no triangles (the file holds no mesh objects)"};
    for (auto& o : *objects) {
        Report object_report;
        auto mesh = finish_mesh(o.soup, object_report, options);
        const std::string tag = objects->size() > 1 ? o.name + ": " : std::string{};
        for (const auto& w : object_report.warnings) local.warn(tag + w);
        if (!mesh) {
            // One bad object does not lose the others; the reason goes to the report.
            last = mesh.error();
            if (objects->size() > 1) local.warn(tag + "skipped: " + mesh.error().message);
            continue;
        }
        scene.push_back(SceneObject{o.name, std::move(mesh).value(), o.rgba});
    }
    if (report) report->merge(local);
    if (scene.empty()) return prefixed(path, last);
    return scene;
}

Result<void> write_mesh(const fs::path& path, const TriMesh& mesh,
                        const MeshWriteOptions& options) {
    auto format = format_from_extension(path);
    if (!format) return format.error();
    MeshArrays soup = to_arrays(mesh);
    if (soup.triangles.empty())
        return make_error(ErrorCode::InvalidInput,
                          path.string() + ": refusing to write a mesh with no faces");
    std::string bytes;
    switch (*format) {
        case MeshFormat::Stl:
            bytes = stl_bytes(soup, options.binary);
            break;
        case MeshFormat::Ply:
            bytes = ply_bytes(soup, options.binary, options.double_precision);
            break;
        case MeshFormat::Obj:
            bytes = obj_bytes(soup);
            break;
        case MeshFormat::Off:
            bytes = off_bytes(soup);
            break;
        case MeshFormat::Gltf:
        case MeshFormat::Glb: {
            std::vector<RawObject> one(1);
            one[0].name = path.stem().string();
            one[0].soup = std::move(soup);
            auto b = gltf_bytes(one, *format == MeshFormat::Glb);
            if (!b) return prefixed(path, b.error());
            bytes = std::move(b).value();
            break;
        }
    }
    return write_text_atomically(path, bytes);
}

Result<void> write_scene(const fs::path& path, const std::vector<SceneObject>& objects) {
    auto format = format_from_extension(path);
    if (!format) return format.error();
    if (*format != MeshFormat::Gltf && *format != MeshFormat::Glb)
        return make_error(ErrorCode::Unsupported,
                          path.string() + ": scenes are written as .gltf or .glb only");
    if (objects.empty())
        return make_error(ErrorCode::InvalidInput, path.string() + ": no objects to write");
    std::vector<RawObject> raw;
    raw.reserve(objects.size());
    for (const auto& o : objects) raw.push_back(RawObject{o.name, to_arrays(o.mesh), o.rgba});
    auto bytes = gltf_bytes(raw, *format == MeshFormat::Glb);
    if (!bytes) return prefixed(path, bytes.error());
    return write_text_atomically(path, *bytes);
}

}  // namespace crownprep::geo
