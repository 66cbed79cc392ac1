#include "geometry/laser/path_json.h"

#include <nlohmann/json.hpp>

#include <charconv>
#include <fstream>
#include <system_error>
#include <cmath>
#include <string>

namespace crownprep::geo {

namespace {

constexpr const char* kFormat = "crownprep-laser-path";
constexpr int kVersion = 1;

// ---- writing: a small streaming writer, so a 10^6-point path needs no DOM ----
class Writer {
  public:
    std::string out;

    void raw(std::string_view s) { out.append(s); }
    void number(double v, double quantum = 0.0) {
        if (!std::isfinite(v)) v = 0.0;  // validate_path rejects these; never write NaN
        // Divided by the integer 1/quantum (exact), so the result is the double nearest the
        // rounded decimal and prints as it ("2.481939", not "2.4819389999999997").
        if (quantum > 0) {
            const double per_unit = std::round(1.0 / quantum);
            v = std::round(v * per_unit) / per_unit;
        }
        if (v == 0.0) v = 0.0;  // no "-0"
        char buf[32];
        const auto r = std::to_chars(buf, buf + sizeof buf, v);
        out.append(buf, r.ptr);
    }
    void integer(long long v) {
        char buf[24];
        const auto r = std::to_chars(buf, buf + sizeof buf, v);
        out.append(buf, r.ptr);
    }
    void key(std::string_view k) {
        out.push_back('"');
        out.append(k);
        out.append("\":");
    }
    void point(const Eigen::Vector3d& p) {
        out.push_back('[');
        number(p.x(), 1e-6);
        out.push_back(',');
        number(p.y(), 1e-6);
        out.push_back(',');
        number(p.z(), 1e-6);
        out.push_back(']');
    }
    void field(std::string_view k, double v) {
        key(k);
        number(v);
        out.push_back(',');
    }
};

void write_tissue(Writer& w, std::string_view name, const TissueAblation& t) {
    w.key(name);
    w.raw("{");
    w.field("threshold_fluence_j_cm2", t.threshold_fluence_j_cm2);
    w.key("penetration_depth_mm");
    w.number(t.penetration_depth_mm);
    w.raw("},");
}

// ---- reading ----
using nlohmann::json;

struct Reader {
    std::string error;

