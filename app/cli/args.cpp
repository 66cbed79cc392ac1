#include "app/cli/args.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace crownprep::cli {

std::optional<std::string> ParsedArgs::get(const std::string& name) const {
    auto it = options.find(name);
    if (it == options.end()) return std::nullopt;
    return it->second;
}

geo::Result<ParsedArgs> parse_args(const Args& args, const std::set<std::string>& with_value,
                                   const std::set<std::string>& flags) {
    ParsedArgs out;
    for (std::size_t i = 0; i < args.size(); ++i) {
        const std::string& a = args[i];
        if (a.size() > 2 && a.rfind("--", 0) == 0) {
            std::string key = a, value;
            const auto eq = a.find('=');
            const bool inline_value = eq != std::string::npos;
            if (inline_value) {
                key = a.substr(0, eq);
                value = a.substr(eq + 1);
            }
            if (with_value.count(key)) {
                if (!inline_value) {
                    if (i + 1 >= args.size())
                        return geo::Error{geo::ErrorCode::InvalidInput,
                                          "option " + key + " needs a value"};
                    value = args[++i];
                }
                out.options[key] = value;
            } else if (flags.count(key) && !inline_value) {
                out.flags.insert(key);
            } else {
                return geo::Error{geo::ErrorCode::InvalidInput, "unknown option " + key};
            }
        } else if (a == "-h") {
            out.flags.insert("--help");
        } else {
            out.positional.push_back(a);
        }
    }
    return out;
}

geo::Result<std::array<double, 3>> parse_xyz(const std::string& text, const std::string& what) {
    std::array<double, 3> v{};
    std::stringstream s(text);
    std::string part;
    int n = 0;
    while (std::getline(s, part, ',')) {
        if (n >= 3) break;
        char* end = nullptr;
        errno = 0;
        v[n] = std::strtod(part.c_str(), &end);
        if (part.empty() || end == part.c_str() || *end != '\0' || errno || !std::isfinite(v[n]))
            return geo::Error{geo::ErrorCode::InvalidInput,
                              what + ": '" + text + "' is not a point x,y,z in mm"};
        ++n;
    }
    if (n != 3 || s.rdbuf()->in_avail() > 0)
        return geo::Error{geo::ErrorCode::InvalidInput,
                          what + ": '" + text + "' is not a point x,y,z in mm"};
    return v;
}

geo::Result<unsigned long long> parse_count(const std::string& text, const std::string& what) {
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
    if (text.empty() || text[0] == '-' || *end != '\0' || errno)
        return geo::Error{geo::ErrorCode::InvalidInput,
                          what + ": '" + text + "' is not a non-negative integer"};
    return v;
}

int fail(const std::string& command, const std::string& message, int code) {
    std::fprintf(stderr, "crownprep %s: %s\n", command.c_str(), message.c_str());
    return code;
}

int exit_code_for(const geo::Error& e) {
    switch (e.code) {
        case geo::ErrorCode::Io:
        case geo::ErrorCode::InvalidInput:
        case geo::ErrorCode::Unsupported:
        case geo::ErrorCode::NotFound:
            return kExitBadInput;
        default:
            return kExitFailure;
    }
}

int fail(const std::string& command, const geo::Error& e) {
    return fail(command, e.message, exit_code_for(e));
}

namespace {

std::filesystem::path canonical_or_absolute(const std::filesystem::path& p) {
    std::error_code ec;
    auto c = std::filesystem::weakly_canonical(p, ec);
    if (ec) c = std::filesystem::absolute(p, ec).lexically_normal();
    return c;
}

bool is_inside(const std::filesystem::path& p, const std::filesystem::path& dir) {
    auto pi = p.begin();
    for (auto di = dir.begin(); di != dir.end(); ++di, ++pi) {
        if (di->empty()) continue;
        if (pi == p.end() || *pi != *di) return false;
    }
    return true;
}

}  // namespace

