// MetaImage and PNG writers, the ITK-based readers, and their behaviour on broken files.
#include "io_test_util.hpp"
#include "support/support.hpp"
#include "vcnav/io/errors.hpp"
#include "vcnav/io/volume_io.hpp"

#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <random>
#include <tuple>

using namespace vcnav;
using namespace vcnav::io;
using vcnav::test::TempDir;
using vcnav::test::expectInputError;

namespace {

void expectSameGeometry(const Grid& a, const Grid& b) {
    ASSERT_EQ(a.dims(), b.dims());
    EXPECT_EQ(a.kind(), b.kind());
    for (int ax = 0; ax < 3; ++ax) {
        EXPECT_EQ(a.axisUniform(ax), b.axisUniform(ax));
        EXPECT_DOUBLE_EQ(a.spacing(ax), b.spacing(ax));
        for (int i = 0; i < a.dim(ax); ++i) EXPECT_DOUBLE_EQ(a.coord(ax, i), b.coord(ax, i)) << "axis " << ax << " i " << i;
        EXPECT_DOUBLE_EQ(a.origin()[ax], b.origin()[ax]);
        for (int r = 0; r < 3; ++r) EXPECT_DOUBLE_EQ(a.direction()[ax][r], b.direction()[ax][r]);
    }
}

// The bytes after the MetaImage header.
std::string mhaPayload(const std::string& file) {
    const std::string key = "ElementDataFile = LOCAL\n";
    const auto p = file.find(key);
    EXPECT_NE(p, std::string::npos);
    return file.substr(p + key.size());
}

} // namespace

TEST(Mha, RoundTripRegularObliqueExact) {
    TempDir dir;
    const Grid g = Grid::uniform({7, 5, 4}, {0.7, 0.8, 2.5}, {-120.25, 33.5, 1001.125}, test::obliqueDirection());
    const Volume v = test::patternVolume(g);
    writeMha(dir / "v.mha", v);
    const LoadedVolume l = loadVolume(dir / "v.mha");
    EXPECT_EQ(l.format, "mha");
    expectSameGeometry(l.volume.grid(), g);
    EXPECT_EQ(l.volume.values(), v.values());
}

TEST(Mha, RoundTripRectilinearExact) {
    TempDir dir;
    std::vector<double> z = {0.0, 1.0, 2.5, 3.0, 7.125, 8.0};
    const Grid g = Grid::rectilinear({std::vector<double>{0, 0.5, 1.0, 1.5}, std::vector<double>{0, 0.5, 1.0}, z},
                                     {10, 20, -30});
    ASSERT_EQ(g.kind(), GridKind::Rectilinear);
    const Volume v = test::patternVolume(g);
    writeMha(dir / "r.mha", v);
    const LoadedVolume l = loadVolume(dir / "r.mha");
    expectSameGeometry(l.volume.grid(), g);
    EXPECT_EQ(l.volume.values(), v.values());
}

TEST(Mha, RectilinearLongAxisRoundTrip) {
    // Many coordinates in one header line: MetaIO must skip the long extra field.
    TempDir dir;
    std::vector<double> z;
    double c = -400.0;
    for (int i = 0; i < 700; ++i) z.push_back(c += (i % 3 == 0 ? 0.625 : 1.25) + i * 1e-7);
    const Grid g = Grid::rectilinear({std::vector<double>{0, 1}, std::vector<double>{0, 1}, z});
    const Volume v = test::patternVolume(g);
    writeMha(dir / "long.mha", v);
    const LoadedVolume l = loadVolume(dir / "long.mha");
    expectSameGeometry(l.volume.grid(), g);
    EXPECT_EQ(l.volume.values(), v.values());
}

