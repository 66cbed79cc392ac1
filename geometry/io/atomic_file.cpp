#include "geometry/io/atomic_file.h"

#include "geometry/io/in_flight_writes.h"

#include <atomic>
#include <fstream>
#include <random>
#include <system_error>

#include <unistd.h>

namespace crownprep::geo {
namespace fs = std::filesystem;

namespace {
fs::path temporary_sibling(const fs::path& target) {
    static std::atomic<unsigned> counter{0};
    const auto tag = std::to_string(::getpid()) + "." + std::to_string(counter++);
    fs::path tmp = target;
    tmp += ".tmp." + tag;
    return tmp;
}
}  // namespace

Result<void> write_atomically(const fs::path& target,
                              const std::function<Result<void>(const fs::path& tmp)>& write) {
    const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        return Error{ErrorCode::Io, "cannot write '" + target.string() + "': folder '" +
                                        dir.string() + "' does not exist"};
    const fs::path tmp = temporary_sibling(target);
    const InFlightPath in_flight(tmp);
    Result<void> written = write(tmp);
    if (!written) {
        fs::remove_all(tmp, ec);
        return written;
    }
    {
        const auto placing = lock_placement();
        fs::rename(tmp, target, ec);
    }
    if (ec) {
        fs::remove_all(tmp, ec);
        return Error{ErrorCode::Io, "cannot rename temporary file onto '" + target.string() +
                                        "': " + ec.message()};
    }
    return {};
}

Result<void> write_text_atomically(const fs::path& target, std::string_view contents) {
    return write_atomically(target, [&](const fs::path& tmp) -> Result<void> {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) return Error{ErrorCode::Io, "cannot create '" + tmp.string() + "'"};
        out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
        out.flush();
        if (!out)
            return Error{ErrorCode::Io, "write failed for '" + target.string() + "' (disk full?)"};
        return {};
    });
}

}  // namespace crownprep::geo
