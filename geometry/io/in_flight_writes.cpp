#include "geometry/io/in_flight_writes.h"

#include <algorithm>
#include <system_error>
#include <vector>

namespace crownprep::geo {
namespace {

// Lock order: placement before registry (remove_in_flight_paths runs under both).
std::mutex& placement_mutex() {
    static std::mutex m;
    return m;
}

struct Registry {
    std::mutex mutex;
    std::vector<std::filesystem::path> paths;  // a few at a time: a vector is enough
};

Registry& registry() {
    static Registry r;
    return r;
}

}  // namespace

InFlightPath::InFlightPath(std::filesystem::path path) : path_(std::move(path)) {
    Registry& r = registry();
    const std::lock_guard lock(r.mutex);
    r.paths.push_back(path_);
}

InFlightPath::~InFlightPath() {
    Registry& r = registry();
    const std::lock_guard lock(r.mutex);
    if (auto it = std::find(r.paths.begin(), r.paths.end(), path_); it != r.paths.end())
        r.paths.erase(it);
}

std::unique_lock<std::mutex> lock_placement() {
    return std::unique_lock(placement_mutex());
}

std::size_t remove_in_flight_paths() {
    Registry& r = registry();
    const std::lock_guard lock(r.mutex);
    for (const auto& p : r.paths) {
        std::error_code ec;
        std::filesystem::remove_all(p, ec);
    }
    return r.paths.size();
}

}  // namespace crownprep::geo
