#include "geometry/evaluate/metrics_json.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

namespace crownprep::geo {
namespace {

using Json = nlohmann::ordered_json;
constexpr double kDeg = 180.0 / std::numbers::pi;

Json number(double v) {
    return std::isfinite(v) ? Json(v) : Json(nullptr);
}

// Section directions are multiples of the section step: print 60, not 59.99999999999999.
Json angle_deg(double rad) {
    return number(std::round(rad * kDeg * 1e9) / 1e9);
}

Json vec3(const Eigen::Vector3d& p) {
    return Json::array({number(p.x()), number(p.y()), number(p.z())});
}

Json summary(const Summary& s, double scale) {
    Json j = Json::object();
    j["mean"] = number(s.mean * scale);
    j["sd"] = number(s.sd * scale);
    j["min"] = number(s.min * scale);
    j["max"] = number(s.max * scale);
    return j;
}

// {"values", "mean", "sd", "min", "max", ["design", "error"]}, values scaled (rad → deg).
Json parameter(const ParameterStats& p, double scale) {
    Json j = Json::object();
    Json values = Json::array();
    for (double v : p.values) values.push_back(number(v * scale));
    j["values"] = std::move(values);
    j["mean"] = number(p.summary.mean * scale);
    j["sd"] = number(p.summary.sd * scale);
    j["min"] = number(p.summary.min * scale);
    j["max"] = number(p.summary.max * scale);
    if (p.design) j["design"] = number(*p.design * scale);
    if (p.error) j["error"] = summary(*p.error, scale);
    return j;
}

// SAX handler that accepts everything and records the first syntax error.
struct ErrorFinder : nlohmann::json_sax<Json> {
    std::string message = "unknown error";
    bool null() override { return true; }
    bool boolean(bool) override { return true; }
    bool number_integer(number_integer_t) override { return true; }
    bool number_unsigned(number_unsigned_t) override { return true; }
    bool number_float(number_float_t, const string_t&) override { return true; }
    bool string(string_t&) override { return true; }
    bool binary(binary_t&) override { return true; }
    bool start_object(std::size_t) override { return true; }
    bool key(string_t&) override { return true; }
    bool end_object() override { return true; }
    bool start_array(std::size_t) override { return true; }
    bool end_array() override { return true; }
    bool parse_error(std::size_t position, const std::string& last_token,
                     const nlohmann::detail::exception&) override {
        message = "at byte " + std::to_string(position) + " near '" + last_token + "'";
        return false;
    }
};

}  // namespace

std::string metrics_json(const Evaluation& e, int indent) {
    Json j = Json::object();
    j["occlusal_reduction_mm"] = parameter(e.occlusal_reduction, 1.0);
    j["shoulder_width_mm"] = parameter(e.shoulder_width, 1.0);
    j["convergence_deg"] = parameter(e.convergence, kDeg);

    Json paper = Json::array();
    for (int k : e.paper_sections) paper.push_back(angle_deg(e.sections[k].angle_rad));
    j["paper_section_angles_deg"] = std::move(paper);

    Json circ = Json::object();
    Json angles = Json::array();
    for (int k : e.circumference_sections) angles.push_back(angle_deg(e.sections[k].angle_rad));
    circ["angles_deg"] = std::move(angles);
    circ["shoulder_width_mm"] = parameter(e.circumference_shoulder_width, 1.0);
    circ["convergence_deg"] = parameter(e.circumference_convergence, kDeg);
    circ["wall_angle_deg"] = parameter(e.circumference_wall_angle, kDeg);
    j["circumference"] = std::move(circ);

    Json axis = Json::object();
    axis["origin"] = vec3(e.axis.origin);
    axis["direction"] = vec3(e.axis.direction);
    axis["source"] = to_string(e.axis_source);
    axis["section_passes"] = e.axis_iterations;
    axis["last_change_deg"] = number(e.axis_change_rad * kDeg);
    axis["reference_direction"] = vec3(e.reference_direction);
    j["axis"] = std::move(axis);
    j["unchanged_tolerance_mm"] = number(e.unchanged_tolerance_mm);

    Json sections = Json::array();
    for (const auto& s : e.sections) {
        Json o = Json::object();
        o["angle_deg"] = angle_deg(s.angle_rad);
        o["valid"] = s.valid;
        if (!s.note.empty()) o["note"] = s.note;
        o["outline_turn_deg"] = number(s.outline_turn_rad * kDeg);
        if (s.valid) {
            o["shoulder_width_mm"] = number(s.shoulder_width_mm);
            o["wall_angle_deg"] = number(s.wall_angle_rad * kDeg);
            o["ledge_angle_deg"] = number(s.ledge_angle_rad * kDeg);
            o["undercut_mm"] = number(s.undercut_mm);
            o["outer_margin"] = vec3(s.to_world(s.outer_margin));
            o["inner_turning"] = vec3(s.to_world(s.inner_turning));
            o["occlusal_boundary"] = vec3(s.to_world(s.occlusal_boundary));
        }
        sections.push_back(std::move(o));
    }
    j["sections"] = std::move(sections);

    std::vector<double> thickness;
    for (const auto& s : e.occlusal_samples) thickness.push_back(s.thickness_mm);
    j["occlusal_thickness_mm"] = summary(summarize(thickness), 1.0);
    if (!e.maps.reduction_thickness_mm.empty()) {
        j["reduction_thickness_mm"] = summary(e.maps.thickness, 1.0);
        Json u = Json::object();
        u["area_mm2"] = number(e.maps.undercut_area_mm2);
        u["max_mm"] = number(e.maps.max_undercut_mm);
        double section_max = 0.0;
        for (const auto& s : e.sections)
            if (s.valid) section_max = std::max(section_max, s.undercut_mm);
        u["section_max_mm"] = number(section_max);
        j["undercut"] = std::move(u);
    }
    const auto& c = e.continuity;
    Json m = Json::object();
    m["outer_loops"] = c.outer_loops;
    m["outer_length_mm"] = number(c.outer_length_mm);
    m["sections_valid"] = c.sections_valid;
    m["sections_total"] = c.sections_total;
    m["inner_closed"] = c.inner_closed;
    m["largest_gap_deg"] = number(c.largest_gap_rad * kDeg);
    m["largest_inner_jump_mm"] = number(c.largest_inner_jump_mm);
    m["largest_inner_step_mm"] = number(c.largest_inner_step_mm);
    m["largest_outer_step_mm"] = number(c.largest_outer_step_mm);
    j["margin"] = std::move(m);
    Json v = Json::object();
    v["original_mm3"] = number(e.volume.original_mm3);
    v["prepared_mm3"] = number(e.volume.prepared_mm3);
    v["removed_mm3"] = number(e.volume.removed_mm3);
    v["remaining_fraction"] = number(e.volume.remaining_fraction);
    j["volume"] = std::move(v);
    if (e.pulp) {
        Json p = Json::object();
        p["min_distance_mm"] = number(e.pulp->min_distance_mm);
        p["exposed"] = e.pulp->exposed;
        p["prepared_point"] = vec3(e.pulp->prepared_point);
        p["pulp_point"] = vec3(e.pulp->pulp_point);
        j["pulp"] = std::move(p);
    }
    j["warnings"] = e.report.warnings;
    return j.dump(indent);
}

Result<DesignValues> parse_design_json(std::string_view text, Report* report,
                                       std::string_view source) {
    const std::string src(source);
    Json j = Json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) {
        // A validating SAX pass finds where it breaks (the non-throwing parse only says that).
        ErrorFinder finder;
        (void)Json::sax_parse(text.begin(), text.end(), &finder,
                              nlohmann::detail::input_format_t::json, true);
        return make_error(ErrorCode::InvalidInput,
                          src + " is not valid JSON (" + finder.message + ")");
    }
    if (!j.is_object())
        return make_error(ErrorCode::InvalidInput,
                          src +
                              ": expected an object like {\"occlusal_reduction_mm\": 2, "
                              "\"shoulder_width_mm\": 1, "
                              "\"convergence_deg\": 6}");
    DesignValues d;
    struct Key {
        const char* name;
        bool angle;  ///< (−90, 90) degrees, else [0, 10] mm
        std::optional<double>* out;
    };
    const Key keys[] = {
        {"occlusal_reduction_mm", false, &d.occlusal_reduction_mm},
        {"shoulder_width_mm", false, &d.shoulder_width_mm},
        {"convergence_deg", true, &d.convergence_rad},
    };
    for (const auto& [name, value] : j.items()) {
        const Key* key = nullptr;
        for (const auto& k : keys)
            if (name == k.name) key = &k;
        if (!key) {
            if (report)
                report->warn(
                    src + ": ignored key '" + name +
                    "' (known: occlusal_reduction_mm, shoulder_width_mm, convergence_deg)");
            continue;
        }
        if (!value.is_number())
            return make_error(ErrorCode::InvalidInput,
                              src + ": '" + name + "' must be a number, got " + value.dump());
        const double v = value.get<double>();
        const bool ok = key->angle ? (v > -90.0 && v < 90.0) : (v >= 0.0 && v <= 10.0);
        if (!ok)
            return make_error(ErrorCode::InvalidInput,
                              src + ": '" + name + "' = " + value.dump() + " is outside " +
                                  (key->angle ? "(-90, 90) degrees" : "[0, 10] mm"));
        *key->out = key->angle ? v / kDeg : v;
    }
    if (d.empty())
        return make_error(ErrorCode::InvalidInput,
                          src +
                              ": none of occlusal_reduction_mm, shoulder_width_mm, "
                              "convergence_deg is given");
    return d;
}

