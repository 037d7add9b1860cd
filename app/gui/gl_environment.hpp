#pragma once
// The OpenGL environment the views get, set up before the first context.
#include <cstdint>
#include <string>

namespace vcnav::gui {

// Mesa's shader cache (the software rasteriser's under Xvfb or on a machine without a GPU)
// memory-maps its files under $MESA_SHADER_CACHE_DIR, else $XDG_CACHE_HOME/mesa_shader_cache,
// else ~/.cache: on a full disk a store into such a mapping ends the process with SIGBUS
// inside the driver (found by a GUI bad-input audit, 2026-12-21, in vtkShader::Compile). When
// the file system holding that folder has less than minFreeBytes available, the cache is
// turned off for this process (MESA_SHADER_CACHE_DISABLE, and MESA_GLSL_CACHE_DISABLE for
// older Mesa; shaders are then compiled at every start, which costs time, not correctness).
// A user's own setting of either variable is left alone. Returns the note to print ("" when
// nothing was changed). Call before the first OpenGL context is made.
std::string turnOffMesaShaderCacheIfDiskLow(std::uint64_t minFreeBytes = std::uint64_t{64} << 20);

} // namespace vcnav::gui