TEST(Mha, MaskAndFloatFieldPayload) {
    TempDir dir;
    const Grid g = Grid::uniform({3, 2, 2}, {1, 1, 1});
    Mask m(g);
    m.at(1, 1, 1) = 1;
    writeMha(dir / "m.mha", m);
    const std::string mfile = test::slurp(dir / "m.mha");
    EXPECT_NE(mfile.find("ElementType = MET_UCHAR"), std::string::npos);
    EXPECT_EQ(mhaPayload(mfile), std::string(reinterpret_cast<const char*>(m.data()), m.size()));
    const LoadedVolume lm = loadVolume(dir / "m.mha");
    EXPECT_EQ(lm.volume.at(1, 1, 1), 1);
    EXPECT_EQ(lm.volume.at(0, 1, 1), 0);

    FloatField f(g);
    for (std::size_t i = 0; i < f.size(); ++i) f.values()[i] = 0.25f * static_cast<float>(i) - 1.0f;
    writeMha(dir / "f.mha", f);
    const std::string ffile = test::slurp(dir / "f.mha");
    EXPECT_NE(ffile.find("ElementType = MET_FLOAT"), std::string::npos);
    const std::string payload = mhaPayload(ffile);
    ASSERT_EQ(payload.size(), f.size() * sizeof(float));
    std::vector<float> back(f.size());
    std::memcpy(back.data(), payload.data(), payload.size());
    EXPECT_EQ(back, f.values());
}

TEST(Mha, Depth2D) {
    TempDir dir;
    std::vector<float> px = {1.5f, -1.0f, 3.0f, 4.0f, 5.0f, 6.25f};
    writeMha2D(dir / "d.mha", px, 3, 2);
    const std::string file = test::slurp(dir / "d.mha");
    EXPECT_NE(file.find("NDims = 2"), std::string::npos);
    EXPECT_NE(file.find("DimSize = 3 2"), std::string::npos);
    const std::string payload = mhaPayload(file);
    ASSERT_EQ(payload.size(), px.size() * 4);
    std::vector<float> back(px.size());
    std::memcpy(back.data(), payload.data(), payload.size());
    EXPECT_EQ(back, px);
    EXPECT_THROW(writeMha2D(dir / "bad.mha", px, 4, 2), FileError);
    EXPECT_FALSE(std::filesystem::exists(dir / "bad.mha"));
}

TEST(Mha, WriteIntoMissingFolderFailsAndLeavesNoTemporary) {
    TempDir dir;
    const Volume v = test::patternVolume(Grid::uniform({2, 2, 2}, {1, 1, 1}));
    EXPECT_THROW(writeMha(dir / "nope" / "v.mha", v), FileError);
    // Overwriting keeps the folder clean of temporaries.
    writeMha(dir / "v.mha", v);
    writeMha(dir / "v.mha", v);
    int n = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir.path())) (void)e, ++n;
    EXPECT_EQ(n, 1);
}

TEST(Mha, WriteFailureThrowsKeepsTheTargetAndLeavesNoTemporary) {
    TempDir dir;
    const Volume small = test::patternVolume(Grid::uniform({2, 2, 2}, {1, 1, 1}));
    const Volume big = test::patternVolume(Grid::uniform({40, 40, 40}, {1, 1, 1})); // 128000 bytes of voxels
    writeMha(dir / "v.mha", small);
    const std::string before = test::slurp(dir / "v.mha");
    {
        const test::FileSizeLimit limit(50000); // the disk fills in the middle of the voxels
        EXPECT_THROW(writeMha(dir / "v.mha", big), FileError);
        EXPECT_THROW(writeMha(dir / "new.mha", big), FileError);
        EXPECT_THROW(writeMha2D(dir / "d.mha", std::vector<float>(200 * 200, 1.0f), 200, 200), FileError);
    }
    EXPECT_EQ(test::slurp(dir / "v.mha"), before);
    EXPECT_EQ(test::folderEntries(dir.path()), std::vector<std::string>{"v.mha"});
    writeMha(dir / "v.mha", big); // and without the limit the same write goes through
    EXPECT_EQ(loadVolume(dir / "v.mha").volume.at(39, 39, 39), big.at(39, 39, 39));
}

