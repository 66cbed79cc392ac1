#pragma once
// What the harnesses share: a scratch folder per process for the readers that only take a path.
// Each harness is `LLVMFuzzerTestOneInput(data, size)`: it feeds the bytes to one reader and
// returns 0. Every Result error is a fine outcome; a crash, abort, uncaught exception, sanitizer
// report, leak, hang or huge allocation is a bug (libFuzzer or fuzz/replay_driver.cpp reports it).

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>

namespace crownprep::fuzz {

/// A folder of this process under the system temp folder, removed when the process exits
/// normally (a crashing input leaves it behind on purpose: the file is the reproducer's context).
inline const std::filesystem::path& scratch_dir() {
    struct Dir {
        std::filesystem::path path;
        Dir() {
            std::error_code ec;
            path = std::filesystem::temp_directory_path(ec) /
                   ("crownprep-fuzz-" + std::to_string(::getpid()));
            std::filesystem::create_directories(path, ec);
        }
        ~Dir() {
            std::error_code ec;
            std::filesystem::remove_all(path, ec);
        }
    };
    static const Dir dir;
    return dir.path;
}

/// Writes the input as scratch_dir()/name (replacing it) and returns its path.
inline std::filesystem::path write_input(const std::string& name, const std::uint8_t* data,
                                         std::size_t size) {
    const std::filesystem::path p = scratch_dir() / name;
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    return p;
}

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
    return {reinterpret_cast<const char*>(data), size};
}

}  // namespace crownprep::fuzz
