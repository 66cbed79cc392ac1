#include "geometry/laser/path_json.h"

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <system_error>
#include <vector>

#include "geometry/io/json_reader.h"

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

/// LaserParameters' fields as PATH.json names them, in the order they are written (and read).
constexpr std::pair<const char*, double LaserParameters::*> kParameterFields[] = {
    {"wavelength_nm", &LaserParameters::wavelength_nm},
    {"pulse_duration_ps", &LaserParameters::pulse_duration_ps},
    {"repetition_rate_khz", &LaserParameters::repetition_rate_khz},
    {"average_power_w", &LaserParameters::average_power_w},
    {"spot_diameter_mm", &LaserParameters::spot_diameter_mm},
    {"beam_quality_m2", &LaserParameters::beam_quality_m2},
    {"scan_speed_mm_s", &LaserParameters::scan_speed_mm_s},
    {"overlap", &LaserParameters::overlap},
    {"layer_step_mm", &LaserParameters::layer_step_mm},
    {"jump_speed_mm_s", &LaserParameters::jump_speed_mm_s},
    {"jump_delay_s", &LaserParameters::jump_delay_s},
    {"layer_change_s", &LaserParameters::layer_change_s},
    {"hatch_rotation_rad", &LaserParameters::hatch_rotation_rad}};

void write_tissue(Writer& w, std::string_view name, const TissueAblation& t) {
    w.key(name);
    w.raw("{");
    w.field("threshold_fluence_j_cm2", t.threshold_fluence_j_cm2);
    w.key("penetration_depth_mm");
    w.number(t.penetration_depth_mm);
    w.raw("},");
}

// ---- reading: a pull reader (JsonReader), so a 10^6-polyline path builds no DOM either ----
// Members may come in any order: what depends on another member (a layer's default speeds on the
// parameters, a polyline's passes on its layer's) is settled once both are read. A place is
// spelled out ("layers[3].polylines[5].points[2]") only for an error.
class PathReader {
  public:
    explicit PathReader(std::string_view text) : in_(text) {}

    Result<LaserPath> read() {
        LaserPath path;
        if (!read_document(path)) return Error{ErrorCode::InvalidInput, error_};
        if (!have_direction_ && !path.layers.empty())
            path.direction = path.layers.front().direction;
        if (const double n = path.direction.norm(); n > 1e-9) path.direction /= n;
        for (PathLayer& layer : path.layers) {
            if (std::isnan(layer.mark_speed_mm_s))
                layer.mark_speed_mm_s = path.laser.scan_speed_mm_s;
            if (std::isnan(layer.jump_speed_mm_s))
                layer.jump_speed_mm_s = path.laser.jump_speed_mm_s;
        }
        if (auto ok = validate_path(path); !ok) return ok.error();
        path.totals = summarize_path(path);
        return path;
    }

  private:
    using Kind = JsonReader::Kind;
    static constexpr long long kMaxPasses = 100000;

