#include "app/gui/image_file.h"

#include <stb_image_write.h>

#include "geometry/io/atomic_file.h"

namespace crownprep::gui {

geo::Result<void> write_png(const std::filesystem::path& path, const std::vector<std::uint8_t>& rgba,
                            int width, int height) {
    if (width <= 0 || height <= 0 ||
        rgba.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4)
        return geo::make_error(geo::ErrorCode::InvalidInput, "screenshot: pixel buffer does not match " +
                                                                 std::to_string(width) + "x" + std::to_string(height));
    std::vector<std::uint8_t> rgb(static_cast<std::size_t>(width) * height * 3);
    for (std::size_t i = 0, j = 0; i < rgba.size(); i += 4, j += 3) {
        rgb[j] = rgba[i];
        rgb[j + 1] = rgba[i + 1];
        rgb[j + 2] = rgba[i + 2];
    }
    return geo::write_atomically(path, [&](const std::filesystem::path& tmp) -> geo::Result<void> {
        if (!stbi_write_png(tmp.c_str(), width, height, 3, rgb.data(), width * 3))
            return geo::make_error(geo::ErrorCode::Io, "cannot write PNG '" + tmp.string() + "'");
        return {};
    });
}

}  // namespace crownprep::gui
