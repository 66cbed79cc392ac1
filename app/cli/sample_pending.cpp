// Temporary: until the sample generator lands, generate_sample_case reports that it is missing.
#include "app/case/sample_case.h"
namespace crownprep::app {
geo::Result<SampleCaseSummary> generate_sample_case(const std::filesystem::path&, std::uint64_t, bool,
                                                    const geo::Progress&) {
    return geo::Error{geo::ErrorCode::Unsupported, "the sample generator is not built yet"};
}
}  // namespace crownprep::app
