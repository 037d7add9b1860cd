#include "command_line.hpp"

#include "vcnav/engine/errors.hpp"
#include "vcnav/engine/patient_position.hpp"

namespace vcnav::gui {

QString usage() {
    return QStringLiteral(
        "usage: vcnav [VOLUME] [options]\n"
        "  VOLUME                 a DICOM folder or a volume file (.mha .mhd .nrrd .nhdr .nii .nii.gz,\n"
        "                         raw + JSON sidecar); without it the built-in colon phantom opens\n"
        "  --series UID           the DICOM series to open when the folder holds several\n"
        "  --position P           how the patient lay, for the cleansing of tagged fluid: supine,\n"
        "                         prone, decubitus-right, decubitus-left or a DICOM code (HFP, ...);\n"
        "                         default: the DICOM series' own, else supine\n"
        "  --play PATH.json       play this path file back once the study is open\n"
        "  --autopilot DIR        fly on autopilot: antegrade or retrograde\n"
        "  --frames N             stop after N displayed frames (one 1/30 s flight step per frame)\n"
        "  --screenshot OUT.png   then save the endoluminal view as PNG\n"
        "  --window-screenshot OUT.png   then save the whole window as PNG\n"
        "  --size WxH             size of the endoluminal view (default: the window's layout)\n"
        "  --endo-only            hide the slice and overview docks (View menu shows them again)\n"
        "  --overwrite            replace existing screenshot files without asking\n"
        "  --quit                 quit when done (exit 0; 2 on an error, with one line on stderr)\n"
        "  --no-cache             preprocess again instead of reading the cache\n"
        "  -h, --help             this text\n");
}

CommandLine parseCommandLine(const QStringList& args, bool* help) {
    CommandLine c;
    if (help) *help = false;
    auto value = [&](int& i, const QString& opt) -> QString {
        if (i + 1 >= args.size()) throw InputError(opt.toStdString() + " needs a value");
        // An empty value ('--screenshot ""', say, from a script's unset variable) is an error,
        // not "no screenshot": the run would end without the output the caller asked for.
        if (args[i + 1].isEmpty()) throw InputError(opt.toStdString() + " needs a value, not an empty string");
        return args[++i];
    };
    for (int i = 1; i < args.size(); ++i) {
        const QString& a = args[i];
        if (a == "-h" || a == "--help") {
            if (help) *help = true;
        } else if (a == "--series") {
            c.seriesUid = value(i, a).toStdString();
        } else if (a == "--position") {
            c.position = value(i, a).toStdString();
            if (!upFromPatientPosition(c.position))
                throw InputError("--position: '" + c.position + "' is not a patient position (" + patientPositionNames() + ")");
        } else if (a == "--play") {
            c.playPath = value(i, a);
        } else if (a == "--autopilot") {
            const QString d = value(i, a);
            if (d == "antegrade")
                c.autopilot = Autopilot::Antegrade;
            else if (d == "retrograde")
                c.autopilot = Autopilot::Retrograde;
            else
                throw InputError("--autopilot must be antegrade or retrograde, not '" + d.toStdString() + "'");
        } else if (a == "--frames") {
            bool ok = false;
            const QString v = value(i, a);
            c.frames = v.toInt(&ok);
            if (!ok || c.frames < 1 || c.frames > 1000000)
                throw InputError("--frames must be a whole number from 1 to 1000000, not '" + v.toStdString() + "'");
        } else if (a == "--screenshot") {
            c.screenshot = value(i, a);
        } else if (a == "--window-screenshot") {
            c.windowScreenshot = value(i, a);
        } else if (a == "--size") {
            const QString v = value(i, a);
            const QStringList wh = v.split(QLatin1Char('x'));
            bool okw = false, okh = false;
            const int w = wh.size() == 2 ? wh[0].toInt(&okw) : 0;
            const int h = wh.size() == 2 ? wh[1].toInt(&okh) : 0;
            if (!okw || !okh || w < 16 || h < 16 || w > 8192 || h > 8192)
                throw InputError("--size must be WxH with 16..8192 pixels each, not '" + v.toStdString() + "'");
            c.viewSize = QSize(w, h);
        } else if (a == "--overwrite") {
            c.overwrite = true;
        } else if (a == "--quit") {
            c.quit = true;
        } else if (a == "--endo-only") {
            c.endoOnly = true;
        } else if (a == "--no-cache") {
            c.noCache = true;
        } else if (a.startsWith(QLatin1Char('-')) && a.size() > 1) {
            throw InputError("unknown option '" + a.toStdString() + "' (see vcnav --help)");
        } else if (a.isEmpty()) {
            // "" would open the built-in phantom (the empty path's meaning inside the
            // application) where the caller meant a study.
            throw InputError("the volume path is empty (give none to open the built-in phantom)");
        } else if (c.volume.isEmpty()) {
            c.volume = a;
        } else {
            throw InputError("more than one volume given ('" + c.volume.toStdString() + "' and '" +
                             a.toStdString() + "')");
        }
    }
    // Without a VOLUME the built-in phantom opens, which has no series: the UID would be dropped.
    if (c.seriesUid && c.volume.isEmpty())
        throw InputError("--series picks a series of a DICOM folder; without a VOLUME the built-in phantom opens, "
                         "which has none");
    for (const QString* out : {&c.screenshot, &c.windowScreenshot})
        if (!out->isEmpty() && !out->endsWith(QStringLiteral(".png"), Qt::CaseInsensitive))
            throw InputError("screenshots are PNG files: '" + out->toStdString() + "' must end in .png");
    return c;
}

} // namespace vcnav::gui