Result<DesignValues> read_design_json(const std::filesystem::path& path, Report* report) {
    // A design file is a few hundred bytes: refuse devices and absurd sizes before reading.
    constexpr std::uintmax_t kMaxBytes = std::uintmax_t{256} << 20;
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
        return make_error(ErrorCode::Io, "cannot open design file '" + path.string() +
                                             "': not a regular file");
    if (const auto size = std::filesystem::file_size(path, ec); !ec && size > kMaxBytes)
        return make_error(ErrorCode::InvalidInput,
                          "design file '" + path.string() + "' is " + std::to_string(size) +
                              " bytes, over the limit of 256 MiB: not a DESIGN.json");
    std::ifstream in(path, std::ios::binary);
    if (!in) return make_error(ErrorCode::Io, "cannot open design file '" + path.string() + "'");
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad())
        return make_error(ErrorCode::Io, "cannot read design file '" + path.string() + "'");
    return parse_design_json(ss.str(), report, path.string());
}

std::string design_json(const DesignValues& d) {
    Json j = Json::object();
    if (d.occlusal_reduction_mm) j["occlusal_reduction_mm"] = *d.occlusal_reduction_mm;
    if (d.shoulder_width_mm) j["shoulder_width_mm"] = *d.shoulder_width_mm;
    if (d.convergence_rad) j["convergence_deg"] = *d.convergence_rad * kDeg;
    return j.dump(2);
}

}  // namespace crownprep::geo
