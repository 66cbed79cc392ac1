#pragma once
// Writing screenshots: RGBA8 pixels to PNG, atomically (temporary file, then rename).

#include <cstdint>
#include <filesystem>
#include <vector>

#include "geometry/core/result.h"

namespace crownprep::gui {

/// Writes `rgba` (`width`·`height`·4 bytes, top row first) as an RGB PNG at `path`.
/// Errors: InvalidInput (size mismatch), Io (folder missing, encoder or rename failed).
[[nodiscard]] geo::Result<void> write_png(const std::filesystem::path& path,
                                          const std::vector<std::uint8_t>& rgba, int width, int height);

}  // namespace crownprep::gui
