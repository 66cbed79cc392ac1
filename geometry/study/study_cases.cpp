#include "geometry/study/study_cases.h"

#include <algorithm>
#include <cmath>
#include <regex>
#include <string>

#include "geometry/evaluate/mesh_slicer.h"
#include "geometry/io/mesh_io.h"

namespace crownprep::geo {

std::vector<StudyCase> sample_molar_cases(int count, std::uint64_t first_seed) {
    std::vector<StudyCase> cases;
    for (int i = 0; i < count; ++i) {
        const std::uint64_t seed = first_seed + static_cast<std::uint64_t>(i);
        StudyCase c;
        c.name = "sample-" + std::to_string(seed);
        c.load = [seed](const Progress& progress) -> Result<StudyCaseData> {
            auto m = make_molar(molar_params_from_seed(seed), progress);
            if (!m) return m.error();
            StudyCaseData d;
            d.original = m->tooth;
            d.pulp = m->pulp;
            d.axis = Axis{m->axis_origin, m->axis_direction};
            d.designer_input = SampleCaseInput(std::make_shared<const MolarAnatomy>(std::move(*m)));
            return d;
        };
        cases.push_back(std::move(c));
    }
    return cases;
}

Result<RealCrownInput> real_crown_margin(const TriMesh& crown, const RealCrownOptions& opt) {
    if (crown.n_faces() == 0)
        return make_error(ErrorCode::InvalidInput, "real crown: the mesh is empty");
    for (auto e : crown.edges())
        if (crown.is_boundary(e))
            return make_error(ErrorCode::InvalidInput,
                              "real crown: the mesh is open; a closed crown is needed");
    if (!(opt.occlusal.norm() > 0.0) || !opt.occlusal.allFinite() || !(opt.margin_spacing_mm > 0.0))
        return make_error(ErrorCode::InvalidInput,
                          "real crown: bad options (occlusal direction, margin spacing)");
    const Eigen::Vector3d a = opt.occlusal.normalized();
    double lowest = std::numeric_limits<double>::infinity();
    for (auto v : crown.vertices()) lowest = std::min(lowest, to_eigen(crown.point(v)).dot(a));
    const MeshSlicer slicer(crown);
    const auto polys = slicer.slice(a, lowest + opt.margin_height_mm);
    const SlicePolyline* best = nullptr;
    double best_len = 0.0;
    for (const auto& pl : polys) {
        if (!pl.closed || pl.points.size() < 8) continue;
        double len = 0.0;
        for (std::size_t i = 0; i < pl.points.size(); ++i)
            len += (pl.points[(i + 1) % pl.points.size()].position - pl.points[i].position).norm();
        if (len > best_len) {
            best_len = len;
            best = &pl;
        }
    }
    if (!best)
        return make_error(ErrorCode::InvalidInput, "real crown: no closed cut " +
                                                       std::to_string(opt.margin_height_mm) +
                                                       " mm above the cervical end");
    // Even spacing by arc length: the cut's own points can lie microns apart (a plane grazing a
    // vertex), and a designer that offsets the loop takes tangents from neighbouring points.
    RealCrownInput in;
    const auto& pts = best->points;
    const std::size_t n = pts.size();
    const int count = std::max(8, static_cast<int>(std::round(best_len / opt.margin_spacing_mm)));
    const double step = best_len / count;
    double along = 0.0;  // arc length at the start of segment i
    std::size_t i = 0;
    for (int k = 0; k < count; ++k) {
        const double s = k * step;
        while (i + 1 < n && along + (pts[(i + 1) % n].position - pts[i].position).norm() < s) {
            along += (pts[(i + 1) % n].position - pts[i].position).norm();
            ++i;
        }
        const Eigen::Vector3d& p = pts[i].position;
        const Eigen::Vector3d& q = pts[(i + 1) % n].position;
        const double len = (q - p).norm();
        in.margin.push_back(len > 0.0 ? p + (q - p) * std::clamp((s - along) / len, 0.0, 1.0) : p);
    }
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : in.margin) c += p;
    in.axis.origin = c / static_cast<double>(in.margin.size());
    in.axis.direction = a;
    return in;
}

std::vector<StudyCase> real_crown_cases(const std::vector<std::filesystem::path>& files,
                                        const RealCrownOptions& opt) {
    std::vector<StudyCase> cases;
    for (const auto& f : files) {
        StudyCase c;
        c.name = f.stem().string();
        c.load = [f, opt](const Progress&) -> Result<StudyCaseData> {
            auto crown = read_mesh(f);
            if (!crown) return crown.error();
            auto in = real_crown_margin(*crown, opt);
            if (!in) return Error{in.error().code, f.string() + ": " + in.error().message};
            StudyCaseData d;
            d.original = std::move(*crown);
            d.axis = in->axis;
            d.designer_input = std::move(*in);
            return d;
        };
        cases.push_back(std::move(c));
    }
    return cases;
}

Result<std::vector<std::filesystem::path>> premolar_and_molar_crowns(
    const std::filesystem::path& dir) {
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec))
        return make_error(ErrorCode::Io, "real crowns: '" + dir.string() + "' is not a folder");
    static const std::regex kFdi(R"(FDI=(3[4-7]|4[4-7])\.(obj|stl|ply|off)$)", std::regex::icase);
    std::vector<std::filesystem::path> out;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec))
        if (e.is_regular_file() && std::regex_search(e.path().filename().string(), kFdi))
            out.push_back(e.path());
    std::sort(out.begin(), out.end());
    if (out.empty())
        return make_error(ErrorCode::NotFound,
                          "real crowns: no premolar or molar crown (…FDI=34…37, 44…47.obj) in '" +
                              dir.string() + "'");
    return out;
}

}  // namespace crownprep::geo