    bool fail(const std::string& where, std::string_view what) {
        if (error_.empty()) {
            error_ = "PATH.json: ";
            if (!where.empty()) error_ += where + ": ";
            error_.append(what);
        }
        return false;
    }
    bool not_json(const std::string& where) {
        return fail(where, "not valid JSON (" + in_.error() + ")");
    }
    /// Whether the next value is of kind `k`; else a failure at where() saying `what`.
    template <class Where>
    bool is(Kind k, const Where& where, std::string_view what) {
        const Kind got = in_.peek();
        if (got == k) return true;
        return got == Kind::Invalid ? not_json(where()) : fail(where(), what);
    }
    /// Calls on_member(key) for each member of the object at where(); on_member reads the value.
    template <class Where, class OnMember>
    bool object(const Where& where, std::string_view what, OnMember&& on_member) {
        if (!is(Kind::Object, where, what)) return false;
        in_.begin_object();
        std::string_view key;
        while (in_.next_key(key))
            if (!on_member(key)) return false;
        return in_.ok() || not_json(where());
    }
    /// Calls on_element(index) for each element of the array at where().
    template <class Where, class OnElement>
    bool array(const Where& where, std::string_view what, OnElement&& on_element) {
        if (!is(Kind::Array, where, what)) return false;
        in_.begin_array();
        for (std::size_t i = 0; in_.next_element(); ++i)
            if (!on_element(i)) return false;
        return in_.ok() || not_json(where());
    }
    bool skip(const std::string& where) { return in_.skip_value() || not_json(where); }
    template <class Where>
    bool number(const Where& where, double& out) {
        if (!is(Kind::Number, where, "expected a number")) return false;
        return in_.read_number(out) || not_json(where());
    }
    template <class Where>
    bool integer(const Where& where, long long lo, long long hi, long long& out) {
        if (!is(Kind::Number, where, "expected an integer")) return false;
        double v = 0;
        bool integral = false;
        if (!in_.read_number(v, &integral)) return not_json(where());
        if (!integral) return fail(where(), "expected an integer");
        if (v < double(lo) || v > double(hi)) {
            char buf[32];
            const auto r = std::to_chars(buf, buf + sizeof buf, v);
            return fail(where(), std::string(buf, r.ptr) + " is outside [" + std::to_string(lo) +
                                     ", " + std::to_string(hi) + "]");
        }
        out = static_cast<long long>(v);
        return true;
    }
    template <class Where>
    bool boolean(const Where& where, bool& out) {
        if (!is(Kind::Bool, where, "expected true or false")) return false;
        return in_.read_bool(out) || not_json(where());
    }
    template <class Where>
    bool point(const Where& where, Eigen::Vector3d& out) {
        int n = 0;
        return array(where, "expected [x, y, z]",
                     [&](std::size_t a) {
                         if (a >= 3) return fail(where(), "expected [x, y, z]");
                         ++n;
                         return number([&] { return where() + "[" + std::to_string(a) + "]"; },
                                       out[int(a)]);
                     }) &&
               (n == 3 || fail(where(), "expected [x, y, z]"));
    }
    /// obj.key's place, for a member of an object at `at`.
    static std::string member(const std::string& at, std::string_view key) {
        return at.empty() ? std::string(key) : at + "." + std::string(key);
    }

    bool read_document(LaserPath& path) {
        const auto top = [] { return std::string(); };
        if (in_.peek() == Kind::Invalid) return not_json("");
        if (in_.peek() != Kind::Object) return fail("", "the top level is not an object");
        bool have_layers = false;
        const bool ok = object(top, "", [&](std::string_view key) {
            if (key == "format") {
                std::string format;  // stays empty for a value that is not a string
                const Kind k = in_.peek();
                if (k == Kind::Invalid || (k == Kind::String && !in_.read_string(format)))
                    return not_json("format");
                return format == kFormat ||
                       fail("", std::string("format is not \"") + kFormat + "\"");
            }
            if (key == "version") {
                long long version = 0;
                return integer([] { return std::string("version"); }, 1, kVersion, version);
            }
            if (key == "parameters") return parameters(path);
            if (key == "volume_mm3")
                return number([] { return std::string("volume_mm3"); }, path.volume_mm3);
            if (key == "unreachable_mm3")
                return number([] { return std::string("unreachable_mm3"); }, path.unreachable_mm3);
            if (key == "predicted_residual_mm3")
                return number([] { return std::string("predicted_residual_mm3"); },
                              path.predicted_residual_mm3);
            if (key == "finishing_starts") {
                path.finishing_starts.clear();
                return array(
                    [] { return std::string("finishing_starts"); },
                    "\"finishing_starts\" is not an array",
                    [&](std::size_t k) {
                        long long start = 0;
                        if (!integer([k] { return "finishing_starts[" + std::to_string(k) + "]"; },
                                     1, 100000000, start))
                            return false;
                        path.finishing_starts.push_back(int(start));
                        return true;
                    });
            }
            if (key == "direction") {
                have_direction_ = true;
                return point([] { return std::string("direction"); }, path.direction);
            }
            if (key == "layers") {
                have_layers = true;
                path.layers.clear();  // a repeated member: the last one counts
                return array([] { return std::string("layers"); }, "\"layers\" is not an array",
                             [&](std::size_t l) {
                                 path.layers.emplace_back();
                                 return layer(l, path.layers.back());
                             });
            }
            return skip(std::string(key));
        });
        if (!ok) return false;
        if (!in_.end()) return not_json("");
        if (!have_layers) return fail("", "\"layers\" is missing");
        return true;
    }

