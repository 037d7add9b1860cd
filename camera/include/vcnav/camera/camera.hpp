#pragma once
// vcnav_camera (issue 6): the physically based camera, its autopilot, and path recording and
// playback. Everything of the module in one include.
#include "vcnav/camera/autopilot_flight.hpp"
#include "vcnav/camera/centerline_track.hpp"
#include "vcnav/camera/clearance.hpp"
#include "vcnav/camera/flight_camera.hpp"
#include "vcnav/camera/orientation.hpp"
#include "vcnav/camera/recording.hpp"
#include "vcnav/engine/path.hpp"
