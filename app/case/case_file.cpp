#include "app/case/case_file.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

#include "geometry/io/atomic_file.h"

namespace crownprep::app {
namespace fs = std::filesystem;
using nlohmann::json;
using geo::Error;
using geo::ErrorCode;
using geo::Result;

namespace {

// [SECTION] Field readers: each names the JSON path in its error.

Error field_error(const std::string& path, const std::string& why) {
    return Error{ErrorCode::InvalidInput, path + ": " + why};
}

const char* type_name(const json& j) { return j.type_name(); }

Result<double> read_number(const json& obj, const std::string& key, const std::string& path,
                           double lo, double hi, double fallback) {
    if (!obj.contains(key)) return fallback;
    const json& v = obj.at(key);
    if (!v.is_number())
        return field_error(path + "." + key, std::string("expected a number, found ") + type_name(v));
    const double x = v.get<double>();
    if (!std::isfinite(x) || x < lo || x > hi) {
        std::ostringstream s;
        s << "value " << x << " is out of range [" << lo << ", " << hi << "]";
        return field_error(path + "." + key, s.str());
    }
    return x;
}

Result<Eigen::Vector3d> read_point(const json& v, const std::string& path) {
    if (!v.is_array() || v.size() != 3)
        return field_error(path, "expected a point [x, y, z] in mm");
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) {
        if (!v[k].is_number()) return field_error(path, "coordinates must be numbers");
        p[k] = v[k].get<double>();
        if (!std::isfinite(p[k]) || std::abs(p[k]) > 1e5)
            return field_error(path, "coordinate is not finite or absurdly large");
    }
    return p;
}

Result<std::vector<Eigen::Vector3d>> read_points(const json& obj, const std::string& key,
                                                 const std::string& path) {
    std::vector<Eigen::Vector3d> out;
    if (!obj.contains(key) || obj.at(key).is_null()) return out;
    const json& v = obj.at(key);
    if (!v.is_array()) return field_error(path + "." + key, "expected a list of points");
    for (std::size_t i = 0; i < v.size(); ++i) {
        auto p = read_point(v[i], path + "." + key + "[" + std::to_string(i) + "]");
        if (!p) return p.error();
        out.push_back(*p);
    }
    return out;
}

Result<std::optional<Eigen::Vector3d>> read_optional_point(const json& obj, const std::string& key,
                                                           const std::string& path) {
    if (!obj.contains(key) || obj.at(key).is_null()) return std::optional<Eigen::Vector3d>{};
    auto p = read_point(obj.at(key), path + "." + key);
    if (!p) return p.error();
    return std::optional<Eigen::Vector3d>(*p);
}

Result<fs::path> read_path(const json& obj, const std::string& key, const std::string& path,
                           const fs::path& base_dir) {
    if (!obj.contains(key) || obj.at(key).is_null()) return fs::path{};
    const json& v = obj.at(key);
    if (!v.is_string()) return field_error(path + "." + key, "expected a file path string");
    fs::path p = v.get<std::string>();
    if (p.empty()) return fs::path{};
    return p.is_absolute() ? p : (base_dir / p).lexically_normal();
}

Result<const json*> read_object(const json& root, const std::string& key) {
    static const json kEmpty = json::object();
    if (!root.contains(key)) return &kEmpty;
    const json& v = root.at(key);
    if (!v.is_object()) return field_error(key, std::string("expected an object, found ") + type_name(v));
    return &v;
}

json point_json(const Eigen::Vector3d& p) { return json::array({p.x(), p.y(), p.z()}); }

std::string relative_if_below(const fs::path& p, const fs::path& base) {
    if (p.empty()) return {};
    const fs::path rel = p.lexically_relative(base);
    if (!rel.empty() && *rel.begin() != "..") return rel.generic_string();
    return p.generic_string();
}

template <Frame F>
Result<std::vector<FramedPoint<F>>> read_framed(const json& obj, const std::string& key,
                                                const std::string& path) {
    auto pts = read_points(obj, key, path);
    if (!pts) return pts.error();
    std::vector<FramedPoint<F>> out;
    for (const auto& p : *pts) out.push_back(FramedPoint<F>{p});
    return out;
}

template <Frame F>
Result<std::optional<FramedPoint<F>>> read_optional_framed(const json& obj, const std::string& key,
                                                           const std::string& path) {
    auto p = read_optional_point(obj, key, path);
    if (!p) return p.error();
    if (!*p) return std::optional<FramedPoint<F>>{};
    return std::optional<FramedPoint<F>>(FramedPoint<F>{**p});
}

template <Frame F>
json framed_json(const std::vector<FramedPoint<F>>& pts) {
    json a = json::array();
    for (const auto& p : pts) a.push_back(point_json(p.mm));
    return a;
}

Result<void> read_parameters(const json& pm, ParameterValues& p) {
    for (auto it = pm.begin(); it != pm.end(); ++it) {
        const std::string path = "parameters." + it.key();
        const ParameterSpec* s = find_parameter(it.key());
        if (!s) return field_error(path, "unknown parameter (see 'crownprep case params')");
        const json& v = it.value();
        Result<void> set;
        if (s->kind == ParamKind::Choice) {
            if (!v.is_string()) return field_error(path, "expected one of its names (a string)");
            set = p.set(s->id, v.get<std::string>());
        } else {
            if (!v.is_number())
                return field_error(path, std::string("expected a number, found ") + type_name(v));
            set = p.set(s->id, v.get<double>());
        }
        if (!set) return Error{ErrorCode::InvalidInput, "parameters." + set.error().message};
    }
    return {};
}

Result<void> read_view(const json& v, CaseView& view) {
    if (v.contains("camera") && !v["camera"].is_null()) {
        const json& c = v["camera"];
        if (!c.is_object()) return field_error("view.camera", "expected an object");
        auto target = read_point(c.value("target", json()), "view.camera.target");
        if (!target) return target.error();
        const json& q = c.value("orientation", json());
        if (!q.is_array() || q.size() != 4)
            return field_error("view.camera.orientation", "expected a quaternion [w, x, y, z]");
        for (int k = 0; k < 4; ++k) {
            if (!q[k].is_number() || !std::isfinite(q[k].get<double>()))
                return field_error("view.camera.orientation", "components must be numbers");
            view.orientation[k] = q[k].get<double>();
        }
        const double qn = std::hypot(std::hypot(view.orientation[0], view.orientation[1]),
                                     std::hypot(view.orientation[2], view.orientation[3]));
        if (!(qn > 1e-6)) return field_error("view.camera.orientation", "is not a rotation");
        for (double& x : view.orientation) x /= qn;
        auto d = read_number(c, "distance_mm", "view.camera", 1e-3, 1e5, 30.0);
        if (!d) return d.error();
        for (int k = 0; k < 3; ++k) view.target[k] = (*target)[k];
        view.distance_mm = *d;
        view.has_camera = true;
    }
    if (v.contains("tool")) {
        if (!v["tool"].is_string()) return field_error("view.tool", "expected a tool name");
        view.tool = v["tool"].get<std::string>();
    }
    if (v.contains("visible")) {
        if (!v["visible"].is_object()) return field_error("view.visible", "expected {name: bool}");
        for (auto it = v["visible"].begin(); it != v["visible"].end(); ++it) {
            if (!it.value().is_boolean())
                return field_error("view.visible." + it.key(), "expected true or false");
            view.visible[it.key()] = it.value().get<bool>();
        }
    }
    return {};
}

}  // namespace

