// STL, binary and ASCII: detection, parsing (whole file in memory, corners welded by hashing) and
// writing. Stored facet normals are ignored: they are often zero or stale, and the TriMesh
// recomputes them from the vertices.

#include <cmath>
#include <cstring>
#include <string>

#include <Eigen/Geometry>

#include "geometry/io/mesh_io_detail.h"

namespace crownprep::geo::io_detail {
namespace {

constexpr std::size_t kHeaderBytes = 84;
constexpr std::size_t kFacetBytes = 50;

std::uint32_t read_u32_le(const char* p) {
    const auto* u = reinterpret_cast<const unsigned char*>(p);
    return std::uint32_t(u[0]) | (std::uint32_t(u[1]) << 8) | (std::uint32_t(u[2]) << 16) |
           (std::uint32_t(u[3]) << 24);
}

float read_f32_le(const char* p) {
    const std::uint32_t bits = read_u32_le(p);
    float f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
}

/// True when the bytes after leading whitespace start with "solid" (any case).
bool starts_with_solid(std::string_view bytes) {
    std::size_t i = 0;
    while (i < bytes.size() && is_space(bytes[i])) ++i;
    return lower(bytes.substr(i, 5)) == "solid";
}

/// ASCII when it starts with "solid" and the size is not exactly that of a binary STL whose
/// header count matches (CAD tools write binary files whose header begins with "solid").
bool looks_ascii(std::string_view bytes) {
    if (!starts_with_solid(bytes)) return false;
    if (bytes.size() >= kHeaderBytes) {
        const std::uint64_t n = read_u32_le(bytes.data() + 80);
        if (kHeaderBytes + kFacetBytes * n == bytes.size()) return false;
    }
    // A binary file with a "solid" header and a wrong count is rare; an ASCII file has keywords.
    const std::string_view head = bytes.substr(0, 4096);
    return head.find("facet") != std::string_view::npos ||
           head.find("FACET") != std::string_view::npos ||
           head.find("endsolid") != std::string_view::npos ||
           head.find("ENDSOLID") != std::string_view::npos || bytes.size() < kHeaderBytes;
}

Result<MeshArrays> parse_binary(std::string_view bytes, Report& report,
                                const MeshReadOptions& options) {
    if (bytes.size() < kHeaderBytes)
        return make_error(ErrorCode::InvalidInput,
                          "too short for a binary STL (" + std::to_string(bytes.size()) +
                              " bytes, the header alone is 84) and not an ASCII STL either");
    std::uint64_t n = read_u32_le(bytes.data() + 80);
    const std::uint64_t held = (bytes.size() - kHeaderBytes) / kFacetBytes;
    const std::uint64_t extra = bytes.size() - kHeaderBytes - held * kFacetBytes;
    if (n > held)
        return make_error(ErrorCode::InvalidInput, "header says " + std::to_string(n) +
                                                       " triangles, file holds " +
                                                       std::to_string(held) + " (truncated?)");
    if (n == 0 && held > 0 && extra == 0) {
        report.warn("binary STL header says 0 triangles but the file holds " +
                    std::to_string(held) + "; reading them all");
        n = held;
    } else if (n < held || extra) {
        const std::uint64_t trailing = bytes.size() - kHeaderBytes - n * kFacetBytes;
        report.warn("binary STL: " + std::to_string(trailing) + " trailing bytes after the " +
                    std::to_string(n) + " triangles the header announces were ignored");
    }
    std::vector<std::array<float, 3>> corners(n * 3);
    std::size_t zero_normals = 0;
    const char* p = bytes.data() + kHeaderBytes;
    for (std::uint64_t f = 0; f < n; ++f, p += kFacetBytes) {
        const float nx = read_f32_le(p), ny = read_f32_le(p + 4), nz = read_f32_le(p + 8);
        if (nx == 0.f && ny == 0.f && nz == 0.f) ++zero_normals;
        for (int k = 0; k < 3; ++k) {
            auto& c = corners[f * 3 + k];
            const char* q = p + 12 + 12 * k;
            c = {read_f32_le(q), read_f32_le(q + 4), read_f32_le(q + 8)};
            if (!std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2]))
                return make_error(ErrorCode::InvalidInput,
                                  "facet " + std::to_string(f) + " vertex " + std::to_string(k) +
                                      " has a non-finite coordinate (NaN or Inf)");
        }
    }
    if (zero_normals)
        report.warn(std::to_string(zero_normals) +
                    " facets store a zero normal; normals are recomputed from the vertices");
    if (!options.weld_stl) {
        MeshArrays soup;
        soup.positions.reserve(corners.size());
        for (const auto& c : corners) soup.positions.emplace_back(c[0], c[1], c[2]);
        soup.triangles.resize(n);
        for (std::uint32_t f = 0; f < n; ++f) soup.triangles[f] = {3 * f, 3 * f + 1, 3 * f + 2};
        return soup;
    }
    return weld_corners(corners, options.weld_tolerance_mm);
}

