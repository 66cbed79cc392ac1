#pragma once
// All of a command's output files, or none: each is written into a hidden staging folder beside
// its target and the whole set is moved into place only after every write succeeded. A command
// that fails half-way (the second write fails, an error after the first) leaves no output and
// the files that were there before untouched.

#include <filesystem>
#include <functional>
#include <memory>
#include <vector>

#include "geometry/core/result.h"
#include "geometry/io/in_flight_writes.h"

namespace crownprep::cli {

class OutputBatch {
  public:
    OutputBatch() = default;
    OutputBatch(const OutputBatch&) = delete;
    OutputBatch& operator=(const OutputBatch&) = delete;
    /// Removes whatever was staged and not committed.
    ~OutputBatch();

    /// The path to write `target` to now: the same file name (so the format by extension and a
    /// glTF's object name stay) in a staging folder beside `target` (same file system, so the
    /// final rename is atomic). Errors: Io (the target's folder is missing, the staging folder
    /// cannot be made).
    [[nodiscard]] geo::Result<std::filesystem::path> stage(const std::filesystem::path& target);

    /// stage(target), then `writer(staged path)`; an error names `target`, not the staged path.
    /// Errors: those of stage() and of `writer`.
    [[nodiscard]] geo::Result<void> write(
        const std::filesystem::path& target,
        const std::function<geo::Result<void>(const std::filesystem::path&)>& writer);

    /// Moves every staged file onto its target, in the order staged, and removes the staging
    /// folders. Errors: Io naming the target that could not be replaced (the ones before it are
    /// in place; the rest stay staged and are removed).
    [[nodiscard]] geo::Result<void> commit();

  private:
    struct Entry {
        std::filesystem::path staged, target;
    };
    std::vector<Entry> entries_;
    std::vector<std::filesystem::path> staging_dirs_;
    /// The staging folders, for a stop by the time limit (which removes them).
    std::vector<std::unique_ptr<geo::InFlightPath>> in_flight_;
    void discard();
};

}  // namespace crownprep::cli