bool Case::same_document(const Case& o) const {
    return name == o.name && inputs == o.inputs && picks == o.picks &&
           orientation == o.orientation && parameters == o.parameters && view == o.view &&
           outputs == o.outputs;
}

Result<Case> parse_case(const std::string& text, const fs::path& base_dir) {
    json root;
    try {
        root = json::parse(text);
    } catch (const json::exception& e) {
        // Not only parse_error: a number too large for a double ("1e400") is out_of_range.406.
        return Error{ErrorCode::InvalidInput, std::string("not valid JSON: ") + e.what()};
    }
    if (!root.is_object()) return field_error("(top level)", "expected a JSON object");
    if (!root.contains("format") || root["format"] != "crownprep-case")
        return field_error("format", "missing or not \"crownprep-case\" (is this a crownprep case file?)");
    if (!root.contains("version") || !root["version"].is_number_integer())
        return field_error("version", "missing or not an integer");
    const int version = root["version"].get<int>();
    if (version > kCaseFormatVersion)
        return Error{ErrorCode::Unsupported,
                     "version: case format " + std::to_string(version) +
                         " is newer than this crownprep understands (" +
                         std::to_string(kCaseFormatVersion) + "); update crownprep"};
    if (version < 1) return field_error("version", "must be >= 1");

    Case c;
    if (root.contains("name")) {
        if (!root["name"].is_string()) return field_error("name", "expected a string");
        c.name = root["name"].get<std::string>();
    }

    auto inputs = read_object(root, "inputs");
    if (!inputs) return inputs.error();
    const json& in = **inputs;
    if (!in.contains("scan")) return field_error("inputs.scan", "required: the dental model scan file");
    const std::pair<const char*, fs::path*> paths[] = {{"scan", &c.inputs.scan},
                                                       {"cbct", &c.inputs.cbct},
                                                       {"ct_mesh", &c.inputs.ct_mesh},
                                                       {"tooth", &c.inputs.tooth},
                                                       {"truth", &c.inputs.truth}};
    for (const auto& [key, target] : paths) {
        auto p = read_path(in, key, "inputs", base_dir);
        if (!p) return p.error();
        *target = *p;
    }
    if (c.inputs.scan.empty()) return field_error("inputs.scan", "must name a file");

    auto picks = read_object(root, "picks");
    if (!picks) return picks.error();
    const json& pk = **picks;
    if (pk.contains("registration")) {
        const json& reg = pk["registration"];
        if (!reg.is_object()) return field_error("picks.registration", "expected {\"scan\": [...], \"ct\": [...]}");
        auto s = read_framed<Frame::Scan>(reg, "scan", "picks.registration");
        if (!s) return s.error();
        auto t = read_framed<Frame::Ct>(reg, "ct", "picks.registration");
        if (!t) return t.error();
        if (s->size() != t->size())
            return field_error("picks.registration",
                               "scan has " + std::to_string(s->size()) + " points but ct has " +
                                   std::to_string(t->size()) + "; picks must come in pairs");
        c.picks.registration_scan = std::move(*s);
        c.picks.registration_ct = std::move(*t);
    }
    auto margin = read_framed<Frame::Scan>(pk, "margin", "picks");
    if (!margin) return margin.error();
    c.picks.margin = std::move(*margin);
    auto origin = read_optional_framed<Frame::Scan>(pk, "axis_origin", "picks");
    if (!origin) return origin.error();
    c.picks.axis_origin = *origin;
    auto seed = read_optional_framed<Frame::Ct>(pk, "segmentation_seed", "picks");
    if (!seed) return seed.error();
    c.picks.segmentation_seed = *seed;

    auto orientation = read_object(root, "orientation");
    if (!orientation) return orientation.error();
    auto occlusal = read_optional_point(**orientation, "occlusal", "orientation");
    if (!occlusal) return occlusal.error();
    if (*occlusal) {
        if (!((*occlusal)->norm() > 1e-9))
            return field_error("orientation.occlusal", "must be a direction, not [0, 0, 0]");
        c.orientation.occlusal = (*occlusal)->normalized();
    }

    auto params = read_object(root, "parameters");
    if (!params) return params.error();
    if (auto ok = read_parameters(**params, c.parameters); !ok) return ok.error();

    auto view = read_object(root, "view");
    if (!view) return view.error();
    if (auto ok = read_view(**view, c.view); !ok) return ok.error();

    auto outputs = read_object(root, "outputs");
    if (!outputs) return outputs.error();
    auto dir = read_path(**outputs, "dir", "outputs", base_dir);
    if (!dir) return dir.error();
    c.outputs.dir = dir->empty() ? (base_dir / "out") : *dir;
    return c;
}

