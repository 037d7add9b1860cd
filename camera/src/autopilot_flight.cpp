#include "vcnav/camera/autopilot_flight.hpp"

#include "vcnav/engine/errors.hpp"

#include <cmath>

namespace vcnav::camera {

FlightReport flyAutopilot(const ClearanceField& field, const Path& centerline, const FlightOptions& o,
                          PathRecorder::Sink sink) {
    if (!(o.fps > 0.0) || !std::isfinite(o.fps) || o.fps > 1000.0) throw InputError("--fps must be in (0, 1000]");
    if (!(o.speed > 0.0) || !std::isfinite(o.speed)) throw InputError("--speed must be a positive number of mm/s");
    if (o.speed > o.params.maxSpeed) throw InputError("--speed is above the camera's maximum speed");
    if (centerline.frames.empty()) throw InputError("the centerline is empty: nothing to fly along");
    // Start where the autopilot will start (the end of the first passable run), so that a
    // centerline end without the clearance does not send the placement searching the volume.
    CameraPose start = centerline.frames.front().pose;
    {
        const CenterlineTrack track(centerline, field);
        if (track.runs().empty())
            throw InputError("the lumen is nowhere along the centerline wide enough for the clearance");
        const bool ante = o.direction == Direction::Antegrade;
        start.eye = track.point(ante ? track.runs().front().first : track.runs().back().last);
    }
    FlightCamera cam(field, centerline, start, o.params);
    cam.startAutopilotFromEnd(o.direction, o.speed);
    PathRecorder rec(std::move(sink), centerline.fovDeg);
    const double dt = 1.0 / o.fps;
    const double limit = o.maxSeconds > 0 ? o.maxSeconds : cam.track()->length() / o.speed * 4.0 + 30.0;
    FlightReport rep;
    const Controls none;
    long long frame = 0;
    rec.record(0.0, cam.pose());
    while (true) {
        cam.update(dt, none);
        ++frame;
        const double t = static_cast<double>(frame) * dt;
        rec.record(t, cam.pose());
        if (cam.autopilotState() == AutopilotState::Arrived) {
            rep.reachedEnd = true;
            rep.finalMessage = cam.stop().message;
            break;
        }
        if (cam.autopilotState() == AutopilotState::Blocked) {
            rep.stops.push_back(cam.stop());
            if (o.continueSegments && cam.continueInNextSegment()) continue;
            rep.finalMessage = cam.stop().message;
            break;
        }
        if (t > limit) {
            rep.finalMessage = "gave up after the time limit without reaching the end";
            break;
        }
    }
    rec.flush();
    rep.path = rec.path();
    rep.lengthMm = cam.stats().distanceFlown;
    rep.seconds = cam.time();
    rep.minClearanceMm = cam.stats().minCertified;
    rep.minClearanceVoxels = cam.stats().minCertifiedVoxels;
    return rep;
}

} // namespace vcnav::camera
