// Wavefront OBJ: vertices ("v x y z [w | r g b]") and faces ("f a b c ...", with a/t/n, a//n and
// negative relative indices), fan-triangulated. Everything else (vt, vn, g, o, usemtl, s, l, p)
// is skipped. Plus a writer.

#include <cmath>
#include <string>

#include "geometry/io/mesh_io_detail.h"

namespace crownprep::geo::io_detail {

Result<MeshArrays> parse_obj(std::string_view bytes, Report& report) {
    MeshArrays soup;
    std::size_t pos = 0, line_no = 0;
    PolygonSink polygon_sink{soup};
    std::vector<std::uint32_t> poly;
    while (pos < bytes.size()) {
        std::size_t eol = bytes.find('\n', pos);
        if (eol == std::string_view::npos) eol = bytes.size();
        const std::string_view line = bytes.substr(pos, eol - pos);
        pos = eol + 1;
        ++line_no;
        TokenScanner words(line);
        const std::string_view w = words.next();
        auto where = [&]() { return "line " + std::to_string(line_no) + ": "; };
        if (w == "v") {
            Eigen::Vector3d p;
            for (int k = 0; k < 3; ++k) {
                const std::string_view t = words.next();
                if (!parse_double(t, p[k]))
                    return make_error(ErrorCode::InvalidInput,
                                      where() + "vertex " + std::to_string(soup.positions.size()) +
                                          ": '" + std::string(t.substr(0, 32)) +
                                          "' is not a number");
            }
            if (!p.allFinite())
                return make_error(ErrorCode::InvalidInput,
                                  where() + "vertex " + std::to_string(soup.positions.size()) +
                                      " has a non-finite coordinate (NaN or Inf)");
            soup.positions.push_back(p);
        } else if (w == "f") {
            poly.clear();
            for (std::string_view t = words.next(); !t.empty(); t = words.next()) {
                const std::string_view first = t.substr(0, t.find('/'));
                long long idx = 0;
                if (!parse_int(first, idx) || idx == 0)
                    return make_error(
                        ErrorCode::InvalidInput,
                        where() + "bad face index '" + std::string(t.substr(0, 32)) + "'");
                // 1-based; negative counts back from the last vertex read so far.
                const long long n = static_cast<long long>(soup.positions.size());
                const long long zero_based = idx > 0 ? idx - 1 : n + idx;
                if (zero_based < 0 || zero_based >= n)
                    return make_error(ErrorCode::InvalidInput,
                                      where() + "face " + std::to_string(soup.triangles.size()) +
                                          " refers to vertex " + std::to_string(idx) +
                                          " but only " + std::to_string(n) +
                                          " vertices precede it");
                poly.push_back(static_cast<std::uint32_t>(zero_based));
            }
            polygon_sink.add(poly);
        }
    }
    polygon_sink.report_to(report);
    return soup;
}

std::string obj_bytes(const MeshArrays& soup) {
    std::string out = "# written by crownprep, units mm\n";
    out.reserve(out.size() + 40 * soup.positions.size() + 24 * soup.triangles.size());
    append_text_body(out, soup, "v ", "f ", 1);
    return out;
}

}  // namespace crownprep::geo::io_detail