Result<MeshArrays> parse_ascii(std::string_view bytes, Report& report,
                               const MeshReadOptions& options) {
    TokenScanner scan(bytes);
    std::vector<std::array<float, 3>> corners;
    std::vector<std::array<float, 3>> facet;  // corners of the facet being read
    std::size_t facets = 0, solids = 0, polygons = 0, short_facets = 0;
    bool in_facet = false;
    auto close_facet = [&]() {
        if (facet.size() < 3) {
            ++short_facets;
        } else {
            if (facet.size() > 3) ++polygons;
            for (std::size_t k = 1; k + 1 < facet.size(); ++k) {
                corners.push_back(facet[0]);
                corners.push_back(facet[k]);
                corners.push_back(facet[k + 1]);
            }
        }
        facet.clear();
        ++facets;
        in_facet = false;
    };
    for (std::string_view tok = scan.next(); !tok.empty(); tok = scan.next()) {
        const std::string key = lower(tok);
        if (key == "vertex") {
            std::array<double, 3> v{};
            for (int k = 0; k < 3; ++k) {
                const std::string_view t = scan.next();
                if (!parse_double(t, v[k]))
                    return make_error(ErrorCode::InvalidInput,
                                      "line " + std::to_string(scan.line()) +
                                          ": expected a number after 'vertex', got '" +
                                          std::string(t.substr(0, 32)) + "'");
            }
            if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2]))
                return make_error(ErrorCode::InvalidInput,
                                  "facet " + std::to_string(facets) + " (line " +
                                      std::to_string(scan.line()) +
                                      ") has a non-finite vertex coordinate (NaN or Inf)");
            facet.push_back(
                {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])});
            in_facet = true;
        } else if (key == "facet") {
            if (in_facet) close_facet();
            in_facet = true;
        } else if (key == "endfacet") {
            close_facet();
        } else if (key == "solid") {
            if (in_facet) close_facet();
            ++solids;
        }
        // "normal", "outer", "loop", "endloop", "endsolid", names and normal values are skipped.
    }
    if (in_facet) close_facet();
    if (solids > 1)
        report.warn("ASCII STL has " + std::to_string(solids) + " solids; merged into one mesh");
    if (polygons)
        report.warn(std::to_string(polygons) +
                    " facets with more than 3 vertices fan-triangulated");
    if (short_facets)
        report.warn(std::to_string(short_facets) + " facets with fewer than 3 vertices skipped");
    if (!options.weld_stl) {
        MeshArrays soup;
        for (const auto& c : corners) soup.positions.emplace_back(c[0], c[1], c[2]);
        for (std::uint32_t f = 0; 3 * f < corners.size(); ++f)
            soup.triangles.push_back({3 * f, 3 * f + 1, 3 * f + 2});
        return soup;
    }
    return weld_corners(corners, options.weld_tolerance_mm);
}

void put_f32(std::string& out, float f) {
    std::uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    const char b[4] = {static_cast<char>(bits & 0xff), static_cast<char>((bits >> 8) & 0xff),
                       static_cast<char>((bits >> 16) & 0xff), static_cast<char>(bits >> 24)};
    out.append(b, 4);
}

/// x rounded to float precision. Through a volatile: GCC 12 at -O3 vectorises the pair of
/// conversions in `v.cast<float>().cast<double>()` into a no-op for two of three lanes.
double as_stored(double x) {
    volatile float f = static_cast<float>(x);
    return f;
}

// The normal of the triangle as stored (float corners), so a mesh read back from the file and
// written again gives the same bytes.
Eigen::Vector3d facet_normal(const MeshArrays& soup, const std::array<std::uint32_t, 3>& t) {
    auto stored = [&](int c) {
        const Eigen::Vector3d& p = soup.positions[t[c]];
        return Eigen::Vector3d(as_stored(p.x()), as_stored(p.y()), as_stored(p.z()));
    };
    const Eigen::Vector3d n = (stored(1) - stored(0)).cross(stored(2) - stored(0));
    const double len = n.norm();
    return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

}  // namespace

Result<MeshArrays> parse_stl(std::string_view bytes, Report& report,
                             const MeshReadOptions& options) {
    return looks_ascii(bytes) ? parse_ascii(bytes, report, options)
                              : parse_binary(bytes, report, options);
}

std::string stl_bytes(const MeshArrays& soup, bool binary) {
    std::string out;
    if (binary) {
        out.reserve(kHeaderBytes + kFacetBytes * soup.triangles.size());
        std::string header = "binary STL written by crownprep, units mm";
        header.resize(80, ' ');
        out += header;
        const auto n = static_cast<std::uint32_t>(soup.triangles.size());
        const char count[4] = {static_cast<char>(n & 0xff), static_cast<char>((n >> 8) & 0xff),
                               static_cast<char>((n >> 16) & 0xff), static_cast<char>(n >> 24)};
        out.append(count, 4);
        for (const auto& t : soup.triangles) {
            const Eigen::Vector3d nrm = facet_normal(soup, t);
            for (int k = 0; k < 3; ++k) put_f32(out, static_cast<float>(nrm[k]));
            for (int c = 0; c < 3; ++c)
                for (int k = 0; k < 3; ++k)
                    put_f32(out, static_cast<float>(soup.positions[t[c]][k]));
            out.append(2, '\0');
        }
        return out;
    }
    out = "solid crownprep\n";
    for (const auto& t : soup.triangles) {
        const Eigen::Vector3d nrm = facet_normal(soup, t);
        out += "  facet normal ";
        for (int k = 0; k < 3; ++k) {
            append_number(out, static_cast<float>(nrm[k]));
            out += k < 2 ? " " : "\n    outer loop\n";
        }
        for (int c = 0; c < 3; ++c) {
            out += "      vertex ";
            for (int k = 0; k < 3; ++k) {
                // Float precision, like binary STL; to_chars(float) gives the shortest round trip.
                char buf[32];
                auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf,
                                               static_cast<float>(soup.positions[t[c]][k]));
                out.append(buf, ec == std::errc() ? ptr : buf);
                out += k < 2 ? ' ' : '\n';
            }
        }
        out += "    endloop\n  endfacet\n";
    }
    out += "endsolid crownprep\n";
    return out;
}

}  // namespace crownprep::geo::io_detail
