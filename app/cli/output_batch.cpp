#include "app/cli/output_batch.h"

#include <algorithm>
#include <atomic>
#include <string>
#include <system_error>

#include <unistd.h>

namespace crownprep::cli {
namespace fs = std::filesystem;

OutputBatch::~OutputBatch() {
    discard();
}

void OutputBatch::discard() {
    std::error_code ec;
    for (const auto& d : staging_dirs_) fs::remove_all(d, ec);
    staging_dirs_.clear();
    in_flight_.clear();
    entries_.clear();
}

geo::Result<fs::path> OutputBatch::stage(const fs::path& target) {
    std::error_code ec;
    const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
    if (!fs::is_directory(dir, ec))
        return geo::make_error(
            geo::ErrorCode::Io,
            "cannot write '" + target.string() + "': folder '" + dir.string() + "' does not exist");
    // One staging folder per target folder and batch: the pid and a counter keep parallel runs
    // (and two batches of one process) apart.
    static std::atomic<unsigned> counter{0};
    fs::path staging;
    for (const auto& d : staging_dirs_)
        if (d.parent_path() == dir) staging = d;
    if (staging.empty()) {
        staging = dir / (".crownprep-partial-" + std::to_string(::getpid()) + "-" +
                         std::to_string(counter++));
        in_flight_.push_back(std::make_unique<geo::InFlightPath>(staging));
        fs::remove_all(staging, ec);
        if (!fs::create_directory(staging, ec) || ec)
            return geo::make_error(geo::ErrorCode::Io, "cannot create the staging folder '" +
                                                           staging.string() + "': " + ec.message());
        staging_dirs_.push_back(staging);
    }
    const fs::path staged = staging / target.filename();
    entries_.push_back({staged, target});
    return staged;
}

geo::Result<void> OutputBatch::write(
    const fs::path& target, const std::function<geo::Result<void>(const fs::path&)>& writer) {
    auto staged = stage(target);
    if (!staged) return staged.error();
    auto written = writer(*staged);
    if (written) return written;
    // The writers name the file they were given: say the user's name instead.
    geo::Error e = written.error();
    const std::string from = staged->string(), to = target.string();
    for (std::size_t at = e.message.find(from); at != std::string::npos;
         at = e.message.find(from, at + to.size()))
        e.message.replace(at, from.size(), to);
    return e;
}

geo::Result<void> OutputBatch::commit() {
    // All the renames or none: a stop waits for the whole set.
    const auto placing = geo::lock_placement();
    std::error_code ec;
    for (const auto& e : entries_) {
        if (!fs::exists(e.staged, ec)) continue;  // an optional output that was not written
        fs::rename(e.staged, e.target, ec);
        if (ec) {
            const std::string message =
                "cannot move the output into '" + e.target.string() + "': " + ec.message();
            discard();
            return geo::make_error(geo::ErrorCode::Io, message);
        }
    }
    discard();
    return {};
}

}  // namespace crownprep::cli
