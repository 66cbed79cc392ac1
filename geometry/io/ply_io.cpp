// PLY (ascii, binary little and big endian): a small reader that checks every header count
// against the bytes the file can hold before reserving anything, and a writer.

#include <bit>
#include <cmath>
#include <cstring>
#include <optional>
#include <string>

#include "geometry/io/mesh_io_detail.h"

namespace crownprep::geo::io_detail {
namespace {

enum class Encoding { Ascii, BinaryLe, BinaryBe };

struct Property {
    std::string name;
    int type_bytes = 0;     ///< scalar (or list item) size
    bool is_float = false;  ///< float/double vs integer
    bool is_signed = false;
    bool is_list = false;
    int count_bytes = 0;  ///< list count size
    bool count_signed = false;
};

struct Element {
    std::string name;
    std::uint64_t count = 0;
    std::vector<Property> properties;
};

/// Scalar type name → (bytes, float, signed); nullopt when unknown.
std::optional<std::array<int, 3>> scalar_type(std::string_view t) {
    if (t == "char" || t == "int8") return std::array<int, 3>{1, 0, 1};
    if (t == "uchar" || t == "uint8") return std::array<int, 3>{1, 0, 0};
    if (t == "short" || t == "int16") return std::array<int, 3>{2, 0, 1};
    if (t == "ushort" || t == "uint16") return std::array<int, 3>{2, 0, 0};
    if (t == "int" || t == "int32") return std::array<int, 3>{4, 0, 1};
    if (t == "uint" || t == "uint32") return std::array<int, 3>{4, 0, 0};
    if (t == "float" || t == "float32") return std::array<int, 3>{4, 1, 1};
    if (t == "double" || t == "float64") return std::array<int, 3>{8, 1, 1};
    return std::nullopt;
}

/// Reads one binary scalar as double; the caller has checked the bytes are there.
double read_scalar(const char* p, int bytes, bool is_float, bool is_signed, bool big_endian) {
    unsigned char b[8];
    std::memcpy(b, p, static_cast<std::size_t>(bytes));
    if (big_endian != (std::endian::native == std::endian::big))
        for (int i = 0; i < bytes / 2; ++i) std::swap(b[i], b[bytes - 1 - i]);
    if (is_float) {
        if (bytes == 4) {
            float f;
            std::memcpy(&f, b, 4);
            return f;
        }
        double d;
        std::memcpy(&d, b, 8);
        return d;
    }
    switch (bytes) {
        case 1:
            return is_signed ? double(std::int8_t(b[0])) : double(b[0]);
        case 2: {
            std::uint16_t u;
            std::memcpy(&u, b, 2);
            return is_signed ? double(std::int16_t(u)) : double(u);
        }
        case 4: {
            std::uint32_t u;
            std::memcpy(&u, b, 4);
            return is_signed ? double(std::int32_t(u)) : double(u);
        }
        default:
            return 0;
    }
}

/// Pulls the values of one element instance, from ascii tokens or binary bytes.
class ValueSource {
  public:
    ValueSource(std::string_view body, Encoding enc) : body_(body), enc_(enc), scan_(body) {}

    /// Next scalar of the given type; error text on failure.
    bool next(int bytes, bool is_float, bool is_signed, double& out, std::string& err) {
        if (enc_ == Encoding::Ascii) {
            const std::string_view t = scan_.next();
            if (t.empty()) {
                err = "the file ends early";
                return false;
            }
            if (!parse_double(t, out)) {
                // Built by append: GCC 12 warns falsely (-Wrestrict) on "'" + std::string.
                err.assign(1, '\'');
                err.append(t.substr(0, 32));
                err.append("' is not a number");
                return false;
            }
            return true;
        }
        if (pos_ + static_cast<std::size_t>(bytes) > body_.size()) {
            err = "the file ends early";
            return false;
        }
        out = read_scalar(body_.data() + pos_, bytes, is_float, is_signed,
                          enc_ == Encoding::BinaryBe);
        pos_ += static_cast<std::size_t>(bytes);
        return true;
    }
    /// Fewest bytes one value can take: its size, or a digit and a separator in ascii.
    int min_value_bytes(int type_bytes) const { return enc_ == Encoding::Ascii ? 2 : type_bytes; }
    std::size_t remaining() const {
        return enc_ == Encoding::Ascii ? scan_.remaining() : body_.size() - pos_;
    }