    bool parameters(LaserPath& path) {
        const auto at = [] { return std::string("parameters"); };
        return object(at, "expected an object", [&](std::string_view key) {
            const std::string where = member("parameters", key);
            for (const auto& [name, field] : kParameterFields)
                if (key == name) return number([&] { return where; }, path.laser.*field);
            if (key == "material") return material(path.material);
            return skip(where);
        });
    }

    bool material(MaterialModel& m) {
        const std::string at = "parameters.material";
        return object([&] { return at; }, "expected an object",
                      [&](std::string_view key) {
                          const std::string where = member(at, key);
                          if (key == "enamel") return tissue(where, m.enamel);
                          if (key == "dentine") return tissue(where, m.dentine);
                          if (key == "enamel_thickness_mm")
                              return number([&] { return where; }, m.enamel_thickness_mm);
                          return skip(where);
                      });
    }

    bool tissue(const std::string& at, TissueAblation& t) {
        return object([&] { return at; }, "expected an object",
                      [&](std::string_view key) {
                          const std::string where = member(at, key);
                          if (key == "threshold_fluence_j_cm2")
                              return number([&] { return where; }, t.threshold_fluence_j_cm2);
                          if (key == "penetration_depth_mm")
                              return number([&] { return where; }, t.penetration_depth_mm);
                          return skip(where);
                      });
    }

    bool layer(std::size_t l, PathLayer& layer) {
        const std::string at = "layers[" + std::to_string(l) + "]";
        const auto where = [&] { return at; };
        layer.index = int(l);
        // Unset until the end: they default to the parameters' speeds, which may come later.
        layer.mark_speed_mm_s = std::numeric_limits<double>::quiet_NaN();
        layer.jump_speed_mm_s = std::numeric_limits<double>::quiet_NaN();
        bool have_focus = false, have_direction = false, have_polylines = false;
        // Each polyline's passes as written, checked against the layer's once it is known.
        std::vector<std::array<long long, 3>> passes;
        const bool ok = object(where, "expected an object", [&](std::string_view key) {
            if (key == "index") {
                long long v = 0;
                if (!integer([&] { return at + ".index"; }, 0, 10000000, v)) return false;
                layer.index = int(v);
                return true;
            }
            if (key == "focus") {
                have_focus = true;
                return point([&] { return at + ".focus"; }, layer.focus);
            }
            if (key == "direction") {
                have_direction = true;
                return point([&] { return at + ".direction"; }, layer.direction);
            }
            if (key == "passes") {
                long long v = 0;
                if (!integer([&] { return at + ".passes"; }, 1, kMaxPasses, v)) return false;
                layer.passes = int(v);
                return true;
            }
            if (key == "hatch_angle_rad")
                return number([&] { return at + ".hatch_angle_rad"; }, layer.hatch_angle_rad);
            if (key == "mark_speed_mm_s")
                return number([&] { return at + ".mark_speed_mm_s"; }, layer.mark_speed_mm_s);
            if (key == "jump_speed_mm_s")
                return number([&] { return at + ".jump_speed_mm_s"; }, layer.jump_speed_mm_s);
            if (key == "polylines") {
                have_polylines = true;
                layer.polylines.clear();
                passes.clear();
                return array([&] { return at + ".polylines"; }, "\"polylines\" is not an array",
                             [&](std::size_t i) {
                                 layer.polylines.emplace_back();
                                 passes.push_back({0, 0, 1});
                                 return polyline(l, i, layer.polylines.back(), passes.back());
                             });
            }
            return skip(member(at, key));
        });
        if (!ok) return false;
        if (!have_focus) return fail(at, "\"focus\" is missing");
        if (!have_direction) return fail(at, "\"direction\" is missing");
        if (!have_polylines) return fail(at, "\"polylines\" is missing");
        const double norm = layer.direction.norm();
        if (!(norm > 1e-9)) return fail(at + ".direction", "zero vector");
        layer.direction /= norm;
        const long long last = layer.passes;
        for (std::size_t i = 0; i < layer.polylines.size(); ++i) {
            PathPolyline& pl = layer.polylines[i];
            const auto& [first, final_pass, step] = passes[i];
            if (first == 0) {  // no "passes": every pass of the layer
                pl.first_pass = 1;
                pl.last_pass = layer.passes;
                continue;
            }
            const auto range = [&](int k, long long v, long long lo, long long hi) {
                return (v >= lo && v <= hi) ||
                       fail(at + ".polylines[" + std::to_string(i) + "].passes[" +
                                std::to_string(k) + "]",
                            std::to_string(v) + " is outside [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "]");
            };
            if (!range(0, first, 1, last) || !range(1, final_pass, first, last) ||
                !range(2, step, 1, last))
                return false;
            pl.first_pass = int(first);
            pl.last_pass = int(final_pass);
            pl.pass_step = int(step);
        }
        return true;
    }