TEST(Png, HeaderAndSize) {
    TempDir dir;
    std::vector<std::uint8_t> rgba(5 * 3 * 4);
    for (std::size_t i = 0; i < rgba.size(); ++i) rgba[i] = static_cast<std::uint8_t>(i * 7);
    writePng(dir / "a.png", rgba, 5, 3);
    const std::string f = test::slurp(dir / "a.png");
    ASSERT_GT(f.size(), 33u);
    EXPECT_EQ(f.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    EXPECT_EQ(f.substr(12, 4), "IHDR");
    auto be32 = [&](std::size_t o) {
        return (static_cast<unsigned>(static_cast<unsigned char>(f[o])) << 24) |
               (static_cast<unsigned>(static_cast<unsigned char>(f[o + 1])) << 16) |
               (static_cast<unsigned>(static_cast<unsigned char>(f[o + 2])) << 8) |
               static_cast<unsigned>(static_cast<unsigned char>(f[o + 3]));
    };
    EXPECT_EQ(be32(16), 5u);
    EXPECT_EQ(be32(20), 3u);
    EXPECT_EQ(static_cast<int>(f[24]), 8); // bit depth
    EXPECT_EQ(static_cast<int>(f[25]), 6); // colour type RGBA
    EXPECT_THROW(writePng(dir / "b.png", rgba, 5, 4), FileError);
    EXPECT_THROW(writePng(dir / "c.png", {}, 0, 0), FileError);
}

namespace {
// The pixels of a PNG file as 8-bit RGBA, decoded by libpng (not by the encoder under test).
std::vector<std::uint8_t> decodePng(const std::filesystem::path& file, int& width, int& height) {
    png_image image{};
    image.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&image, file.c_str())) {
        ADD_FAILURE() << "libpng cannot read " << file << ": " << image.message;
        return {};
    }
    image.format = PNG_FORMAT_RGBA;
    std::vector<std::uint8_t> px(PNG_IMAGE_SIZE(image));
    if (!png_image_finish_read(&image, nullptr, px.data(), 0, nullptr)) {
        ADD_FAILURE() << "libpng cannot decode " << file << ": " << image.message;
        return {};
    }
    width = static_cast<int>(image.width);
    height = static_cast<int>(image.height);
    return px;
}
} // namespace

TEST(Png, DecodesToTheSamePixels) {
    TempDir dir;
    std::mt19937 rng(7);
    // Noise (every filter's worst case), smooth gradients with alpha (the filters' good cases),
    // one pixel and a wide strip.
    for (const auto& [w, h, noise] : {std::tuple{1, 1, true}, std::tuple{5, 3, true}, std::tuple{64, 48, false},
                                      std::tuple{257, 31, true}, std::tuple{1000, 2, false}}) {
        std::vector<std::uint8_t> rgba(static_cast<std::size_t>(w) * h * 4);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (int c = 0; c < 4; ++c)
                    rgba[(static_cast<std::size_t>(y) * w + x) * 4 + c] =
                        noise ? static_cast<std::uint8_t>(rng()) : static_cast<std::uint8_t>(x * (c + 1) + 3 * y);
        const auto file = dir / ("p" + std::to_string(w) + "x" + std::to_string(h) + ".png");
        writePng(file, rgba, w, h);
        int dw = 0, dh = 0;
        const auto back = decodePng(file, dw, dh);
        EXPECT_EQ(dw, w);
        EXPECT_EQ(dh, h);
        EXPECT_TRUE(back == rgba) << w << "x" << h << " decodes to other pixels";
    }
}

TEST(Png, WriteFailureThrowsKeepsTheTargetAndLeavesNoTemporary) {
    TempDir dir;
    std::vector<std::uint8_t> old(4 * 4 * 4, 200), noise(256 * 256 * 4);
    std::mt19937 rng(3);
    for (auto& v : noise) v = static_cast<std::uint8_t>(rng());
    writePng(dir / "r.png", old, 4, 4);
    const std::string before = test::slurp(dir / "r.png");
    {
        const test::FileSizeLimit limit(20000); // the disk fills in the middle of the file
        EXPECT_THROW(writePng(dir / "r.png", noise, 256, 256), FileError);
        EXPECT_THROW(writePng(dir / "new.png", noise, 256, 256), FileError);
    }
    EXPECT_EQ(test::slurp(dir / "r.png"), before);
    EXPECT_EQ(test::folderEntries(dir.path()), std::vector<std::string>{"r.png"});
}

