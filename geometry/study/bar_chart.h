#pragma once
// A grouped bar chart on a PlotCanvas: the study's figures (errors per case per standard, like
// the paper's Figs 10–12), with axes, "nice" ticks, labels and a legend.

#include <string>
#include <vector>

#include "geometry/study/plot_canvas.h"

namespace crownprep::geo {

struct BarSeries {
    std::string name;            ///< legend entry
    std::vector<double> values;  ///< one per category; NaN: no bar (drawn as a small cross)
    Rgb colour;
};

struct BarChart {
    std::string title;
    std::string x_label;
    std::string y_label;
    std::vector<std::string> categories;  ///< tick labels under the groups
    std::vector<BarSeries> series;
    /// Dashed horizontal reference lines (e.g. the paper's mean error), with labels.
    std::vector<std::pair<double, std::string>> reference_lines;
};

/// Draws the chart. The y axis starts at 0 (errors are non-negative; negative values are drawn
/// down from 0) and ends at a nice value above the largest bar or reference line.
PlotCanvas render_bar_chart(const BarChart& chart, int width = 1000, int height = 540);

/// Tick positions for [lo, hi]: multiples of 1, 2 or 5 × 10^k, about `target` of them.
std::vector<double> nice_ticks(double lo, double hi, int target = 6);

/// A tick label with as many decimals as the tick step needs ("0.002", "0.5", "10").
std::string tick_label(double value, double step);

}  // namespace crownprep::geo
