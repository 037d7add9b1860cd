#pragma once
// A minimal scatter-plot writer (SVG) for `vcnav-cli bench --sweep`: time per frame against
// error, one panel per error measure. No plotting library is needed on the build machine.
#include <optional>
#include <string>
#include <vector>

namespace vcnav::cli {

struct PlotSeries {
    std::string name;
    std::string color;  // SVG colour
    std::string marker; // "circle", "square", "triangle" or "diamond"
};

struct PlotPoint {
    std::optional<double> x; // nullopt: drawn in the panel's special column (e.g. zero error)
    double y = 0.0;
    int series = 0;
    std::string label;    // short text beside the point
    bool flagged = false; // drawn with a red ring (e.g. missed first hits > 0)
};

struct PlotPanel {
    std::string title;
    std::string xLabel;
    std::string yLabel;
    bool logX = false;
    std::string specialLabel;  // tick text of the special column ("0", "identical")
    bool specialLeft = true;   // the special column left (true) or right of the axis
    std::vector<PlotPoint> points;
};

// Panels side by side under a title, a legend of the series, and footnote lines.
[[nodiscard]] std::string renderScatterSvg(const std::string& title, const std::vector<PlotSeries>& series,
                                           const std::vector<PlotPanel>& panels,
                                           const std::vector<std::string>& footnotes);

} // namespace vcnav::cli