// ---------------------------------------------------------------------------------------------
// Broken MetaImage files: each must give a typed error (InputError), never a crash.

namespace {
std::string header(const std::string& dims, const std::string& spacing, const std::string& type = "MET_SHORT") {
    return "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
           "ElementSpacing = " + spacing + "\nDimSize = " + dims + "\nElementType = " + type +
           "\nElementDataFile = LOCAL\n";
}
} // namespace

TEST(MhaBroken, ZeroLengthAndMissing) {
    TempDir dir;
    test::spit(dir / "empty.mha", "");
    expectInputError(dir / "empty.mha", "empty");
    expectInputError(dir / "missing.mha", "no such");
    test::spit(dir / "garbage.nii", std::string(500, '\x7f'));
    expectInputError(dir / "garbage.nii");
    test::spit(dir / "garbage.nrrd", "NRRD0004\nthis is not a header\n");
    expectInputError(dir / "garbage.nrrd");
}

TEST(MhaBroken, TruncatedAndLyingHeaders) {
    TempDir dir;
    const Volume v = test::patternVolume(Grid::uniform({8, 8, 8}, {1, 1, 1}));
    writeMha(dir / "ok.mha", v);
    const std::string good = test::slurp(dir / "ok.mha");
    test::spit(dir / "trunc.mha", good.substr(0, good.size() - 100));
    expectInputError(dir / "trunc.mha");
    test::spit(dir / "trunc_header.mha", good.substr(0, 40));
    expectInputError(dir / "trunc_header.mha");
    const std::string payload(8 * 8 * 8 * 2, '\0');
    test::spit(dir / "liedims.mha", header("8 8 80", "1 1 1") + payload);
    expectInputError(dir / "liedims.mha");
    test::spit(dir / "lietype.mha", header("8 8 8", "1 1 1", "MET_DOUBLE") + payload);
    expectInputError(dir / "lietype.mha");
    test::spit(dir / "nanspacing.mha", header("8 8 8", "nan 1 1") + payload);
    expectInputError(dir / "nanspacing.mha");
    test::spit(dir / "negspacing.mha", header("8 8 8", "-1 0 1") + payload);
    expectInputError(dir / "negspacing.mha");
    test::spit(dir / "overflow.mha", header("4294967295 4294967295 4294967295", "1 1 1") + payload);
    expectInputError(dir / "overflow.mha");
    test::spit(dir / "huge.mha", header("60000 60000 60000", "1 1 1") + payload);
    expectInputError(dir / "huge.mha");
    test::spit(dir / "zero.mha", header("0 8 8", "1 1 1") + payload);
    expectInputError(dir / "zero.mha");
    // Voxel widths no CT has (loadVolume: 0.001 to 100 mm); at the bounds they load.
    for (const char* spacing : {"1e4 1 1", "1 1e-300 1", "1 1 100.5", "0.0009 1 1"}) {
        test::spit(dir / "width.mha", header("8 8 8", spacing) + payload);
        expectInputError(dir / "width.mha", "outside the 0.001 to 100 mm vcnav reads");
    }
    test::spit(dir / "bounds.mha", header("8 8 8", "0.001 100 1") + payload);
    EXPECT_EQ(loadVolume(dir / "bounds.mha").volume.grid().spacing(1), 100.0);
    // A single slice: the width across it is not used, any positive one loads.
    test::spit(dir / "one_slice.mha", header("8 8 1", "1 1 1e4") + payload.substr(0, 8 * 8 * 2));
    EXPECT_EQ(loadVolume(dir / "one_slice.mha").volume.grid().dim(2), 1);
    // Values that do not fit int16 HU.
    std::string big(8 * 8 * 8 * 4, '\0');
    const std::int32_t huge = 100000;
    std::memcpy(big.data(), &huge, 4);
    test::spit(dir / "int32.mha", header("8 8 8", "1 1 1", "MET_INT") + big);
    expectInputError(dir / "int32.mha", "int16");
    // A broken rectilinear field.
    std::string rect = good;
    rect.insert(rect.find("ElementType"), "VcnavCoordinatesZ = 0 1 2\n");
    test::spit(dir / "rect.mha", rect);
    expectInputError(dir / "rect.mha", "VcnavCoordinatesZ");
    std::string rect2 = good;
    rect2.insert(rect2.find("ElementType"), "VcnavCoordinatesZ = 0 1 2 3 3 4 5 6\n");
    test::spit(dir / "rect2.mha", rect2);
    expectInputError(dir / "rect2.mha");
}

