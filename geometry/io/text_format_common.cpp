// Helpers shared by the text mesh formats (OBJ, OFF, ASCII PLY): polygon fans and the body writer.
#include "geometry/io/mesh_io_detail.h"

namespace crownprep::geo::io_detail {

void PolygonSink::add(const std::vector<std::uint32_t>& poly) {
    if (poly.size() < 3) {
        ++short_faces;
        return;
    }
    if (poly.size() > 3) ++polygons;
    for (std::size_t j = 1; j + 1 < poly.size(); ++j) soup.triangles.push_back({poly[0], poly[j], poly[j + 1]});
}

void PolygonSink::report_to(Report& report) const {
    if (polygons) report.warn(std::to_string(polygons) + " polygons fan-triangulated");
    if (short_faces) report.warn(std::to_string(short_faces) + " faces with fewer than 3 vertices skipped");
}

void append_text_body(std::string& out, const MeshArrays& soup, std::string_view vertex_prefix,
                      std::string_view face_prefix, std::uint32_t index_base) {
    for (const auto& p : soup.positions) {
        out += vertex_prefix;
        append_number(out, p.x());
        out += ' ';
        append_number(out, p.y());
        out += ' ';
        append_number(out, p.z());
        out += '\n';
    }
    for (const auto& t : soup.triangles) {
        out += face_prefix;
        out += std::to_string(t[0] + index_base) + ' ' + std::to_string(t[1] + index_base) + ' ' +
               std::to_string(t[2] + index_base) + '\n';
    }
}

}  // namespace crownprep::geo::io_detail
