// NIfTI files and compressed MetaImage data, valid and damaged (io/src/volume_checks.cpp):
// every damage is an InputError with one line, never a crash, never zero-filled voxels.
#include "io_test_util.hpp"
#include "support/support.hpp"
#include "vcnav/io/errors.hpp"
#include "vcnav/io/volume_io.hpp"

#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

using namespace vcnav;
using namespace vcnav::io;
using vcnav::test::TempDir;
using vcnav::test::expectInputError;

namespace {

// A single-file NIfTI-1 volume, little endian, written field by field from the standard's
// offsets (an independent writer: the project itself writes no NIfTI).
struct Nifti1 {
    int nx = 6, ny = 5, nz = 4;
    short datatype = 4; // int16
    float pixdim[3] = {0.8f, 0.9f, 2.5f};
    float voxOffset = 352.0f;
    short qformCode = 0, sformCode = 1;
    float srow[3][4] = {{-0.8f, 0, 0, 10}, {0, -0.9f, 0, 20}, {0, 0, 2.5f, -30}};
    float quatern[3] = {0, 0, 0}, qoffset[3] = {0, 0, 0};
    std::vector<std::int16_t> shorts;
    std::vector<float> floats;

    std::string bytes() const {
        std::string h(352, '\0');
        auto put = [&](std::size_t at, const auto v) { std::memcpy(h.data() + at, &v, sizeof v); };
        put(0, std::int32_t{348});
        const short dim[8] = {3, static_cast<short>(nx), static_cast<short>(ny), static_cast<short>(nz), 1, 1, 1, 1};
        for (std::size_t i = 0; i < 8; ++i) put(40 + 2 * i, dim[i]);
        put(70, datatype);
        put(72, static_cast<short>(datatype == 16 ? 32 : 16));
        const float pd[8] = {1.0f, pixdim[0], pixdim[1], pixdim[2], 0, 0, 0, 0};
        for (std::size_t i = 0; i < 8; ++i) put(76 + 4 * i, pd[i]);
        put(108, voxOffset);
        put(112, 1.0f); // scl_slope
        put(116, 0.0f); // scl_inter
        put(123, static_cast<char>(10)); // xyzt_units: mm, s
        put(252, qformCode);
        put(254, sformCode);
        for (std::size_t i = 0; i < 3; ++i) {
            put(256 + 4 * i, quatern[i]);
            put(268 + 4 * i, qoffset[i]);
        }
        for (std::size_t r = 0; r < 3; ++r)
            for (std::size_t c = 0; c < 4; ++c) put(280 + 16 * r + 4 * c, srow[r][c]);
        std::memcpy(h.data() + 344, "n+1\0", 4);
        if (datatype == 16) h.append(reinterpret_cast<const char*>(floats.data()), floats.size() * 4);
        else h.append(reinterpret_cast<const char*>(shorts.data()), shorts.size() * 2);
        return h;
    }
    std::size_t count() const { return static_cast<std::size_t>(nx) * ny * nz; }
};

Nifti1 shortVolume() {
    Nifti1 n;
    for (std::size_t i = 0; i < n.count(); ++i) n.shorts.push_back(static_cast<std::int16_t>(-1000 + 3 * static_cast<int>(i)));
    return n;
}

std::string gzipOf(const std::string& data, int level = 6) {
    z_stream z{};
    EXPECT_EQ(deflateInit2(&z, level, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY), Z_OK);
    std::string out(deflateBound(&z, static_cast<uLong>(data.size())) + 64, '\0');
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
    z.avail_in = static_cast<uInt>(data.size());
    z.next_out = reinterpret_cast<Bytef*>(out.data());
    z.avail_out = static_cast<uInt>(out.size());
    EXPECT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
    out.resize(z.total_out);
    deflateEnd(&z);
    return out;
}
std::string zlibOf(const std::string& data) {
    uLongf n = compressBound(static_cast<uLong>(data.size()));
    std::string out(n, '\0');
    EXPECT_EQ(compress2(reinterpret_cast<Bytef*>(out.data()), &n, reinterpret_cast<const Bytef*>(data.data()),
                        static_cast<uLong>(data.size()), 6),
              Z_OK);
    out.resize(n);
    return out;
}

} // namespace

