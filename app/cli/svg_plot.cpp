#include "cli/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace vcnav::cli {
namespace {

std::string esc(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
        case '&': out += "&amp;"; break;
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '"': out += "&quot;"; break;
        default: out += c;
        }
    }
    return out;
}

std::string num(double v, int prec = 4) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    return buf;
}

// Ticks at 1, 2, 5 x 10^k covering [lo, hi].
std::vector<double> niceTicks(double lo, double hi) {
    std::vector<double> ticks;
    if (!(hi > lo)) hi = lo + 1.0;
    const double raw = (hi - lo) / 6.0;
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    double step = mag;
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (raw <= m * mag) {
            step = m * mag;
            break;
        }
    for (double t = std::ceil(lo / step) * step; t <= hi + 1e-9 * step; t += step) ticks.push_back(t);
    return ticks;
}

void marker(std::ostringstream& o, const std::string& shape, double x, double y, const std::string& color) {
    const double r = 4.5;
    if (shape == "square") {
        o << "<rect x='" << num(x - r, 6) << "' y='" << num(y - r, 6) << "' width='" << 2 * r << "' height='" << 2 * r
          << "' fill='" << color << "'/>\n";
    } else if (shape == "triangle") {
        o << "<polygon points='" << num(x, 6) << "," << num(y - r * 1.2, 6) << " " << num(x - r * 1.1, 6) << ","
          << num(y + r * 0.8, 6) << " " << num(x + r * 1.1, 6) << "," << num(y + r * 0.8, 6) << "' fill='" << color
          << "'/>\n";
    } else if (shape == "diamond") {
        o << "<polygon points='" << num(x, 6) << "," << num(y - r * 1.3, 6) << " " << num(x - r, 6) << ","
          << num(y, 6) << " " << num(x, 6) << "," << num(y + r * 1.3, 6) << " " << num(x + r, 6) << ","
          << num(y, 6) << "' fill='" << color << "'/>\n";
    } else {
        o << "<circle cx='" << num(x, 6) << "' cy='" << num(y, 6) << "' r='" << r << "' fill='" << color << "'/>\n";
    }
}

} // namespace

