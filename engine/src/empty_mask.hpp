#pragma once
// Internal: the empty mask (renderer.hpp computeEmptyMask) written into caller-provided memory,
// so that the render field can build it inside its own output buffer (preprocess.cpp).
#include "vcnav/engine/transfer_function.hpp"
#include "vcnav/engine/volume.hpp"

#include <cstdint>

namespace vcnav::detail {

// Writes computeEmptyMask(volume, tf) to out[0, volume.size()) (every byte; x fastest).
void computeEmptyMaskInto(const Volume& volume, const TransferFunction& tf, std::uint8_t* out);

} // namespace vcnav::detail