TEST(Nifti, HandWrittenFileLoadsWithItsVoxelsAndGeometry) {
    TempDir dir;
    const Nifti1 n = shortVolume();
    test::spit(dir / "a.nii", n.bytes());
    test::spit(dir / "a.nii.gz", gzipOf(n.bytes()));
    // Two gzip members one after the other (as `cat a.gz b.gz` makes): one stream to gzread.
    const std::string all = n.bytes();
    test::spit(dir / "two.nii.gz", gzipOf(all.substr(0, 400)) + gzipOf(all.substr(400)));
    for (const char* name : {"a.nii", "a.nii.gz", "two.nii.gz"}) {
        SCOPED_TRACE(name);
        const LoadedVolume l = loadVolume(dir / name);
        EXPECT_EQ(l.format, "nifti");
        ASSERT_EQ(l.volume.grid().dims(), (std::array<int, 3>{6, 5, 4}));
        EXPECT_NEAR(l.volume.grid().spacing(0), 0.8, 1e-6);
        EXPECT_NEAR(l.volume.grid().spacing(2), 2.5, 1e-6);
        for (int k = 0; k < 4; ++k)
            for (int j = 0; j < 5; ++j)
                for (int i = 0; i < 6; ++i)
                    ASSERT_EQ(l.volume.at(i, j, k), -1000 + 3 * (i + 6 * (j + 5 * k))) << i << " " << j << " " << k;
    }
}

TEST(Nifti, FloatVoxelsMustBeFinite) {
    TempDir dir;
    Nifti1 n;
    n.datatype = 16;
    for (std::size_t i = 0; i < n.count(); ++i) n.floats.push_back(static_cast<float>(i) - 500.0f);
    test::spit(dir / "ok.nii", n.bytes());
    EXPECT_EQ(loadVolume(dir / "ok.nii").volume.at(5, 4, 3), static_cast<std::int16_t>(n.count() - 1 - 500));
    n.floats[37] = std::numeric_limits<float>::quiet_NaN();
    test::spit(dir / "nan.nii", n.bytes());
    expectInputError(dir / "nan.nii", "voxel 37 is not finite");
    test::spit(dir / "nan.nii.gz", gzipOf(n.bytes()));
    expectInputError(dir / "nan.nii.gz", "voxel 37 is not finite");
    n.floats[37] = 0.0f;
    n.floats.back() = std::numeric_limits<float>::infinity();
    test::spit(dir / "inf.nii", n.bytes());
    expectInputError(dir / "inf.nii", "not finite");
}

// Float voxels that arrive split between inflated chunks (here gzip members of 7 bytes each, so
// that almost every voxel straddles two) are checked whole, with the right voxel number.
TEST(Nifti, FloatVoxelsSplitBetweenChunksAreCheckedWhole) {
    TempDir dir;
    Nifti1 n;
    n.datatype = 16;
    for (std::size_t i = 0; i < n.count(); ++i) n.floats.push_back(static_cast<float>(i) - 500.0f);
    auto members = [](const std::string& all) {
        std::string gz = gzipOf(all.substr(0, 352));
        for (std::size_t at = 352; at < all.size(); at += 7) gz += gzipOf(all.substr(at, 7));
        return gz;
    };
    test::spit(dir / "ok.nii.gz", members(n.bytes()));
    const LoadedVolume l = loadVolume(dir / "ok.nii.gz");
    EXPECT_EQ(l.volume.at(5, 4, 3), static_cast<std::int16_t>(n.count() - 1 - 500));
    EXPECT_EQ(l.volume.at(1, 0, 0), static_cast<std::int16_t>(1 - 500));
    for (const std::size_t bad : {std::size_t{0}, std::size_t{1}, std::size_t{38}, n.count() - 1}) {
        SCOPED_TRACE(bad);
        Nifti1 m = n;
        m.floats[bad] = std::numeric_limits<float>::quiet_NaN();
        test::spit(dir / "nan.nii.gz", members(m.bytes()));
        expectInputError(dir / "nan.nii.gz", "voxel " + std::to_string(bad) + " is not finite");
    }
}