Result<Case> load_case(const fs::path& file) {
    std::error_code ec;
    if (!fs::is_regular_file(file, ec))
        return Error{ErrorCode::Io, "cannot open case file '" + file.string() + "': no such file"};
    const auto size = fs::file_size(file, ec);
    if (ec || size > (64u << 20))
        return Error{ErrorCode::InvalidInput, "case file '" + file.string() + "' is over 64 MiB; not a case file"};
    std::ifstream in(file, std::ios::binary);
    if (!in) return Error{ErrorCode::Io, "cannot read case file '" + file.string() + "'"};
    std::stringstream buffer;
    buffer << in.rdbuf();
    const fs::path base = fs::absolute(file, ec).parent_path();
    auto c = parse_case(buffer.str(), base);
    if (!c) return Error{c.error().code, file.string() + ": " + c.error().message};
    c->file = fs::absolute(file, ec);
    const std::pair<const char*, const fs::path*> must_exist[] = {
        {"inputs.scan", &c->inputs.scan}, {"inputs.cbct", &c->inputs.cbct},
        {"inputs.ct_mesh", &c->inputs.ct_mesh}, {"inputs.tooth", &c->inputs.tooth},
        {"inputs.truth", &c->inputs.truth}};
    for (const auto& [field, path] : must_exist)
        if (!path->empty() && !fs::exists(*path, ec))
            return Error{ErrorCode::Io, file.string() + ": " + field + ": '" + path->string() +
                                            "' does not exist"};
    return c;
}

