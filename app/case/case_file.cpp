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

json points_json(const std::vector<Eigen::Vector3d>& pts) {
    json a = json::array();
    for (const auto& p : pts) a.push_back(point_json(p));
    return a;
}

std::string relative_if_below(const fs::path& p, const fs::path& base) {
    if (p.empty()) return {};
    const fs::path rel = p.lexically_relative(base);
    if (!rel.empty() && *rel.begin() != "..") return rel.generic_string();
    return p.generic_string();
}

}  // namespace

const char* to_string(MarginType t) {
    switch (t) {
        case MarginType::Shoulder: return "shoulder";
        case MarginType::Chamfer: return "chamfer";
        case MarginType::RoundedShoulder: return "rounded_shoulder";
    }
    return "shoulder";
}

Result<Case> parse_case(const std::string& text, const fs::path& base_dir) {
    json root;
    try {
        root = json::parse(text);
    } catch (const json::parse_error& e) {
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
    auto scan = read_path(in, "scan", "inputs", base_dir);
    if (!scan) return scan.error();
    if (scan->empty()) return field_error("inputs.scan", "must name a file");
    c.inputs.scan = *scan;
    auto cbct = read_path(in, "cbct", "inputs", base_dir);
    if (!cbct) return cbct.error();
    c.inputs.cbct = *cbct;
    auto ct_mesh = read_path(in, "ct_mesh", "inputs", base_dir);
    if (!ct_mesh) return ct_mesh.error();
    c.inputs.ct_mesh = *ct_mesh;
    auto truth = read_path(in, "truth", "inputs", base_dir);
    if (!truth) return truth.error();
    c.inputs.truth = *truth;

    auto picks = read_object(root, "picks");
    if (!picks) return picks.error();
    const json& pk = **picks;
    if (pk.contains("registration")) {
        const json& reg = pk["registration"];
        if (!reg.is_object()) return field_error("picks.registration", "expected {\"scan\": [...], \"ct\": [...]}");
        auto s = read_points(reg, "scan", "picks.registration");
        if (!s) return s.error();
        auto t = read_points(reg, "ct", "picks.registration");
        if (!t) return t.error();
        if (s->size() != t->size())
            return field_error("picks.registration",
                               "scan has " + std::to_string(s->size()) + " points but ct has " +
                                   std::to_string(t->size()) + "; picks must come in pairs");
        c.picks.registration_scan = std::move(*s);
        c.picks.registration_ct = std::move(*t);
    }
    auto margin = read_points(pk, "margin", "picks");
    if (!margin) return margin.error();
    c.picks.margin = std::move(*margin);
    auto origin = read_optional_point(pk, "axis_origin", "picks");
    if (!origin) return origin.error();
    c.picks.axis_origin = *origin;
    auto seed = read_optional_point(pk, "segmentation_seed", "picks");
    if (!seed) return seed.error();
    c.picks.segmentation_seed = *seed;

    auto params = read_object(root, "parameters");
    if (!params) return params.error();
    const json& pm = **params;
    CaseParameters& p = c.parameters;
    struct NumberField { const char* key; double* target; double lo, hi; };
    const NumberField fields[] = {
        {"occlusal_reduction_mm", &p.occlusal_reduction_mm, 0.3, 4.0},
        {"shoulder_width_mm", &p.shoulder_width_mm, 0.2, 2.5},
        {"convergence_deg", &p.convergence_deg, 0.0, 30.0},
        {"line_angle_radius_mm", &p.line_angle_radius_mm, 0.0, 1.5},
        {"margin_height_mm", &p.margin_height_mm, -2.0, 2.0},
        {"iso_hu", &p.iso_hu, -1000.0, 4000.0},
    };
    for (const auto& f : fields) {
        auto v = read_number(pm, f.key, "parameters", f.lo, f.hi, *f.target);
        if (!v) return v.error();
        *f.target = *v;
    }
    if (pm.contains("axis_layers")) {
        const json& v = pm["axis_layers"];
        if (!v.is_number_integer()) return field_error("parameters.axis_layers", "expected an integer");
        const int n = v.get<int>();
        if (n < 3 || n > 100) return field_error("parameters.axis_layers", "must be in [3, 100]");
        p.axis_layers = n;
    }
    if (pm.contains("margin_type")) {
        const json& v = pm["margin_type"];
        const std::string s = v.is_string() ? v.get<std::string>() : "";
        if (s == "shoulder") p.margin_type = MarginType::Shoulder;
        else if (s == "chamfer") p.margin_type = MarginType::Chamfer;
        else if (s == "rounded_shoulder") p.margin_type = MarginType::RoundedShoulder;
        else
            return field_error("parameters.margin_type",
                               "expected \"shoulder\", \"chamfer\" or \"rounded_shoulder\"");
    }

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
        {"inputs.ct_mesh", &c->inputs.ct_mesh}, {"inputs.truth", &c->inputs.truth}};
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
    json in;
    in["scan"] = relative_if_below(c.inputs.scan, base_dir);
    if (!c.inputs.cbct.empty()) in["cbct"] = relative_if_below(c.inputs.cbct, base_dir);
    if (!c.inputs.ct_mesh.empty()) in["ct_mesh"] = relative_if_below(c.inputs.ct_mesh, base_dir);
    if (!c.inputs.truth.empty()) in["truth"] = relative_if_below(c.inputs.truth, base_dir);
    root["inputs"] = in;
    json pk;
    pk["registration"] = {{"scan", points_json(c.picks.registration_scan)},
                          {"ct", points_json(c.picks.registration_ct)}};
    pk["margin"] = points_json(c.picks.margin);
    pk["axis_origin"] = c.picks.axis_origin ? point_json(*c.picks.axis_origin) : json(nullptr);
    pk["segmentation_seed"] =
        c.picks.segmentation_seed ? point_json(*c.picks.segmentation_seed) : json(nullptr);
    root["picks"] = pk;
    const CaseParameters& p = c.parameters;
    root["parameters"] = {{"occlusal_reduction_mm", p.occlusal_reduction_mm},
                          {"shoulder_width_mm", p.shoulder_width_mm},
                          {"convergence_deg", p.convergence_deg},
                          {"margin_type", to_string(p.margin_type)},
                          {"line_angle_radius_mm", p.line_angle_radius_mm},
                          {"margin_height_mm", p.margin_height_mm},
                          {"iso_hu", p.iso_hu},
                          {"axis_layers", p.axis_layers}};
    root["outputs"] = {{"dir", relative_if_below(c.outputs.dir, base_dir)}};
    return root.dump(2) + "\n";
}

Result<void> save_case(const Case& c, const fs::path& file) {
    std::error_code ec;
    const fs::path base = fs::absolute(file, ec).parent_path();
    return geo::write_text_atomically(file, case_to_json(c, base));
}

}  // namespace crownprep::app