    bool polyline(std::size_t l, std::size_t i, PathPolyline& pl,
                  std::array<long long, 3>& passes) {
        const auto at = [&] {
            return "layers[" + std::to_string(l) + "].polylines[" + std::to_string(i) + "]";
        };
        bool have_points = false;
        const bool ok = object(at, "expected an object", [&](std::string_view key) {
            if (key == "laser") return boolean([&] { return at() + ".laser"; }, pl.laser);
            if (key == "contour") return boolean([&] { return at() + ".contour"; }, pl.contour);
            if (key == "passes") {
                const auto where = [&] { return at() + ".passes"; };
                constexpr const char* kShape = "expected [first, last] or [first, last, step]";
                int n = 0;
                passes = {0, 0, 1};
                return array(where, kShape,
                             [&](std::size_t k) {
                                 if (k >= 3) return fail(where(), kShape);
                                 ++n;
                                 return integer(
                                     [&] { return where() + "[" + std::to_string(k) + "]"; }, 1,
                                     kMaxPasses, passes[k]);
                             }) &&
                       (n >= 2 || fail(where(), kShape));
            }
            if (key == "points") {
                have_points = true;
                // Into a scratch list first, so each polyline's points take one allocation.
                points_.clear();
                const auto where = [&] { return at() + ".points"; };
                const bool read = array(where, "\"points\" is not an array", [&](std::size_t q) {
                    points_.emplace_back();
                    return point([&] { return where() + "[" + std::to_string(q) + "]"; },
                                 points_.back());
                });
                if (read) pl.points.assign(points_.begin(), points_.end());
                return read;
            }
            return skip(member(at(), key));
        });
        if (!ok) return false;
        return have_points || fail(at(), "\"points\" is missing");
    }

    JsonReader in_;
    std::string error_;
    bool have_direction_ = false;  ///< the job's direction was written (else the first layer's)
    std::vector<Eigen::Vector3d> points_;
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
    for (const auto& [name, field] : kParameterFields) w.field(name, p.*field);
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
    if (!path.finishing_starts.empty()) {
        w.key("finishing_starts");
        w.raw("[");
        for (std::size_t k = 0; k < path.finishing_starts.size(); ++k) {
            if (k) w.raw(",");
            w.integer(path.finishing_starts[k]);
        }
        w.raw("],");
    }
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
    return PathReader(text).read();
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