  private:
    std::string_view body_;
    Encoding enc_;
    TokenScanner scan_;
    std::size_t pos_ = 0;
};

/// A value for a message: integers without a fraction.
std::string number_text(double v) {
    if (v == std::floor(v) && std::fabs(v) < 1e18) return std::to_string(static_cast<long long>(v));
    std::string out;
    append_number(out, v);
    return out;
}

}  // namespace

Result<MeshArrays> parse_ply(std::string_view bytes, Report& report) {
    // ---- header ----
    const std::size_t end = bytes.find("end_header");
    if (bytes.substr(0, 3) != "ply" || end == std::string_view::npos)
        return make_error(ErrorCode::InvalidInput,
                          "not a PLY file (no 'ply' magic or no 'end_header')");
    std::size_t body_start = end + 10;
    // Exactly one line ending: the binary body may itself start with a '\n' byte.
    if (body_start < bytes.size() && bytes[body_start] == '\r') ++body_start;
    if (body_start < bytes.size() && bytes[body_start] == '\n') ++body_start;
    std::optional<Encoding> encoding;
    std::vector<Element> elements;
    // Line by line: comments run to the end of their line.
    {
        std::string_view h = bytes.substr(0, end);
        std::size_t pos = 0;
        std::size_t line_no = 0;
        while (pos < h.size()) {
            std::size_t eol = h.find('\n', pos);
            if (eol == std::string_view::npos) eol = h.size();
            std::string_view line = h.substr(pos, eol - pos);
            pos = eol + 1;
            ++line_no;
            TokenScanner words(line);
            const std::string_view w = words.next();
            if (line_no == 1 || w.empty() || w == "comment" || w == "obj_info") continue;
            if (w == "format") {
                const std::string_view f = words.next();
                if (f == "ascii")
                    encoding = Encoding::Ascii;
                else if (f == "binary_little_endian")
                    encoding = Encoding::BinaryLe;
                else if (f == "binary_big_endian")
                    encoding = Encoding::BinaryBe;
                else
                    return make_error(ErrorCode::Unsupported,
                                      "unknown PLY format '" + std::string(f) + "'");
            } else if (w == "element") {
                Element e;
                e.name = std::string(words.next());
                long long n = -1;
                if (e.name.empty() || !parse_int(words.next(), n) || n < 0)
                    return make_error(
                        ErrorCode::InvalidInput,
                        "header line " + std::to_string(line_no) + ": malformed 'element' line");
                e.count = static_cast<std::uint64_t>(n);
                for (const auto& other : elements)
                    if (other.name == e.name)
                        return make_error(ErrorCode::InvalidInput,
                                          "header declares element '" + e.name + "' twice");
                elements.push_back(std::move(e));
            } else if (w == "property") {
                if (elements.empty())
                    return make_error(ErrorCode::InvalidInput,
                                      "header line " + std::to_string(line_no) +
                                          ": 'property' before any 'element'");
                Property p;
                std::string_view t = words.next();
                if (t == "list") {
                    auto ct = scalar_type(words.next());
                    auto it = scalar_type(words.next());
                    if (!ct || !it || (*ct)[1])
                        return make_error(
                            ErrorCode::InvalidInput,
                            "header line " + std::to_string(line_no) + ": malformed list property");
                    p.is_list = true;
                    p.count_bytes = (*ct)[0];
                    p.count_signed = (*ct)[2];
                    p.type_bytes = (*it)[0];
                    p.is_float = (*it)[1];
                    p.is_signed = (*it)[2];
                } else {
                    auto st = scalar_type(t);
                    if (!st)
                        return make_error(ErrorCode::InvalidInput,
                                          "header line " + std::to_string(line_no) +
                                              ": unknown property type '" + std::string(t) + "'");
                    p.type_bytes = (*st)[0];
                    p.is_float = (*st)[1];
                    p.is_signed = (*st)[2];
                }
                p.name = std::string(words.next());
                elements.back().properties.push_back(std::move(p));
            } else {
                return make_error(ErrorCode::InvalidInput,
                                  "header line " + std::to_string(line_no) + ": unknown keyword '" +
                                      std::string(w) + "'");
            }
        }
    }
    if (!encoding) return make_error(ErrorCode::InvalidInput, "PLY header has no 'format' line");
    const std::string_view body =
        body_start <= bytes.size() ? bytes.substr(body_start) : std::string_view{};

    // ---- counts against the file size, before reserving ----
    for (const auto& e : elements) {
        std::uint64_t min_bytes = 0;  // per instance: binary sizes, or ≥ 2 chars per ascii value
        for (const auto& p : e.properties)
            min_bytes += *encoding == Encoding::Ascii
                             ? 2
                             : static_cast<std::uint64_t>(p.is_list ? p.count_bytes : p.type_bytes);
        if (min_bytes == 0) min_bytes = 1;
        if (e.count > (body.size() + 1) / min_bytes)
            return make_error(ErrorCode::InvalidInput,
                              "header says " + std::to_string(e.count) + " " + e.name +
                                  " elements, but the file holds at most " +
                                  std::to_string((body.size() + 1) / min_bytes) + " (truncated?)");
    }

    // ---- body ----
    MeshArrays soup;
    ValueSource src(body, *encoding);
    std::string err;
    
    PolygonSink polygon_sink{soup};
    bool have_vertices = false;
    for (const auto& e : elements) {
        const bool is_vertex = e.name == "vertex";
        const bool is_face = e.name == "face";
        int ix = -1, iy = -1, iz = -1, ilist = -1;
        for (int i = 0; i < static_cast<int>(e.properties.size()); ++i) {
            const auto& p = e.properties[static_cast<std::size_t>(i)];
            if (is_vertex && !p.is_list) {
                if (p.name == "x") ix = i;
                if (p.name == "y") iy = i;
                if (p.name == "z") iz = i;
            }
            if (is_face && p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index"))
                ilist = i;
        }
        if (is_vertex) {
            if (ix < 0 || iy < 0 || iz < 0)
                return make_error(ErrorCode::InvalidInput,
                                  "element 'vertex' lacks an x, y or z property");
            soup.positions.reserve(e.count);
            have_vertices = true;
        }
        if (is_face) {
            if (ilist < 0)
                return make_error(ErrorCode::InvalidInput,
                                  "element 'face' has no vertex_indices list");
            soup.triangles.reserve(e.count);
        }
        std::vector<std::uint32_t> poly;
        for (std::uint64_t k = 0; k < e.count; ++k) {
            Eigen::Vector3d pos = Eigen::Vector3d::Zero();
            for (int i = 0; i < static_cast<int>(e.properties.size()); ++i) {
                const auto& p = e.properties[static_cast<std::size_t>(i)];
                auto fail = [&]() {
                    return make_error(
                        ErrorCode::InvalidInput,
                        e.name + " " + std::to_string(k) + ", property '" + p.name + "': " + err);
                };
                if (!p.is_list) {
                    double v;
                    if (!src.next(p.type_bytes, p.is_float, p.is_signed, v, err)) return fail();
                    if (i == ix) pos.x() = v;
                    if (i == iy) pos.y() = v;
                    if (i == iz) pos.z() = v;
                    continue;
                }
                double cnt;
                if (!src.next(p.count_bytes, false, p.count_signed, cnt, err)) return fail();
                if (!(cnt >= 0) || cnt != std::floor(cnt) ||
                    cnt * src.min_value_bytes(p.type_bytes) > double(src.remaining()) + 1) {
                    err = "list length " + number_text(cnt) +
                          " is negative, fractional or longer than the rest of the file";
                    return fail();
                }
                poly.clear();
                for (long long j = 0; j < static_cast<long long>(cnt); ++j) {
                    double v;
                    if (!src.next(p.type_bytes, p.is_float, p.is_signed, v, err)) return fail();
                    if (i == ilist) {
                        if (!(v >= 0) || v != std::floor(v) || v > 4294967294.0) {
                            err = "vertex index " + number_text(v) +
                                  " is negative, fractional or too large";
                            return fail();
                        }
                        poly.push_back(static_cast<std::uint32_t>(v));
                    }
                }
                if (i == ilist) {
                    polygon_sink.add(poly);
                }
            }
            if (is_vertex) {
                if (!pos.allFinite())
                    return make_error(ErrorCode::InvalidInput,
                                      "vertex " + std::to_string(k) +
                                          " has a non-finite coordinate (NaN or Inf)");
                soup.positions.push_back(pos);
            }
        }
    }
    if (!have_vertices && !soup.triangles.empty())
        return make_error(ErrorCode::InvalidInput, "faces but no 'vertex' element");
    polygon_sink.report_to(report);
    return soup;
}

std::string ply_bytes(const MeshArrays& soup, bool binary, bool double_precision) {
    std::string out = "ply\nformat ";
    out += binary ? "binary_little_endian 1.0\n" : "ascii 1.0\n";
    out += "comment written by crownprep, units mm\n";
    out += "element vertex " + std::to_string(soup.positions.size()) + "\n";
    const char* scalar = binary && !double_precision ? "float" : "double";
    for (const char* axis : {"x", "y", "z"})
        out += std::string("property ") + scalar + " " + axis + "\n";
    out += "element face " + std::to_string(soup.triangles.size()) + "\n";
    out += "property list uchar uint vertex_indices\nend_header\n";
    if (binary) {
        static_assert(std::endian::native == std::endian::little,
                      "binary writers assume little endian");
        out.reserve(out.size() + 24 * soup.positions.size() + 13 * soup.triangles.size());
        for (const auto& p : soup.positions)
            for (int k = 0; k < 3; ++k) {
                if (double_precision) {
                    const double d = p[k];
                    out.append(reinterpret_cast<const char*>(&d), 8);
                } else {
                    const float f = static_cast<float>(p[k]);
                    out.append(reinterpret_cast<const char*>(&f), 4);
                }
            }
        for (const auto& t : soup.triangles) {
            out += '\3';
            out.append(reinterpret_cast<const char*>(t.data()), 12);
        }
        return out;
    }
    append_text_body(out, soup, "", "3 ", 0);
    return out;
}

}  // namespace crownprep::geo::io_detail