TEST(Nifti, TruncatedOrLyingDataIsAnError) {
    TempDir dir;
    const std::string good = shortVolume().bytes();
    test::spit(dir / "short.nii", good.substr(0, good.size() - 2));
    expectInputError(dir / "short.nii", "truncated");
    test::spit(dir / "header-only.nii", good.substr(0, 348));
    expectInputError(dir / "header-only.nii", "truncated");
    test::spit(dir / "tiny.nii", good.substr(0, 200));
    expectInputError(dir / "tiny.nii", "ends inside the NIfTI header");
    Nifti1 far = shortVolume();
    far.voxOffset = 1e9f;
    test::spit(dir / "far.nii", far.bytes());
    expectInputError(dir / "far.nii", "truncated");
    Nifti1 neg = shortVolume();
    neg.voxOffset = -10.0f;
    test::spit(dir / "neg.nii", neg.bytes());
    expectInputError(dir / "neg.nii", "vox_offset");
    // The same damage inside a gzip stream that is itself intact.
    test::spit(dir / "short.nii.gz", gzipOf(good.substr(0, good.size() - 2)));
    expectInputError(dir / "short.nii.gz", "truncated");
}

TEST(Nifti, DamagedGzipIsAnError) {
    TempDir dir;
    // Incompressible voxels, so that a flipped byte lands in literal data and only the CRC sees it.
    Nifti1 n = shortVolume();
    std::uint32_t x = 12345;
    for (auto& v : n.shorts) {
        x = x * 1664525u + 1013904223u;
        v = static_cast<std::int16_t>(static_cast<int>(x >> 20) - 2048);
    }
    const std::string gz = gzipOf(n.bytes(), 0); // stored blocks
    test::spit(dir / "ok.nii.gz", gz);
    EXPECT_NO_THROW((void)loadVolume(dir / "ok.nii.gz"));
    test::spit(dir / "cut.nii.gz", gz.substr(0, gz.size() / 2));
    expectInputError(dir / "cut.nii.gz", "ends early");
    test::spit(dir / "no-trailer.nii.gz", gz.substr(0, gz.size() - 8));
    expectInputError(dir / "no-trailer.nii.gz", "ends early");
    std::string flipped = gz;
    flipped[flipped.size() / 2] = static_cast<char>(flipped[flipped.size() / 2] ^ 0x5a);
    test::spit(dir / "flipped.nii.gz", flipped);
    expectInputError(dir / "flipped.nii.gz", "damaged");
    std::string crc = gz;
    crc[crc.size() - 6] = static_cast<char>(crc[crc.size() - 6] ^ 1);
    test::spit(dir / "crc.nii.gz", crc);
    expectInputError(dir / "crc.nii.gz", "damaged");
    test::spit(dir / "garbage.nii.gz", std::string("\x1f\x8b") + std::string(300, '\x33'));
    expectInputError(dir / "garbage.nii.gz", "damaged");
}