std::string case_to_json(const Case& c, const fs::path& base_dir) {
    json root;
    root["format"] = "crownprep-case";
    root["version"] = kCaseFormatVersion;
    root["name"] = c.name;
    root["frames"] = {{"scan", "the model scan's coordinates, mm: every point not under 'ct'"},
                      {"ct", "CBCT patient coordinates (DICOM LPS), mm"}};
    json in;
    in["scan"] = relative_if_below(c.inputs.scan, base_dir);
    if (!c.inputs.cbct.empty()) in["cbct"] = relative_if_below(c.inputs.cbct, base_dir);
    if (!c.inputs.ct_mesh.empty()) in["ct_mesh"] = relative_if_below(c.inputs.ct_mesh, base_dir);
    if (!c.inputs.tooth.empty()) in["tooth"] = relative_if_below(c.inputs.tooth, base_dir);
    if (!c.inputs.truth.empty()) in["truth"] = relative_if_below(c.inputs.truth, base_dir);
    root["inputs"] = in;
    json pk;
    pk["registration"] = {{"scan", framed_json(c.picks.registration_scan)},
                          {"ct", framed_json(c.picks.registration_ct)}};
    pk["margin"] = framed_json(c.picks.margin);
    pk["axis_origin"] = c.picks.axis_origin ? point_json(c.picks.axis_origin->mm) : json(nullptr);
    pk["segmentation_seed"] =
        c.picks.segmentation_seed ? point_json(c.picks.segmentation_seed->mm) : json(nullptr);
    root["picks"] = pk;
    root["orientation"] = {
        {"occlusal", c.orientation.occlusal ? point_json(*c.orientation.occlusal) : json(nullptr)}};
    json params = json::object();
    for (const ParameterSpec& s : parameter_table()) {
        if (s.kind == ParamKind::Choice) params[s.key] = c.parameters.text(s.id);
        else if (s.kind == ParamKind::Integer) params[s.key] = c.parameters.get_int(s.id);
        else params[s.key] = c.parameters.get(s.id);
    }
    root["parameters"] = params;
    json view;
    if (c.view.has_camera)
        view["camera"] = {{"target", c.view.target},
                          {"distance_mm", c.view.distance_mm},
                          {"orientation", c.view.orientation}};
    view["tool"] = c.view.tool;
    view["visible"] = c.view.visible;
    root["view"] = view;
    root["outputs"] = {{"dir", relative_if_below(c.outputs.dir, base_dir)}};
    return root.dump(2) + "\n";
}

Result<void> save_case(const Case& c, const fs::path& file) {
    std::error_code ec;
    const fs::path base = fs::absolute(file, ec).parent_path();
    return geo::write_text_atomically(file, case_to_json(c, base));
}

}  // namespace crownprep::app
