#include "app/cli/args.h"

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
                        return geo::Error{geo::ErrorCode::InvalidInput, "option " + key + " needs a value"};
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
        return geo::Error{geo::ErrorCode::InvalidInput, what + ": '" + text + "' is not a point x,y,z in mm"};
    return v;
}

geo::Result<unsigned long long> parse_count(const std::string& text, const std::string& what) {
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
    if (text.empty() || text[0] == '-' || *end != '\0' || errno)
        return geo::Error{geo::ErrorCode::InvalidInput, what + ": '" + text + "' is not a non-negative integer"};
    return v;
}

int fail(const std::string& command, const std::string& message, int code) {
    std::fprintf(stderr, "crownprep %s: %s\n", command.c_str(), message.c_str());
    return code;
}

}  // namespace crownprep::cli