geo::Result<void> check_output(
    const std::string& out_flag, const std::filesystem::path& out,
    const std::vector<std::pair<std::string, std::filesystem::path>>& inputs) {
    namespace fs = std::filesystem;
    const fs::path o = canonical_or_absolute(out);
    std::error_code ec;
    for (const auto& [flag, path] : inputs) {
        if (path.empty()) continue;
        const fs::path i = canonical_or_absolute(path);
        const bool same = o == i || (fs::exists(out, ec) && fs::exists(path, ec) &&
                                     fs::equivalent(out, path, ec));
        if (same)
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   out_flag + " '" + out.string() + "' is the input " + flag +
                                       ": it would be overwritten; write to another file");
        if (fs::is_directory(i, ec) && is_inside(o, i))
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   out_flag + " '" + out.string() + "' lies inside the input " +
                                       flag + " folder '" + path.string() +
                                       "'; write somewhere else");
    }
    return {};
}

geo::Result<void> check_outputs(
    const std::vector<std::pair<std::string, std::filesystem::path>>& outputs,
    const std::vector<std::pair<std::string, std::filesystem::path>>& inputs) {
    namespace fs = std::filesystem;
    for (std::size_t k = 0; k < outputs.size(); ++k) {
        const auto& [flag, path] = outputs[k];
        if (path.empty()) continue;
        if (auto ok = check_output(flag, path, inputs); !ok) return ok;
        // Said now, not after a long computation.
        std::error_code ec;
        const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
        if (!fs::is_directory(dir, ec))
            return geo::make_error(geo::ErrorCode::Io, flag + " '" + path.string() +
                                                           "': the folder '" + dir.string() +
                                                           "' does not exist");
        if (fs::is_directory(path, ec))
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   flag + " '" + path.string() + "' is a folder; give a file name");
        const fs::path o = canonical_or_absolute(path);
        for (std::size_t m = 0; m < k; ++m) {
            const auto& [other_flag, other] = outputs[m];
            if (!other.empty() && canonical_or_absolute(other) == o)
                return geo::make_error(geo::ErrorCode::InvalidInput,
                                       flag + " '" + path.string() + "' is also " + other_flag +
                                           ": give each output its own file");
        }
    }
    return {};
}

geo::Result<void> check_output_folder(
    const std::string& out_flag, const std::filesystem::path& out,
    const std::vector<std::pair<std::string, std::filesystem::path>>& inputs) {
    if (auto ok = check_output(out_flag, out, inputs); !ok) return ok;
    const std::filesystem::path o = canonical_or_absolute(out);
    for (const auto& [flag, path] : inputs) {
        if (path.empty()) continue;
        if (is_inside(canonical_or_absolute(path), o))
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   out_flag + " '" + out.string() + "' holds the input " + flag +
                                       " '" + path.string() +
                                       "': writing the results there could replace it; choose "
                                       "another folder");
    }
    return {};
}

std::string unreadable_hint(const std::filesystem::path& file) {
    std::string ext = file.extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (ext == ".zip" || ext == ".gz" || ext == ".tgz" || ext == ".7z" || ext == ".rar" ||
        ext == ".tar")
        return "; it is an archive: unpack it and give the folder (or the file) inside";
    if (ext == ".h5" || ext == ".hdf5")
        return "; it is HDF5 (e.g. tomographic projections): reconstruct the volume first and save "
               "it as NRRD or NIfTI";
    if (ext == ".dcm" || ext == ".dicom" || ext == ".ima")
        return "; named like DICOM, but without the DICOM header ('DICM' at byte 128, file meta) "
               "or with none that could be read: export it again as standard DICOM (Part 10)";
    return "";
}

geo::Result<double> parse_number(const std::string& text, const std::string& what, double lo,
                                 double hi) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || errno || !(v >= lo && v <= hi)) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "%s must be a number in [%g, %g], got '%s'", what.c_str(),
                      lo, hi, text.c_str());
        return geo::make_error(geo::ErrorCode::InvalidInput, buf);
    }
    return v;
}

geo::Result<std::vector<Eigen::Vector3d>> parse_points(const std::string& text,
                                                       const std::string& what) {
    std::vector<Eigen::Vector3d> pts;
    std::stringstream ss(text);
    std::string item;
    int k = 0;
    while (std::getline(ss, item, ';')) {
        ++k;
        if (item.find_first_not_of(" \t") == std::string::npos) continue;
        auto p = parse_xyz(item, what + " point " + std::to_string(k));
        if (!p) return p.error();
        pts.emplace_back((*p)[0], (*p)[1], (*p)[2]);
    }
    return pts;
}

}  // namespace crownprep::cli
