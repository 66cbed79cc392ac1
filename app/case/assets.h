#pragma once
// The run-time data crownprep ships (assets/), embedded at build time.

#include <string_view>

namespace crownprep::app {

/// The text of assets/`name` ("presets/design.json"), or empty when there is no such asset.
std::string_view asset_text(std::string_view name);

}  // namespace crownprep::app
