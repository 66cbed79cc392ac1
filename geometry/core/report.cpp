#include "geometry/core/report.h"

#include <algorithm>

namespace crownprep::geo {

void Report::warn(std::string message) {
    if (std::find(warnings.begin(), warnings.end(), message) == warnings.end())
        warnings.push_back(std::move(message));
}

void Report::merge(const Report& other) {
    for (const auto& w : other.warnings) warn(w);
}

}  // namespace crownprep::geo
