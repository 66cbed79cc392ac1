#include "geometry/study/bar_chart.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace crownprep::geo {

std::vector<double> nice_ticks(double lo, double hi, int target) {
    std::vector<double> ticks;
    if (!std::isfinite(lo) || !std::isfinite(hi)) return ticks;
    if (hi <= lo) hi = lo + 1.0;
    const double raw = (hi - lo) / std::max(1, target);
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    double step = mag;
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (m * mag >= raw) {
            step = m * mag;
            break;
        }
    for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + 1e-9 * step; t += step)
        ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
    return ticks;
}

std::string tick_label(double v, double step) {
    int decimals = 0;
    if (step > 0.0 && std::isfinite(step))
        decimals = std::clamp(static_cast<int>(std::ceil(-std::log10(step) - 1e-9)), 0, 8);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return buf;
}

PlotCanvas render_bar_chart(const BarChart& ch, int width, int height) {
    PlotCanvas c(width, height);
    const Rgb ink{30, 30, 30}, grid{225, 225, 225}, ref{150, 60, 60};
    const int left = 90, right = 24, top = 48, bottom = 78;
    const int x0 = left, x1 = width - right, y0 = height - bottom,
              y1 = top;  // y0 bottom, y1 top (pixels)

    double vmax = 0.0, vmin = 0.0;
    for (const auto& s : ch.series)
        for (double v : s.values)
            if (std::isfinite(v)) {
                vmax = std::max(vmax, v);
                vmin = std::min(vmin, v);
            }
    for (const auto& [v, label] : ch.reference_lines)
        if (std::isfinite(v)) vmax = std::max(vmax, v);
    if (vmax <= vmin) vmax = vmin + 1.0;
    auto ticks = nice_ticks(vmin, vmax * 1.08);
    const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1.0;
    const double top_v = ticks.empty() ? vmax : std::max(ticks.back(), vmax);
    const double bottom_v = ticks.empty() ? vmin : std::min(ticks.front(), vmin);
    auto ypix = [&](double v) {
        return static_cast<int>(std::lround(y0 - (v - bottom_v) / (top_v - bottom_v) * (y0 - y1)));
    };

    // Grid, ticks and tick labels.
    for (double t : ticks) {
        const int y = ypix(t);
        c.line(x0, y, x1, y, grid);
        c.line(x0 - 5, y, x0, y, ink);
        c.text(x0 - 8, y - 4, tick_label(t, step), ink, 1, TextAlign::Right);
    }
    // Bars.
    const std::size_t n = ch.categories.size(), k = std::max<std::size_t>(1, ch.series.size());
    const double group = n > 0 ? static_cast<double>(x1 - x0) / n : 0.0;
    const double bar = std::max(1.0, group * 0.8 / k);
    for (std::size_t i = 0; i < n; ++i) {
        const double gx = x0 + i * group + group * 0.1;
        for (std::size_t s = 0; s < ch.series.size(); ++s) {
            const auto& ser = ch.series[s];
            const int bx0 = static_cast<int>(std::lround(gx + s * bar));
            const int bx1 = std::max(bx0, static_cast<int>(std::lround(gx + (s + 1) * bar)) - 1);
            const double v =
                i < ser.values.size() ? ser.values[i] : std::numeric_limits<double>::quiet_NaN();
            if (!std::isfinite(v)) {
                const int cx = (bx0 + bx1) / 2, cy = ypix(0.0) - 6;
                c.line(cx - 4, cy - 4, cx + 4, cy + 4, ref, 2);
                c.line(cx - 4, cy + 4, cx + 4, cy - 4, ref, 2);
                continue;
            }
            c.fill_rect(bx0, ypix(0.0), bx1, ypix(v), ser.colour);
        }
        const int cx = static_cast<int>(std::lround(x0 + (i + 0.5) * group));
        c.line(cx, y0, cx, y0 + 4, ink);
        if (n <= 40 || i % 2 == 0) c.text(cx, y0 + 8, ch.categories[i], ink, 1, TextAlign::Centre);
    }
    // Reference lines (dashed).
    for (const auto& [v, label] : ch.reference_lines) {
        if (!std::isfinite(v)) continue;
        const int y = ypix(v);
        for (int x = x0; x < x1; x += 12) c.line(x, y, std::min(x + 6, x1), y, ref, 2);
        const int w = PlotCanvas::text_width(label);
        c.fill_rect(x1 - 8 - w, y - 14, x1 - 1, y - 3, {255, 255, 255});  // legible over the bars
        c.text(x1 - 4, y - 12, label, ref, 1, TextAlign::Right);
    }
    // Axes, labels, title, legend.
    c.line(x0, y0, x1, y0, ink, 2);
    c.line(x0, y0, x0, y1, ink, 2);
    c.text((x0 + x1) / 2, 14, ch.title, ink, 2, TextAlign::Centre);
    c.text((x0 + x1) / 2, height - 26, ch.x_label, ink, 1, TextAlign::Centre);
    c.text_vertical(16, (y0 + y1) / 2, ch.y_label, ink, 1, TextAlign::Centre);
    int lx = x0 + 12;
    for (const auto& s : ch.series) {
        c.fill_rect(lx, y1 - 16, lx + 14, y1 - 6, s.colour);
        c.text(lx + 20, y1 - 15, s.name, ink);
        lx += 20 + PlotCanvas::text_width(s.name) + 28;
    }
    return c;
}

}  // namespace crownprep::geo
