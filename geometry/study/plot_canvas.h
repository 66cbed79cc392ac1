#pragma once
// PlotCanvas: a small RGB raster for the study's figures (axes, bars, points, lines, text in a
// built-in 5×7 bitmap font), written as PNG through stb_image_write. No font files, no GUI.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "geometry/core/result.h"

namespace crownprep::geo {

struct Rgb {
    std::uint8_t r = 0, g = 0, b = 0;
    bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
};

enum class TextAlign { Left, Centre, Right };

class PlotCanvas {
  public:
    /// `width` × `height` pixels (each 1..8192), filled with `background`.
    PlotCanvas(int width, int height, Rgb background = {255, 255, 255});

    int width() const { return width_; }
    int height() const { return height_; }
    /// Row-major RGB, top row first (#width·height·3 bytes).
    const std::vector<std::uint8_t>& pixels() const { return pixels_; }
    Rgb pixel(int x, int y) const;

    /// Sets one pixel; outside the canvas it is ignored (everything below clips the same way).
    void set(int x, int y, Rgb c);
    /// Filled rectangle between the corners (inclusive), any order.
    void fill_rect(int x0, int y0, int x1, int y1, Rgb c);
    /// Rectangle outline, 1 px.
    void rect(int x0, int y0, int x1, int y1, Rgb c);
    /// Straight line (Bresenham), `thickness` px wide (a square brush).
    void line(int x0, int y0, int x1, int y1, Rgb c, int thickness = 1);
    /// Filled disc of radius `r` px.
    void disc(int cx, int cy, int r, Rgb c);

    /// Text in the 5×7 font (6×8 cells, printable ASCII; "°", "±", "µ", "²", "³" as glyphs, other
    /// characters as '?'), each font pixel drawn as `scale`×`scale`. (x, y): top of the text, and
    /// its left edge, centre or right edge by `align`.
    void text(int x, int y, std::string_view utf8, Rgb c, int scale = 1,
              TextAlign align = TextAlign::Left);
    /// The same, turned 90° counter-clockwise (an axis label read bottom-up); (x, y) is the left
    /// edge and the vertical centre (Centre) / bottom (Left) / top (Right) of the text.
    void text_vertical(int x, int y, std::string_view utf8, Rgb c, int scale = 1,
                       TextAlign align = TextAlign::Centre);
    /// Width in pixels that `text` would take.
    static int text_width(std::string_view utf8, int scale = 1);
    static int text_height(int scale = 1) { return 8 * scale; }

    /// Writes a PNG atomically. Errors: Io.
    [[nodiscard]] Result<void> write_png(const std::filesystem::path& path) const;

  private:
    int width_, height_;
    std::vector<std::uint8_t> pixels_;
};

}  // namespace crownprep::geo