TEST(Nifti, BadHeaderFieldsAreErrorsNotCrashes) {
    TempDir dir;
    const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
    struct Case {
        const char* name;
        void (*edit)(Nifti1&, float, float);
        const char* fragment;
    };
    const Case cases[] = {
        // ITK's SVD of a NaN or infinite sform aborted the process before this check.
        {"sform-nan", [](Nifti1& n, float q, float) { n.srow[0][0] = q; }, "srow_x[0]"},
        {"sform-inf", [](Nifti1& n, float, float i) { n.srow[1][3] = i; }, "srow_y[3]"},
        {"sform-singular", [](Nifti1& n, float, float) { n.srow[2][2] = 0.0f; }, "singular"},
        {"qoffset-nan", [](Nifti1& n, float q, float) { n.qformCode = 1; n.qoffset[1] = q; }, "qoffset_y"},
        {"quatern-nan", [](Nifti1& n, float q, float) { n.qformCode = 1; n.quatern[0] = q; }, "quatern_b"},
        {"pixdim-nan", [](Nifti1& n, float q, float) { n.pixdim[0] = q; }, "pixdim[1]"},
        {"pixdim-zero", [](Nifti1& n, float, float) { n.pixdim[2] = 0.0f; }, "pixdim[3]"},
        {"dim-zero", [](Nifti1& n, float, float) { n.ny = 0; }, "dim[2]"},
        {"datatype-complex", [](Nifti1& n, float, float) { n.datatype = 32; }, "datatype 32"},
    };
    for (const Case& c : cases) {
        SCOPED_TRACE(c.name);
        Nifti1 n = shortVolume();
        c.edit(n, nan, inf);
        test::spit(dir / (std::string(c.name) + ".nii"), n.bytes());
        expectInputError(dir / (std::string(c.name) + ".nii"), c.fragment);
    }
    std::string magic = shortVolume().bytes();
    magic[345] = 'x';
    test::spit(dir / "magic.nii", magic);
    expectInputError(dir / "magic.nii", "magic");
    std::string pair = shortVolume().bytes();
    pair[345] = 'i';
    test::spit(dir / "pair.nii", pair);
    expectInputError(dir / "pair.nii", ".hdr/.img");
    std::string size = shortVolume().bytes();
    size[0] = 0x39;
    test::spit(dir / "sizeof.nii", size);
    expectInputError(dir / "sizeof.nii", "not a NIfTI file");
}

TEST(MhaCompressed, DataMustInflateToTheVoxels) {
    TempDir dir;
    std::string raw(8 * 8 * 8 * 2, '\0');
    for (std::size_t i = 0; i < raw.size() / 2; ++i) {
        const std::int16_t v = static_cast<std::int16_t>(-1000 + static_cast<int>(i));
        std::memcpy(raw.data() + 2 * i, &v, 2);
    }
    auto header = [](const std::string& extra) {
        return "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
               "CompressedData = True\n" + extra + "ElementSpacing = 1 1 1\nDimSize = 8 8 8\n"
               "ElementType = MET_SHORT\nElementDataFile = LOCAL\n";
    };
    const std::string z = zlibOf(raw);
    test::spit(dir / "ok.mha", header("CompressedDataSize = " + std::to_string(z.size()) + "\n") + z);
    const LoadedVolume l = loadVolume(dir / "ok.mha");
    EXPECT_EQ(l.volume.at(7, 7, 7), -1000 + 511);
    // Uncompressed bytes under CompressedData = True: MetaIO returned uninitialised memory.
    test::spit(dir / "raw.mha", header("") + raw);
    expectInputError(dir / "raw.mha", "damaged");
    test::spit(dir / "cut.mha", header("") + z.substr(0, z.size() / 2));
    expectInputError(dir / "cut.mha", "ends early");
    // A valid stream of too few voxels.
    const std::string fewer = zlibOf(raw.substr(0, 100));
    test::spit(dir / "fewer.mha", header("") + fewer);
    expectInputError(dir / "fewer.mha", "inflates to 100 bytes");
}

TEST(MhaBroken, UnknownElementTypeIsBadInput) {
    TempDir dir;
    test::spit(dir / "bogus.mha", "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_BOGUS\n"
                                  "ElementDataFile = LOCAL\n" + std::string(16, '\0'));
    expectInputError(dir / "bogus.mha", "pixel type");
}