std::string renderScatterSvg(const std::string& title, const std::vector<PlotSeries>& series,
                             const std::vector<PlotPanel>& panels, const std::vector<std::string>& footnotes) {
    const double pw = 560, ph = 440;                      // one panel
    const double ml = 70, mr = 20, mt = 40, mb = 55;      // panel margins around the axes box
    const double special = 46;                            // width of the special column
    const double top = 50;                                // title band
    const double legendH = 24.0 * static_cast<double>((series.size() + 3) / 4) + 10;
    const double footH = 16.0 * static_cast<double>(footnotes.size()) + 10;
    const double width = pw * static_cast<double>(std::max<std::size_t>(1, panels.size()));
    const double height = top + ph + legendH + footH;

    // One y range for all panels: they show the same configurations.
    double ymax = 0.0;
    for (const auto& p : panels)
        for (const auto& pt : p.points) ymax = std::max(ymax, pt.y);
    if (!(ymax > 0.0)) ymax = 1.0;
    const std::vector<double> yticks = niceTicks(0.0, ymax * 1.05);
    const double yhi = std::max(ymax * 1.05, yticks.empty() ? ymax : yticks.back());

    std::ostringstream o;
    o << "<?xml version='1.0' encoding='UTF-8'?>\n";
    o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << height << "' viewBox='0 0 "
      << width << " " << height << "' font-family='DejaVu Sans, Arial, sans-serif' font-size='12'>\n";
    o << "<rect width='100%' height='100%' fill='white'/>\n";
    o << "<text x='" << width / 2 << "' y='28' text-anchor='middle' font-size='16' font-weight='bold'>" << esc(title)
      << "</text>\n";

    for (std::size_t pi = 0; pi < panels.size(); ++pi) {
        const PlotPanel& p = panels[pi];
        const double ox = pw * static_cast<double>(pi), oy = top;
        const double ax0 = ox + ml + (p.specialLeft ? special : 0.0);
        const double ax1 = ox + pw - mr - (p.specialLeft ? 0.0 : special);
        const double ay0 = oy + mt, ay1 = oy + ph - mb; // top, bottom
        auto Y = [&](double y) { return ay1 - (y / yhi) * (ay1 - ay0); };

        // x range over the finite points.
        double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo;
        bool anySpecial = false;
        for (const auto& pt : p.points) {
            if (!pt.x || (p.logX && !(*pt.x > 0.0))) {
                anySpecial = true;
                continue;
            }
            const double v = p.logX ? std::log10(*pt.x) : *pt.x;
            xlo = std::min(xlo, v);
            xhi = std::max(xhi, v);
        }
        std::vector<double> xticks;
        if (!(xlo <= xhi)) {
            xlo = p.logX ? -6.0 : 0.0;
            xhi = p.logX ? 0.0 : 1.0;
        }
        if (p.logX) {
            xlo = std::floor(xlo);
            xhi = std::ceil(xhi);
            if (xhi <= xlo) xhi = xlo + 1;
            for (double d = xlo; d <= xhi + 1e-9; d += 1) xticks.push_back(d);
        } else {
            const double pad = std::max(1e-9, (xhi - xlo) * 0.08 + (xhi == xlo ? 1.0 : 0.0));
            xticks = niceTicks(xlo - pad, xhi + pad);
            xlo = std::min(xlo - pad, xticks.front());
            xhi = std::max(xhi + pad, xticks.back());
        }
        auto X = [&](double x) {
            const double v = p.logX ? std::log10(x) : x;
            return ax0 + (v - xlo) / (xhi - xlo) * (ax1 - ax0);
        };
        const double sx = p.specialLeft ? ox + ml + special / 2 : ox + pw - mr - special / 2;

        o << "<text x='" << ox + pw / 2 << "' y='" << oy + 22 << "' text-anchor='middle' font-size='14'>"
          << esc(p.title) << "</text>\n";
        o << "<rect x='" << ax0 << "' y='" << ay0 << "' width='" << ax1 - ax0 << "' height='" << ay1 - ay0
          << "' fill='none' stroke='#444'/>\n";
        for (double t : yticks) {
            o << "<line x1='" << ax0 << "' x2='" << ax1 << "' y1='" << num(Y(t), 6) << "' y2='" << num(Y(t), 6)
              << "' stroke='#ddd'/>\n";
            o << "<text x='" << ox + ml - 6 << "' y='" << num(Y(t) + 4, 6) << "' text-anchor='end'>" << num(t)
              << "</text>\n";
        }
        for (double t : xticks) {
            const double x = p.logX ? X(std::pow(10.0, t)) : X(t);
            o << "<line x1='" << num(x, 6) << "' x2='" << num(x, 6) << "' y1='" << ay0 << "' y2='" << ay1
              << "' stroke='#ddd'/>\n";
            o << "<text x='" << num(x, 6) << "' y='" << ay1 + 16 << "' text-anchor='middle'>"
              << (p.logX ? "1e" + num(t) : num(t)) << "</text>\n";
        }
        if (anySpecial || !p.specialLabel.empty()) {
            o << "<line x1='" << sx << "' x2='" << sx << "' y1='" << ay0 << "' y2='" << ay1
              << "' stroke='#bbb' stroke-dasharray='3,3'/>\n";
            o << "<text x='" << sx << "' y='" << ay1 + 16 << "' text-anchor='middle'>" << esc(p.specialLabel)
              << "</text>\n";
        }
        o << "<text x='" << (ax0 + ax1) / 2 << "' y='" << oy + ph - 15 << "' text-anchor='middle'>" << esc(p.xLabel)
          << "</text>\n";
        o << "<text transform='translate(" << ox + 18 << "," << (ay0 + ay1) / 2
          << ") rotate(-90)' text-anchor='middle'>" << esc(p.yLabel) << "</text>\n";

        for (const auto& pt : p.points) {
            const bool isSpecial = !pt.x || (p.logX && !(*pt.x > 0.0));
            const double x = isSpecial ? sx : X(*pt.x);
            const double y = Y(pt.y);
            const PlotSeries& s = series.at(static_cast<std::size_t>(pt.series));
            marker(o, s.marker, x, y, s.color);
            if (pt.flagged)
                o << "<circle cx='" << num(x, 6) << "' cy='" << num(y, 6)
                  << "' r='8' fill='none' stroke='red' stroke-width='1.5'/>\n";
            if (!pt.label.empty())
                o << "<text x='" << num(x + 7, 6) << "' y='" << num(y - 5, 6) << "' font-size='9' fill='#333'>"
                  << esc(pt.label) << "</text>\n";
        }
    }

    const double ly = top + ph + 8;
    for (std::size_t i = 0; i < series.size(); ++i) {
        const double lx = 30 + 270.0 * static_cast<double>(i % 4);
        const double y = ly + 24.0 * static_cast<double>(i / 4) + 10;
        marker(o, series[i].marker, lx, y, series[i].color);
        o << "<text x='" << lx + 12 << "' y='" << y + 4 << "'>" << esc(series[i].name) << "</text>\n";
    }
    for (std::size_t i = 0; i < footnotes.size(); ++i)
        o << "<text x='20' y='" << ly + legendH + 16.0 * static_cast<double>(i) + 4 << "' font-size='11' fill='#333'>"
          << esc(footnotes[i]) << "</text>\n";
    o << "</svg>\n";
    return o.str();
}

} // namespace vcnav::cli