// ElementDataFile as a LIST of slice files or a printf pattern (io/src/volume_read.cpp,
// sliceFiles): read in full they give the LOCAL file's voxels; where MetaIO would leave slices
// zero (a file missing or short, a name line missing, a pattern naming too few) or loop for
// ever (a step of 0), or the pattern is not a plain integer conversion, a one-line error. So
// does a LOCAL HeaderSize beyond the file or inside the header.
TEST(MhaBroken, SliceFilesReadInFullOrRefused) {
    TempDir dir;
    const Volume v = test::patternVolume(Grid::uniform({6, 5, 4}, {1, 1, 1}));
    writeMha(dir / "ok.mha", v);
    const std::string payload = mhaPayload(test::slurp(dir / "ok.mha"));
    ASSERT_EQ(payload.size(), 6u * 5u * 4u * 2u);
    const std::size_t slice = 6 * 5 * 2;
    for (int k = 0; k < 4; ++k) {
        char name[32];
        std::snprintf(name, sizeof name, "s%03d.raw", 10 + 2 * k);
        test::spit(dir / name, payload.substr(static_cast<std::size_t>(k) * slice, slice));
    }
    auto hdr = [](const std::string& dataFile) {
        return "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
               "ElementSpacing = 1 1 1\nDimSize = 6 5 4\nElementType = MET_SHORT\nElementDataFile = " + dataFile + "\n";
    };
    auto sameVoxels = [&](const std::string& file) {
        const LoadedVolume l = loadVolume(dir / file);
        ASSERT_EQ(l.volume.grid().dims(), v.grid().dims());
        for (int k = 0; k < 4; ++k)
            for (int j = 0; j < 5; ++j)
                for (int i = 0; i < 6; ++i) ASSERT_EQ(l.volume.at(i, j, k), v.at(i, j, k)) << file << " " << i << j << k;
    };
    test::spit(dir / "list.mhd", hdr("LIST") + "s010.raw\ns012.raw\ns014.raw\n" + (dir / "s016.raw").string() + "\n");
    sameVoxels("list.mhd");
    test::spit(dir / "list2d.mhd", hdr("LIST 2D") + "s010.raw\ns012.raw\ns014.raw\ns016.raw\n");
    sameVoxels("list2d.mhd");
    test::spit(dir / "pattern.mhd", hdr("s%03d.raw 10 16 2"));
    sameVoxels("pattern.mhd");
    test::spit(dir / "pattern2.mhd", hdr("s%03d.raw 10 17"));  // step (17 - 10) / 4 = 1: s011 is missing
    expectInputError(dir / "pattern2.mhd", "s011.raw");

    test::spit(dir / "list3d.mhd", hdr("LIST 3D") + "s010.raw\n");
    expectInputError(dir / "list3d.mhd", "as many dimensions as the image");
    test::spit(dir / "short_list.mhd", hdr("LIST") + "s010.raw\ns012.raw\ns014.raw\n");
    expectInputError(dir / "short_list.mhd", "lists 3 slice files, the volume needs 4");
    test::spit(dir / "no_newline.mhd", hdr("LIST") + "s010.raw\ns012.raw\ns014.raw\ns016.raw");
    expectInputError(dir / "no_newline.mhd", "lists 3");
    test::spit(dir / "blank.mhd", hdr("LIST") + "s010.raw\n\ns014.raw\ns016.raw\n");
    expectInputError(dir / "blank.mhd", "name 2");
    test::spit(dir / "missing.mhd", hdr("LIST") + "s010.raw\ns012.raw\nnone.raw\ns016.raw\n");
    expectInputError(dir / "missing.mhd", "none.raw");
    test::spit(dir / "s099.raw", payload.substr(0, slice - 1));
    test::spit(dir / "short_file.mhd", hdr("LIST") + "s010.raw\ns012.raw\ns099.raw\ns016.raw\n");
    expectInputError(dir / "short_file.mhd", "s099.raw");
    test::spit(dir / "few.mhd", hdr("s%03d.raw 10 14 2"));
    expectInputError(dir / "few.mhd", "names 3 slice files, the volume has 4");
    test::spit(dir / "step0.mhd", hdr("s%03d.raw 10 16 0"));
    expectInputError(dir / "step0.mhd", "step");
    test::spit(dir / "step0b.mhd", hdr("s%03d.raw 10 12")); // MetaIO's own step (12 - 10) / 4 = 0
    expectInputError(dir / "step0b.mhd", "step");
    for (const char* bad : {"s%s.raw 1 4 1", "s%d%d.raw", "s%n.raw", "s%%%d.raw", "s%5.raw", "s%03x.raw"}) {
        test::spit(dir / "fmt.mhd", hdr(bad));
        expectInputError(dir / "fmt.mhd", "one integer conversion");
    }
    test::spit(dir / "notint.mhd", hdr("s%03d.raw 1e3 16 2"));
    expectInputError(dir / "notint.mhd", "not an integer");
    test::spit(dir / "zlist.mhd", hdr("LIST").insert(hdr("LIST").find("ElementDataFile"), "CompressedData = True\n") + "s010.raw\n");
    expectInputError(dir / "zlist.mhd", "compressed slice files");

    // LOCAL with HeaderSize: MetaIO seeks there from the start of the file.
    const std::string local = hdr("LOCAL");
    const std::string withSize = local.substr(0, local.find("ElementDataFile")) + "HeaderSize = 999999\nElementDataFile = LOCAL\n";
    test::spit(dir / "hs_beyond.mha", withSize + payload);
    expectInputError(dir / "hs_beyond.mha", "holds 0");
    const std::string inside = local.substr(0, local.find("ElementDataFile")) + "HeaderSize = 20\nElementDataFile = LOCAL\n";
    test::spit(dir / "hs_inside.mha", inside + payload);
    expectInputError(dir / "hs_inside.mha", "inside the header");
    const std::string notInt = local.substr(0, local.find("ElementDataFile")) + "HeaderSize = 1e3\nElementDataFile = LOCAL\n";
    test::spit(dir / "hs_float.mha", notInt + payload);
    expectInputError(dir / "hs_float.mha", "HeaderSize '1e3' must be an integer");
    const std::string pad = "PADDING!"; // between the header and the voxels, skipped by HeaderSize
    std::string atSize;
    for (std::size_t n = 0; n != atSize.size() + pad.size();) { // HeaderSize = the header's length + the pad's
        if (!atSize.empty()) n = atSize.size() + pad.size();
        atSize = local.substr(0, local.find("ElementDataFile")) + "HeaderSize = " + std::to_string(n) +
                 "\nElementDataFile = LOCAL\n";
    }
    test::spit(dir / "hs_exact.mha", atSize + pad + payload);
    sameVoxels("hs_exact.mha");
}

