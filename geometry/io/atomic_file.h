#pragma once
// Atomic writes: the output appears whole under its final name or not at all.

#include <filesystem>
#include <functional>
#include <string_view>

#include "geometry/core/result.h"

namespace crownprep::geo {

/// Calls `write(tmp)` with a temporary path next to `target` (same directory, so the final rename
/// is atomic), then renames it onto `target`. On any failure the temporary is removed and the old
/// `target`, if any, is left untouched.
/// Errors: Io (directory missing, rename failed) or whatever `write` returned.
[[nodiscard]] Result<void> write_atomically(
    const std::filesystem::path& target,
    const std::function<Result<void>(const std::filesystem::path& tmp)>& write);

/// Writes `contents` to `target` atomically. Errors: Io.
[[nodiscard]] Result<void> write_text_atomically(const std::filesystem::path& target,
                                                 std::string_view contents);

}  // namespace crownprep::geo
