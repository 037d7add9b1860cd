#pragma once
// A whole autopilot flight, end to end along the centerline, recorded at a frame rate: what
// `vcnav-cli fly` does, kept in the library so that it is tested without files.
#include "vcnav/camera/flight_camera.hpp"
#include "vcnav/camera/recording.hpp"

namespace vcnav::camera {

struct FlightOptions {
    Direction direction = Direction::Antegrade;
    double speed = 20.0;        // mm/s
    double fps = 30.0;          // recorded frames per second of flight
    bool continueSegments = false; // jump over collapsed segments instead of stopping
    double maxSeconds = 0.0;    // 0: centerline length / speed * 4 + 30 s
    CameraParams params;
};

struct FlightReport {
    Path path;                 // one frame per 1/fps s
    double lengthMm = 0.0;     // distance flown
    double seconds = 0.0;      // simulated time
    double minClearanceMm = 0.0;     // smallest certified clearance met (all sub-steps)
    double minClearanceVoxels = 0.0; // the smallest clearance in voxel widths at its place (ClearanceField::certifiedVoxels)
    bool reachedEnd = false;
    std::vector<StopInfo> stops; // every Blocked stop (continued past, or the final one)
    std::string finalMessage;
};

// Throws InputError for bad options, an empty centerline, or no valid place.
[[nodiscard]] FlightReport flyAutopilot(const ClearanceField& field, const Path& centerline,
                                        const FlightOptions& options, PathRecorder::Sink sink = {});

} // namespace vcnav::camera
