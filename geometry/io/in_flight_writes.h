#pragma once
// Writes in flight: the temporaries and staging folders being filled right now, and the lock
// their moves into place hold. A command stopped from another thread (the CLI's time limit)
// takes the lock, so a swap of several renames finishes first, then removes every path still
// registered: what it leaves is the old outputs or the new ones, whole, and no debris.

#include <filesystem>
#include <mutex>

namespace crownprep::geo {

/// Registers `path` (a temporary file or folder that becomes an output by a rename) for as long
/// as it lives. Register before creating the path, and keep the registration until the rename
/// (done under lock_placement()) has moved it away.
class InFlightPath {
  public:
    explicit InFlightPath(std::filesystem::path path);
    ~InFlightPath();
    InFlightPath(const InFlightPath&) = delete;
    InFlightPath& operator=(const InFlightPath&) = delete;

  private:
    std::filesystem::path path_;
};

/// The lock every move of an in-flight path into place holds (one rename, or the two or three
/// of a folder swap), so no stop falls between them.
[[nodiscard]] std::unique_lock<std::mutex> lock_placement();

/// Removes every registered path (files and folders; errors ignored) and returns how many were
/// registered. The caller holds lock_placement(), so no rename is half done.
std::size_t remove_in_flight_paths();

}  // namespace crownprep::geo
