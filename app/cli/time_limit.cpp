#include "app/cli/time_limit.h"

#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "app/cli/args.h"
#include "geometry/io/in_flight_writes.h"

namespace crownprep::cli {

double default_time_limit_s(const std::string& command) {
    if (command == "gui" || command.empty()) return 0.0;
    if (command == "study") return 3600.0;
    return 600.0;
}

geo::Result<double> take_time_limit(Args& args, const std::string& command) {
    std::optional<std::string> text;
    std::string source = "--time-limit";
    for (std::size_t i = 0; i < args.size(); ++i) {
        if (args[i] != "--time-limit") continue;
        if (i + 1 >= args.size())
            return geo::make_error(geo::ErrorCode::InvalidInput,
                                   "--time-limit needs a value in seconds (0 = no limit)");
        text = args[i + 1];
        args.erase(args.begin() + std::ptrdiff_t(i), args.begin() + std::ptrdiff_t(i) + 2);
        break;
    }
    if (!text) {
        if (const char* env = std::getenv("CROWNPREP_TIME_LIMIT"); env && *env) {
            text = env;
            source = "CROWNPREP_TIME_LIMIT";
        }
    }
    if (!text) return default_time_limit_s(command);
    return parse_number(*text, source + " (seconds, 0 = no limit)", 0.0, 1e6);
}

namespace {

std::string seconds_text(double s) {
    std::ostringstream out;
    out << s;
    return out.str();
}

}  // namespace

TimeLimit::TimeLimit(double seconds, std::string command) {
    if (!(seconds > 0)) return;
    watchdog_ = std::thread([this, seconds, command = std::move(command)] {
        std::unique_lock lock(mutex_);
        const auto deadline = std::chrono::steady_clock::now() +
                              std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                  std::chrono::duration<double>(seconds));
        if (done_cv_.wait_until(lock, deadline, [this] { return done_; })) return;
        // Past the limit: no rename is half done while the lock is held, and what is being
        // written goes. The lock is never released: the process ends here.
        [[maybe_unused]] auto placing = geo::lock_placement();
        const std::size_t removed = geo::remove_in_flight_paths();
        std::fprintf(stderr,
                     "crownprep %s: stopped after %s s, its time limit (--time-limit SECONDS or "
                     "CROWNPREP_TIME_LIMIT; 0 = none); %s, the files that were there are "
                     "unchanged\n",
                     command.c_str(), seconds_text(seconds).c_str(),
                     removed ? "the outputs in progress were removed" : "no output was written");
        std::fflush(stderr);
        std::_Exit(kExitTimeLimit);
    });
}

TimeLimit::~TimeLimit() {
    if (!watchdog_.joinable()) return;
    {
        const std::lock_guard lock(mutex_);
        done_ = true;
    }
    done_cv_.notify_all();
    watchdog_.join();
}

}  // namespace crownprep::cli