    bool fail(const std::string& where, const std::string& what) {
        if (error.empty()) error = "PATH.json: " + where + ": " + what;
        return false;
    }
    bool number(const json& j, const std::string& where, double& out) {
        if (!j.is_number()) return fail(where, "expected a number");
        out = j.get<double>();
        if (!std::isfinite(out)) return fail(where, "not finite");
        return true;
    }
    /// Reads obj[key] into out when present.
    bool optional_number(const json& obj, const char* key, const std::string& where, double& out) {
        const auto it = obj.find(key);
        if (it == obj.end()) return true;
        return number(*it, where + "." + key, out);
    }
    bool integer(const json& j, const std::string& where, long long lo, long long hi,
                 long long& out) {
        if (!j.is_number_integer() && !j.is_number_unsigned())
            return fail(where, "expected an integer");
        out = j.get<long long>();
        if (out < lo || out > hi)
            return fail(where, std::to_string(out) + " is outside [" + std::to_string(lo) + ", " +
                                   std::to_string(hi) + "]");
        return true;
    }
    bool point(const json& j, const std::string& where, Eigen::Vector3d& out) {
        if (!j.is_array() || j.size() != 3) return fail(where, "expected [x, y, z]");
        for (int a = 0; a < 3; ++a)
            if (!number(j[std::size_t(a)], where + "[" + std::to_string(a) + "]", out[a]))
                return false;
        return true;
    }
    bool tissue(const json& obj, const char* key, const std::string& where, TissueAblation& t) {
        const auto it = obj.find(key);
        if (it == obj.end()) return true;
        if (!it->is_object()) return fail(where + "." + key, "expected an object");
        const std::string at = where + "." + key;
        return optional_number(*it, "threshold_fluence_j_cm2", at, t.threshold_fluence_j_cm2) &&
               optional_number(*it, "penetration_depth_mm", at, t.penetration_depth_mm);
    }
};

}  // namespace

std::string path_to_json(const LaserPath& path) {
    const PathTotals totals = summarize_path(path);
    const LaserParameters& p = path.laser;
    Writer w;
    std::size_t points = 0;
    for (const PathLayer& l : path.layers)
        for (const PathPolyline& pl : l.polylines) points += pl.points.size();
    w.out.reserve(4096 + points * 34);
    w.raw("{\"format\":\"");
    w.raw(kFormat);
    w.raw("\",\"version\":");
    w.integer(kVersion);
    w.raw(",\"units\":\"mm\",\"frame\":\"scan\",\n\"parameters\":{");
    w.field("wavelength_nm", p.wavelength_nm);
    w.field("pulse_duration_ps", p.pulse_duration_ps);
    w.field("repetition_rate_khz", p.repetition_rate_khz);
    w.field("average_power_w", p.average_power_w);
    w.field("spot_diameter_mm", p.spot_diameter_mm);
    w.field("beam_quality_m2", p.beam_quality_m2);
    w.field("scan_speed_mm_s", p.scan_speed_mm_s);
    w.field("overlap", p.overlap);
    w.field("layer_step_mm", p.layer_step_mm);
    w.field("jump_speed_mm_s", p.jump_speed_mm_s);
    w.field("jump_delay_s", p.jump_delay_s);
    w.field("layer_change_s", p.layer_change_s);
    w.field("hatch_rotation_rad", p.hatch_rotation_rad);
    w.raw("\"material\":{");
    write_tissue(w, "enamel", path.material.enamel);
    write_tissue(w, "dentine", path.material.dentine);
    w.key("enamel_thickness_mm");
    w.number(path.material.enamel_thickness_mm);
    w.raw("}},\n");
    w.field("time_s", totals.time_s);
    w.field("length_mm", totals.length_mm);
    w.field("volume_mm3", path.volume_mm3);
    w.key("pulses");
    w.integer((long long)totals.pulses);
    w.raw(",");
    w.field("marking_time_s", totals.marking_time_s);
    w.field("jump_time_s", totals.jump_time_s);
    w.field("layer_change_time_s", totals.layer_change_time_s);
    w.field("jump_length_mm", totals.jump_length_mm);
    w.key("jumps");
    w.integer((long long)totals.jumps);
    w.raw(",");
    w.key("passes");
    w.integer((long long)totals.passes);
    w.raw(",");
    w.field("unreachable_mm3", path.unreachable_mm3);
    w.field("predicted_residual_mm3", path.predicted_residual_mm3);
    w.key("direction");
    w.point(path.direction);
    w.raw(",\n\"layers\":[");
    for (std::size_t l = 0; l < path.layers.size(); ++l) {
        const PathLayer& layer = path.layers[l];
        w.raw(l ? ",\n{" : "\n{");
        w.key("index");
        w.integer(layer.index);
        w.raw(",");
        w.key("focus");
        w.point(layer.focus);
        w.raw(",");
        w.key("direction");
        w.point(layer.direction);
        w.raw(",");
        w.key("passes");
        w.integer(layer.passes);
        w.raw(",");
        w.field("hatch_angle_rad", layer.hatch_angle_rad);
        w.field("mark_speed_mm_s", layer.mark_speed_mm_s);
        w.field("jump_speed_mm_s", layer.jump_speed_mm_s);
        w.raw("\"polylines\":[");
        for (std::size_t i = 0; i < layer.polylines.size(); ++i) {
            const PathPolyline& pl = layer.polylines[i];
            w.raw(i ? ",\n{\"laser\":" : "\n{\"laser\":");
            w.raw(pl.laser ? "true" : "false");
            if (pl.contour) w.raw(",\"contour\":true");
            w.raw(",\"passes\":[");
            w.integer(pl.first_pass);
            w.raw(",");
            w.integer(pl.last_pass);
            if (pl.pass_step != 1) {
                w.raw(",");
                w.integer(pl.pass_step);
            }
            w.raw("],\"points\":[");
            for (std::size_t q = 0; q < pl.points.size(); ++q) {
                if (q) w.raw(",");
                w.point(pl.points[q]);
            }
            w.raw("]}");
        }
        w.raw("]}");
    }
    w.raw("]}\n");
    return std::move(w.out);
}

Result<LaserPath> path_from_json(std::string_view text) {
    json doc;
    try {
        doc = json::parse(text.begin(), text.end());
    } catch (const json::exception& e) {  // parse_error, and out_of_range for a number too big
        return Error{ErrorCode::InvalidInput,
                     std::string("PATH.json: not valid JSON (") + e.what() + ")"};
    }
    Reader r;
    const auto bad = [&]() { return Error{ErrorCode::InvalidInput, r.error}; };
    if (!doc.is_object())
        return Error{ErrorCode::InvalidInput, "PATH.json: the top level is not an object"};
    if (const auto f = doc.find("format"); f != doc.end() && !(f->is_string() && *f == kFormat))
        return Error{ErrorCode::InvalidInput,
                     std::string("PATH.json: format is not \"") + kFormat + "\""};
    if (const auto v = doc.find("version"); v != doc.end()) {
        long long version = 0;
        if (!r.integer(*v, "version", 1, kVersion, version)) return bad();
    }
    LaserPath path;
    if (const auto it = doc.find("parameters"); it != doc.end()) {
        if (!it->is_object())
            return Error{ErrorCode::InvalidInput, "PATH.json: parameters: expected an object"};
        const json& pj = *it;
        LaserParameters& p = path.laser;
        const std::string at = "parameters";
        const bool ok = r.optional_number(pj, "wavelength_nm", at, p.wavelength_nm) &&
                        r.optional_number(pj, "pulse_duration_ps", at, p.pulse_duration_ps) &&
                        r.optional_number(pj, "repetition_rate_khz", at, p.repetition_rate_khz) &&
                        r.optional_number(pj, "average_power_w", at, p.average_power_w) &&
                        r.optional_number(pj, "spot_diameter_mm", at, p.spot_diameter_mm) &&
                        r.optional_number(pj, "beam_quality_m2", at, p.beam_quality_m2) &&
                        r.optional_number(pj, "scan_speed_mm_s", at, p.scan_speed_mm_s) &&
                        r.optional_number(pj, "overlap", at, p.overlap) &&
                        r.optional_number(pj, "layer_step_mm", at, p.layer_step_mm) &&
                        r.optional_number(pj, "jump_speed_mm_s", at, p.jump_speed_mm_s) &&
                        r.optional_number(pj, "jump_delay_s", at, p.jump_delay_s) &&
                        r.optional_number(pj, "layer_change_s", at, p.layer_change_s) &&
                        r.optional_number(pj, "hatch_rotation_rad", at, p.hatch_rotation_rad);
        if (!ok) return bad();
        if (const auto m = pj.find("material"); m != pj.end()) {
            if (!m->is_object())
                return Error{ErrorCode::InvalidInput,
                             "PATH.json: parameters.material: expected an object"};
            const std::string mat = "parameters.material";
            if (!r.tissue(*m, "enamel", mat, path.material.enamel) ||
                !r.tissue(*m, "dentine", mat, path.material.dentine) ||
                !r.optional_number(*m, "enamel_thickness_mm", mat,
                                   path.material.enamel_thickness_mm))
                return bad();
        }
    }
    if (!r.optional_number(doc, "volume_mm3", "", path.volume_mm3) ||
        !r.optional_number(doc, "unreachable_mm3", "", path.unreachable_mm3) ||
        !r.optional_number(doc, "predicted_residual_mm3", "", path.predicted_residual_mm3))
        return bad();
    const auto layers = doc.find("layers");
    if (layers == doc.end() || !layers->is_array())
        return Error{ErrorCode::InvalidInput, "PATH.json: \"layers\" is missing or not an array"};
    bool have_direction = false;
    if (const auto d = doc.find("direction"); d != doc.end()) {
        if (!r.point(*d, "direction", path.direction)) return bad();
        have_direction = true;
    }
    path.layers.reserve(layers->size());
    for (std::size_t l = 0; l < layers->size(); ++l) {
        const json& lj = (*layers)[l];
        const std::string at = "layers[" + std::to_string(l) + "]";
        if (!lj.is_object())
            return Error{ErrorCode::InvalidInput, "PATH.json: " + at + ": expected an object"};
        PathLayer layer;
        layer.index = int(l);
        layer.mark_speed_mm_s = path.laser.scan_speed_mm_s;
        layer.jump_speed_mm_s = path.laser.jump_speed_mm_s;
        long long v = 0;
        if (const auto it = lj.find("index"); it != lj.end()) {
            if (!r.integer(*it, at + ".index", 0, 10000000, v)) return bad();
            layer.index = int(v);
        }
        const auto focus = lj.find("focus");
        if (focus == lj.end())
            return Error{ErrorCode::InvalidInput, "PATH.json: " + at + ": \"focus\" is missing"};
        if (!r.point(*focus, at + ".focus", layer.focus)) return bad();
        const auto dir = lj.find("direction");
        if (dir == lj.end())
            return Error{ErrorCode::InvalidInput,
                         "PATH.json: " + at + ": \"direction\" is missing"};
        if (!r.point(*dir, at + ".direction", layer.direction)) return bad();
        const double norm = layer.direction.norm();
        if (!(norm > 1e-9))
            return Error{ErrorCode::InvalidInput, "PATH.json: " + at + ".direction: zero vector"};
        layer.direction /= norm;
        if (!have_direction) {
            path.direction = layer.direction;
            have_direction = true;
        }
        if (const auto it = lj.find("passes"); it != lj.end()) {
            if (!r.integer(*it, at + ".passes", 1, 100000, v)) return bad();
            layer.passes = int(v);
        }
        if (!r.optional_number(lj, "hatch_angle_rad", at, layer.hatch_angle_rad) ||
            !r.optional_number(lj, "mark_speed_mm_s", at, layer.mark_speed_mm_s) ||
            !r.optional_number(lj, "jump_speed_mm_s", at, layer.jump_speed_mm_s))
            return bad();
        const auto pls = lj.find("polylines");
        if (pls == lj.end() || !pls->is_array())
            return Error{ErrorCode::InvalidInput,
                         "PATH.json: " + at + ": \"polylines\" is missing or not an array"};
        layer.polylines.reserve(pls->size());
        for (std::size_t i = 0; i < pls->size(); ++i) {
            const json& pj = (*pls)[i];
            const std::string pat = at + ".polylines[" + std::to_string(i) + "]";
            if (!pj.is_object())
                return Error{ErrorCode::InvalidInput, "PATH.json: " + pat + ": expected an object"};
            PathPolyline pl;
            pl.first_pass = 1;
            pl.last_pass = layer.passes;
            if (const auto it = pj.find("laser"); it != pj.end()) {
                if (!it->is_boolean())
                    return Error{ErrorCode::InvalidInput,
                                 "PATH.json: " + pat + ".laser: expected true or false"};
                pl.laser = it->get<bool>();
            }
            if (const auto it = pj.find("contour"); it != pj.end()) {
                if (!it->is_boolean())
                    return Error{ErrorCode::InvalidInput,
                                 "PATH.json: " + pat + ".contour: expected true or false"};
                pl.contour = it->get<bool>();
            }
            if (const auto it = pj.find("passes"); it != pj.end()) {
                long long a = 0, b = 0, st = 1;
                if (!it->is_array() || (it->size() != 2 && it->size() != 3))
                    return Error{ErrorCode::InvalidInput,
                                 "PATH.json: " + pat +
                                     ".passes: expected [first, last] or [first, last, step]"};
                if (!r.integer((*it)[0], pat + ".passes[0]", 1, layer.passes, a) ||
                    !r.integer((*it)[1], pat + ".passes[1]", a, layer.passes, b))
                    return bad();
                if (it->size() == 3 &&
                    !r.integer((*it)[2], pat + ".passes[2]", 1, layer.passes, st))
                    return bad();
                pl.first_pass = int(a);
                pl.last_pass = int(b);
                pl.pass_step = int(st);
            }
            const auto pts = pj.find("points");
            if (pts == pj.end() || !pts->is_array())
                return Error{ErrorCode::InvalidInput,
                             "PATH.json: " + pat + ": \"points\" is missing or not an array"};
            pl.points.resize(pts->size());
            for (std::size_t q = 0; q < pts->size(); ++q)
                if (!r.point((*pts)[q], pat + ".points[" + std::to_string(q) + "]", pl.points[q]))
                    return bad();
            layer.polylines.push_back(std::move(pl));
        }
        path.layers.push_back(std::move(layer));
    }
    if (const double n = path.direction.norm(); n > 1e-9) path.direction /= n;
    if (auto ok = validate_path(path); !ok) return ok.error();
    path.totals = summarize_path(path);
    return path;
}

Result<LaserPath> read_path_file(const std::filesystem::path& file) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
        return Error{ErrorCode::Io, "cannot open '" + file.string() + "': no such file"};
    const auto size = std::filesystem::file_size(file, ec);
    if (ec) return Error{ErrorCode::Io, "cannot read '" + file.string() + "': " + ec.message()};
    if (size > kMaxPathFileBytes)
        return Error{ErrorCode::InvalidInput, "'" + file.string() + "' is " +
                                                  std::to_string(size >> 20) +
                                                  " MiB, over the 1024 MiB limit of a PATH.json"};
    std::ifstream in(file, std::ios::binary);
    std::string text(size, '\0');
    if (!in || !in.read(text.data(), std::streamsize(size)))
        return Error{ErrorCode::Io, "cannot read '" + file.string() + "'"};
    auto path = path_from_json(text);
    if (!path) return Error{path.error().code, file.string() + ": " + path.error().message};
    return path;
}

}  // namespace crownprep::geo
