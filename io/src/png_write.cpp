// 8-bit RGBA PNG through ITK's PNGImageIO (libpng inside ITK), written atomically.
#include "vcnav/io/atomic_file.hpp"
#include "vcnav/io/errors.hpp"
#include "vcnav/io/volume_io.hpp"

#include <itkImage.h>
#include <itkImageFileWriter.h>
#include <itkPNGImageIO.h>
#include <itkRGBAPixel.h>

#include <cstring>

namespace vcnav::io {
namespace fs = std::filesystem;

void writePng(const fs::path& path, const std::vector<std::uint8_t>& rgba, int width, int height) {
    if (width <= 0 || height <= 0 || width > 65535 || height > 65535 ||
        rgba.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4u)
        throw FileError("cannot write " + path.string() + ": image size does not match its pixel count");
    using Image = itk::Image<itk::RGBAPixel<unsigned char>, 2>;
    auto image = Image::New();
    Image::RegionType region;
    region.SetSize({{static_cast<itk::SizeValueType>(width), static_cast<itk::SizeValueType>(height)}});
    image->SetRegions(region);
    image->Allocate();
    // ITK's index (0,0) is the first pixel in the file: the top row, as in our buffer.
    std::memcpy(static_cast<void*>(image->GetBufferPointer()), rgba.data(), rgba.size());
    writeViaTemporary(path, [&](const fs::path& tmp) {
        auto writer = itk::ImageFileWriter<Image>::New();
        writer->SetImageIO(itk::PNGImageIO::New()); // the temporary name has no .png extension
        writer->SetFileName(tmp.string());
        writer->SetInput(image);
        try {
            writer->Update();
        } catch (const itk::ExceptionObject& e) {
            throw FileError("cannot write " + path.string() + ": " + e.GetDescription());
        }
    });
}

} // namespace vcnav::io
