#pragma once
// Shared by the sample generators (geometry/sample, app/case/sample_case): a portable
// deterministic random source. std::mt19937_64 is
// specified bit for bit; the std distributions are not (they differ across standard libraries),
// so the uniform and normal draws are written here.

#include <cmath>
#include <cstdint>
#include <random>

namespace crownprep::geo::detail {

class SampleRandom {
  public:
    explicit SampleRandom(std::uint64_t seed)
        : engine_(seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull) {}

    /// Uniform in [0, 1) with 53 random bits.
    double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    /// Standard normal by Box-Muller (one value per call, deterministic).
    double normal() {
        const double u1 = 1.0 - uniform();  // (0, 1]
        const double u2 = uniform();
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
    }

  private:
    std::mt19937_64 engine_;
};

}  // namespace crownprep::geo::detail
