#pragma once
// Internal to geometry/io: the per-format parsers and writers behind mesh_io.h, and the small
// text scanner they share. Parsers take the whole file in memory and return errors whose message
// is the bare reason; read_mesh prefixes the file name.

#include <array>
#include <charconv>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/report.h"
#include "geometry/core/result.h"
#include "geometry/io/mesh_io.h"

namespace crownprep::geo::io_detail {

/// A named soup with a colour, as a glTF primitive yields it.
struct RawObject {
    std::string name;
    MeshArrays soup;
    std::array<float, 4> rgba{0.85f, 0.85f, 0.85f, 1.f};
};

// ---- parsers (bytes = the whole file) ----
[[nodiscard]] Result<MeshArrays> parse_stl(std::string_view bytes, Report& report,
                                           const MeshReadOptions& options);
[[nodiscard]] Result<MeshArrays> parse_ply(std::string_view bytes, Report& report);
[[nodiscard]] Result<MeshArrays> parse_obj(std::string_view bytes, Report& report);
[[nodiscard]] Result<MeshArrays> parse_off(std::string_view bytes, Report& report);
/// `path` is used to resolve external buffers of a .gltf.
[[nodiscard]] Result<std::vector<RawObject>> parse_gltf(const std::filesystem::path& path,
                                                        std::string_view bytes, bool binary,
                                                        Report& report,
                                                        const MeshReadOptions& options);

/// Merges corners with equal coordinates (exact float bits, -0 == +0), or, when
/// `tolerance_mm` > 0, into the first earlier vertex within that distance. 3 corners per triangle.
MeshArrays weld_corners(const std::vector<std::array<float, 3>>& corners, double tolerance_mm);

/// Merges exactly equal positions of an indexed soup (glTF splits vertices at normal/UV seams).
void weld_positions(MeshArrays& soup, double tolerance_mm);

/// The repairs of read_mesh, then build_trimesh: degenerate and duplicated faces dropped,
/// orientation made consistent, closed components flipped to positive volume.
/// Errors: InvalidInput (no triangles, non-finite coordinate, index out of range).
[[nodiscard]] Result<TriMesh> finish_mesh(const MeshArrays& soup, Report& report,
                                          const MeshReadOptions& options);

// ---- writers (return the file contents) ----
/// Fan-triangulates the polygons of an indexed format (OBJ, OFF, PLY) into a soup, counting
/// what it had to change so the reader can report it once at the end.
struct PolygonSink {
    MeshArrays& soup;
    std::size_t polygons = 0;     ///< faces with more than 3 corners (fan-triangulated)
    std::size_t short_faces = 0;  ///< faces with fewer than 3 corners (skipped)

    void add(const std::vector<std::uint32_t>& poly);
    /// Adds the warnings for what was counted to `report`.
    void report_to(Report& report) const;
};

/// Appends the text body shared by OBJ, OFF and ASCII PLY: one "<vertex_prefix>x y z" line per
/// vertex (shortest round-trip decimals), then one "<face_prefix>a b c" line per triangle with
/// indices offset by `index_base` (OBJ counts from 1).
void append_text_body(std::string& out, const MeshArrays& soup, std::string_view vertex_prefix,
                      std::string_view face_prefix, std::uint32_t index_base);

std::string stl_bytes(const MeshArrays& soup, bool binary);
std::string ply_bytes(const MeshArrays& soup, bool binary, bool double_precision = false);
std::string obj_bytes(const MeshArrays& soup);
std::string off_bytes(const MeshArrays& soup);
[[nodiscard]] Result<std::string> gltf_bytes(const std::vector<RawObject>& objects, bool glb);

// ---- text scanning ----

inline bool is_space(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

/// Whitespace-separated tokens over a buffer; tracks line numbers for messages.
class TokenScanner {
  public:
    explicit TokenScanner(std::string_view text) : text_(text) {}

    /// Next token, or an empty view at the end.
    std::string_view next() {
        while (pos_ < text_.size() && is_space(text_[pos_])) {
            if (text_[pos_] == '\n') ++line_;
            ++pos_;
        }
        const std::size_t start = pos_;
        while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
        return text_.substr(start, pos_ - start);
    }
    bool at_end() {
        while (pos_ < text_.size() && is_space(text_[pos_])) {
            if (text_[pos_] == '\n') ++line_;
            ++pos_;
        }
        return pos_ >= text_.size();
    }
    std::size_t line() const { return line_; }
    std::size_t position() const { return pos_; }
    std::size_t remaining() const { return text_.size() - pos_; }

  private:
    std::string_view text_;
    std::size_t pos_ = 0;
    std::size_t line_ = 1;
};

/// Parses a whole token as a double (accepts "nan", "inf"); false when it is not a number.
inline bool parse_double(std::string_view token, double& out) {
    if (token.empty()) return false;
    const char* first = token.data();
    if (*first == '+') ++first;
    auto [ptr, ec] = std::from_chars(first, token.data() + token.size(), out);
    return ec == std::errc() && ptr == token.data() + token.size();
}

/// Parses a whole token as a signed integer; false when it is not one.
inline bool parse_int(std::string_view token, long long& out) {
    if (token.empty()) return false;
    const char* first = token.data();
    if (*first == '+') ++first;
    auto [ptr, ec] = std::from_chars(first, token.data() + token.size(), out);
    return ec == std::errc() && ptr == token.data() + token.size();
}

/// Lower-case copy, ASCII only.
inline std::string lower(std::string_view s) {
    std::string out(s);
    for (char& c : out)
        if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    return out;
}

/// Appends the shortest decimal that reads back as exactly `v`.
inline void append_number(std::string& out, double v) {
    char buf[32];
    auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);
    out.append(buf, ec == std::errc() ? ptr : buf);
}

}  // namespace crownprep::geo::io_detail