TEST(MhaBroken, UnknownExtension) {
    TempDir dir;
    test::spit(dir / "a.xyz", "hello");
    expectInputError(dir / "a.xyz", "unknown volume format");
}

TEST(Nrrd, HandWrittenHeaderGeometryAndVoxels) {
    TempDir dir;
    // NRRD stores space directions as the vectors of each axis (LPS here): axis 0 along -x.
    std::string hdr = "NRRD0004\ntype: short\ndimension: 3\nspace: left-posterior-superior\nsizes: 3 2 2\n"
                      "space directions: (-0.5,0,0) (0,0.75,0) (0,0,2)\nspace origin: (10,20,30)\n"
                      "endian: little\nencoding: raw\n\n";
    std::vector<std::int16_t> vox(12);
    for (std::size_t i = 0; i < vox.size(); ++i) vox[i] = static_cast<std::int16_t>(-1000 + 10 * static_cast<int>(i));
    test::spit(dir / "a.nrrd", hdr + std::string(reinterpret_cast<const char*>(vox.data()), vox.size() * 2));
    const LoadedVolume l = loadVolume(dir / "a.nrrd");
    EXPECT_EQ(l.format, "nrrd");
    const Grid& g = l.volume.grid();
    EXPECT_EQ(g.dims(), (std::array<int, 3>{3, 2, 2}));
    EXPECT_DOUBLE_EQ(g.spacing(0), 0.5);
    EXPECT_DOUBLE_EQ(g.spacing(1), 0.75);
    EXPECT_DOUBLE_EQ(g.spacing(2), 2.0);
    EXPECT_DOUBLE_EQ(g.direction()[0][0], -1.0);
    EXPECT_DOUBLE_EQ(g.origin().y, 20.0);
    EXPECT_EQ(l.volume.values(), vox);
    // Truncated data.
    test::spit(dir / "t.nrrd", hdr + std::string(reinterpret_cast<const char*>(vox.data()), 10));
    expectInputError(dir / "t.nrrd");
    // ITK took a NaN spacing for 1 mm (found by an audit).
    const std::string voxels(reinterpret_cast<const char*>(vox.data()), vox.size() * 2);
    test::spit(dir / "nan.nrrd", "NRRD0004\ntype: short\ndimension: 3\nsizes: 3 2 2\nspacings: nan 1 1\n"
                                 "endian: little\nencoding: raw\n\n" + voxels);
    expectInputError(dir / "nan.nrrd", "'spacings' holds a value that is not a finite number");
    // NRRD's own "unknown thickness" is nan: allowed (vcnav does not use thicknesses).
    test::spit(dir / "thick.nrrd", "NRRD0004\ntype: short\ndimension: 3\nsizes: 3 2 2\nspacings: 1 1 1\n"
                                   "thicknesses: nan nan 2.5\nendian: little\nencoding: raw\n\n" + voxels);
    EXPECT_EQ(loadVolume(dir / "thick.nrrd").volume.values(), vox);
    std::string infDir = hdr;
    infDir.replace(infDir.find("(0,0,2)"), 7, "(0,0,inf)");
    test::spit(dir / "inf.nrrd", infDir + voxels);
    expectInputError(dir / "inf.nrrd", "space directions");
}

TEST(RealData, AbdomenNifti) {
    const auto p = test::sharedData("abdomen-ct-totalseg/example_ct.nii.gz");
    if (!p) GTEST_SKIP() << "shared data abdomen-ct-totalseg absent";
    const LoadedVolume l = loadVolume(*p);
    EXPECT_EQ(l.format, "nifti");
    // The data README lists the sizes in another order; ITK reports the file's axes as 122 x 101 x 112.
    EXPECT_EQ(l.volume.dims(), (std::array<int, 3>{122, 101, 112}));
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(l.volume.grid().spacing(a), 3.0, 0.05);
    const auto [lo, hi] = std::minmax_element(l.volume.values().begin(), l.volume.values().end());
    EXPECT_LE(*lo, -900); // air
    EXPECT_GE(*hi, 200);  // bone
    // mha round trip of real data is exact.
    TempDir dir;
    writeMha(dir / "x.mha", l.volume);
    const LoadedVolume m = loadVolume(dir / "x.mha");
    EXPECT_TRUE(m.volume.grid().sameGeometry(l.volume.grid()));
    EXPECT_EQ(m.volume.values(), l.volume.values());
}
