#pragma once
// Physically based camera (issue 6). Placeholder header: the camera issue fills it in.
#include "vcnav/engine/path.hpp"
