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

}  // namespace crownprep::geo::io_detail
