#pragma once
// The time limit of a headless command: no input makes a command run longer than its bound.
// A watchdog thread waits for the command; past the limit it takes the placement lock (a batch
// of renames finishes first), removes every write in flight (geometry/io/in_flight_writes.h),
// says so on stderr and ends the process with kExitTimeLimit. Outputs are written atomically,
// so a stopped command leaves the files that were there before, untouched, and nothing else.

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>

#include "app/cli/commands.h"
#include "geometry/core/result.h"

namespace crownprep::cli {

/// The bound of `command` when neither --time-limit nor CROWNPREP_TIME_LIMIT gives one, in
/// seconds: 600 for every headless command, 3600 for `study` (a whole accuracy study), 0 (none)
/// for the window.
double default_time_limit_s(const std::string& command);

/// Takes `--time-limit SECONDS` out of `args` (any position; 0 = no limit), else reads
/// CROWNPREP_TIME_LIMIT, else default_time_limit_s(command). Errors: InvalidInput (not a number
/// in [0, 1e6], or the option without its value).
[[nodiscard]] geo::Result<double> take_time_limit(Args& args, const std::string& command);

/// Stops the process if it lives past `seconds` (0: never). Destroy it when the command
/// returns: that ends the watchdog.
class TimeLimit {
  public:
    TimeLimit(double seconds, std::string command);
    ~TimeLimit();
    TimeLimit(const TimeLimit&) = delete;
    TimeLimit& operator=(const TimeLimit&) = delete;

  private:
    std::mutex mutex_;
    std::condition_variable done_cv_;
    bool done_ = false;
    std::thread watchdog_;
};

}  // namespace crownprep::cli
