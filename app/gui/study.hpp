#pragma once
// A study as the application holds it: the CT as loaded and everything preprocessing made of
// it. Immutable once built; shared as std::shared_ptr<const Study> between the GUI thread, the
// render thread and the views (whoever renders from it holds a reference).
#include "vcnav/engine/preprocess.hpp"
#include "vcnav/io/volume_io.hpp"

#include <QString>
#include <optional>
#include <vector>

namespace vcnav::gui {

struct Study {
    QString source;   // the path opened, or "" for the built-in phantom
    QString title;    // what the window title shows
    std::optional<io::SeriesInfo> series;
    std::vector<io::SeriesInfo> otherSeries;
    std::vector<std::string> notes; // of loading (the series, the patient's position); pre.notes has preprocessing's
    Volume ct;              // HU as loaded (the MPR views show it)
    PreprocessResult pre;   // lumen, render volume and fields for `tf`, centerline
    TransferFunction tf;    // the transfer function pre.renderDistance was computed for
    std::string tfName;
    bool fromCache = false;
    double preprocessSeconds = 0.0; // wall time of loading + preprocessing (or reading the cache)

    // Every note, loading's then preprocessing's: what the window's study information lists and
    // a scripted run prints.
    [[nodiscard]] std::vector<std::string> allNotes() const {
        std::vector<std::string> all = notes;
        all.insert(all.end(), pre.notes.begin(), pre.notes.end());
        return all;
    }
};

} // namespace vcnav::gui
