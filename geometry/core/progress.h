#pragma once
// Progress: how a long operation reports how far it got and learns that the user cancelled.

#include <atomic>
#include <functional>
#include <string_view>

namespace crownprep::geo {

struct Progress {
    /// Called with a fraction in [0, 1] and a short phase label; may be empty. Called from the
    /// worker thread: the receiver must be thread-safe (the GUI stores it in an atomic).
    std::function<void(double fraction, std::string_view phase)> on_progress;
    /// Set by another thread to ask the operation to stop; it then returns ErrorCode::Cancelled.
    const std::atomic<bool>* cancel = nullptr;

    void report(double fraction, std::string_view phase = {}) const {
        if (on_progress) on_progress(fraction, phase);
    }
    bool cancelled() const { return cancel && cancel->load(std::memory_order_relaxed); }
};

}  // namespace crownprep::geo
