#pragma once
// parallel_for: the one way the geometry spreads a loop over threads. Each index writes only its
// own slot, so results do not depend on the thread count.

#include <algorithm>
#include <cstddef>
#include <thread>
#include <vector>

namespace crownprep::geo {

/// Runs body(begin, end) over [0, n) in contiguous chunks on up to `threads` threads (0: all
/// hardware threads, at most 16), the calling thread taking the first chunk. Below `min_items`
/// (per extra thread) it runs on the calling thread only: threads cost more than small loops.
template <class Body>
void parallel_for(std::size_t n, int threads, const Body& body, std::size_t min_items = 4096) {
    unsigned hw = threads > 0 ? static_cast<unsigned>(threads) : std::max(1u, std::thread::hardware_concurrency());
    hw = std::min<unsigned>(hw, 16);
    hw = static_cast<unsigned>(std::min<std::size_t>(hw, std::max<std::size_t>(1, n / std::max<std::size_t>(min_items, 1))));
    if (hw <= 1) {
        body(std::size_t{0}, n);
        return;
    }
    std::vector<std::thread> pool;
    const std::size_t chunk = (n + hw - 1) / hw;
    for (unsigned t = 1; t < hw; ++t) {
        const std::size_t b = t * chunk, e = std::min(n, b + chunk);
        if (b < e) pool.emplace_back([&body, b, e] { body(b, e); });
    }
    body(0, std::min(n, chunk));
    for (auto& th : pool) th.join();
}

}  // namespace crownprep::geo
