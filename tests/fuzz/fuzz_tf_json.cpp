// Fuzzes the transfer-function parser (DESIGN.md sec. 5): valid input gives a TransferFunction
// that passes validate(); anything else throws vcnav::InputError.
#include "vcnav/engine/errors.hpp"
#include "vcnav/io/json_files.hpp"

#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    try {
        const vcnav::TransferFunction tf = vcnav::io::parseTransferFunction(text);
        tf.validate();
        (void)tf.opacityAt(0.0);
        (void)tf.anyOpacityIn(-1000.0, 1000.0);
        (void)vcnav::io::parseTransferFunction(vcnav::io::serializeTransferFunction(tf));
    } catch (const vcnav::InputError&) {
    }
    return 0;
}
