#include "vcnav/camera/camera.hpp"
