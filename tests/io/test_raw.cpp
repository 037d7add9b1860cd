// Raw voxels with a JSON sidecar: good files in every type and byte order, and sidecars that lie.
#include "io_test_util.hpp"
#include "support/support.hpp"
#include "vcnav/io/errors.hpp"
#include "vcnav/io/volume_io.hpp"

#include <gtest/gtest.h>

#include <cstring>

using namespace vcnav;
using namespace vcnav::io;
using vcnav::test::TempDir;

namespace {
template <class T> std::string bytesOf(const std::vector<T>& v, bool bigEndian = false) {
    std::string s(v.size() * sizeof(T), '\0');
    std::memcpy(s.data(), v.data(), s.size());
    if (bigEndian)
        for (std::size_t i = 0; i < v.size(); ++i)
            std::reverse(s.begin() + static_cast<std::ptrdiff_t>(i * sizeof(T)),
                         s.begin() + static_cast<std::ptrdiff_t>((i + 1) * sizeof(T)));
    return s;
}
std::string errorOf(const std::filesystem::path& p) {
    try {
        (void)loadVolume(p);
    } catch (const InputError& e) {
        return e.what();
    }
    return "<no error>";
}
const char* kDims = R"("dims": [4, 3, 2], "spacing": [0.5, 0.75, 2.0])";
} // namespace

TEST(Raw, Int16LittleWithGeometry) {
    TempDir dir;
    std::vector<std::int16_t> v(24);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::int16_t>(-1024 + 100 * static_cast<int>(i));
    test::spit(dir / "a.raw", bytesOf(v));
    test::spit(dir / "a.raw.json", std::string("{") + kDims +
                                       R"(, "origin": [1, 2, 3], "type": "int16", "byte_order": "little",
        "direction": [[0, 1, 0], [1, 0, 0], [0, 0, -1]], "comment": "ignored"})");
    const LoadedVolume l = loadVolume(dir / "a.raw");
    EXPECT_EQ(l.format, "raw");
    EXPECT_EQ(l.volume.values(), v);
    const Grid& g = l.volume.grid();
    EXPECT_EQ(g.dims(), (std::array<int, 3>{4, 3, 2}));
    EXPECT_DOUBLE_EQ(g.spacing(1), 0.75);
    EXPECT_DOUBLE_EQ(g.origin().z, 3.0);
    // Rows of the matrix: axis 0 (column 0) points along +y.
    EXPECT_DOUBLE_EQ(g.direction()[0].y, 1.0);
    EXPECT_DOUBLE_EQ(g.direction()[2].z, -1.0);
}

TEST(Raw, TypesByteOrderRescaleAndXJson) {
    TempDir dir;
    std::vector<std::uint16_t> u(24);
    for (std::size_t i = 0; i < u.size(); ++i) u[i] = static_cast<std::uint16_t>(i * 50);
    test::spit(dir / "b.img", bytesOf(u, true));
    test::spit(dir / "b.json", std::string("{") + kDims +
                                   R"(, "type": "uint16", "byte_order": "big", "rescale_intercept": -1024})");
    const LoadedVolume l = loadVolume(dir / "b.img");
    for (std::size_t i = 0; i < u.size(); ++i) EXPECT_EQ(l.volume.values()[i], static_cast<int>(u[i]) - 1024);

    std::vector<float> f(24, -999.6f);
    test::spit(dir / "c.raw", std::string(16, 'H') + bytesOf(f));
    test::spit(dir / "c.raw.json", std::string("{") + kDims + R"(, "type": "float32", "byte_order": "little", "header_bytes": 16})");
    EXPECT_EQ(loadVolume(dir / "c.raw").volume.values()[5], -1000);

    std::vector<std::uint8_t> b(24, 7);
    test::spit(dir / "d.raw", bytesOf(b));
    test::spit(dir / "d.raw.json", std::string("{") + kDims + R"(, "type": "uint8"})");
    EXPECT_EQ(loadVolume(dir / "d.raw").volume.values()[23], 7);
}

TEST(Raw, SidecarsThatLie) {
    TempDir dir;
    const std::string data(24 * 2, '\0');
    test::spit(dir / "x.raw", data);
    auto with = [&](const std::string& json) {
        test::spit(dir / "x.raw.json", json);
        return errorOf(dir / "x.raw");
    };
    auto has = [](const std::string& msg, const std::string& a) {
        EXPECT_NE(msg.find(a), std::string::npos) << msg;
        EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    };
    const std::string tail = R"(, "type": "int16", "byte_order": "little"})";
    has(with(R"({"dims": [4, 3, 3], "spacing": [1, 1, 1])" + tail), "bytes");
    has(with(R"({"dims": [4, 3, 1], "spacing": [1, 1, 1])" + tail), "bytes");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "type": "float32", "byte_order": "little"})"), "bytes");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "type": "int16", "byte_order": "little", "header_bytes": 2})"), "bytes");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "type": "int16", "byte_order": "little", "header_bytes": 18446744073709551615})"), "");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "type": "int16", "byte_order": "middle"})"), "byte_order");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "type": "int16"})"), "byte_order");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "type": "complex", "byte_order": "little"})"), "'type'");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "type": 16, "byte_order": "little"})"), "'type'");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 0, 1])" + tail), "'spacing'");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1e999, 1])" + tail), "");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, "1", 1])" + tail), "'spacing'");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1])" + tail), "'spacing'");
    has(with(R"({"dims": [4, 3, 2])" + tail), "'spacing' is missing");
    has(with(R"({"dims": [4, 3, 2.5], "spacing": [1, 1, 1])" + tail), "'dims'");
    has(with(R"({"dims": [4, 3, -2], "spacing": [1, 1, 1])" + tail), "not positive");
    has(with(R"({"dims": [4294967296, 4294967296, 4294967296], "spacing": [1, 1, 1])" + tail), "dimension");
    has(with(R"({"dims": [18446744073709551615, 3, 2], "spacing": [1, 1, 1])" + tail), "dimension");
    has(with(R"({"dims": [65536, 65536, 65536], "spacing": [1, 1, 1])" + tail), "GiB");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "origin": [0, 0])" + tail), "'origin'");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "direction": [[1, 0, 0], [0, 1, 0], [0, 1, 0]])" + tail),
        "orthonormal");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "direction": [1, 0, 0])" + tail), "'direction'");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "rescale_slope": 0)" + tail), "rescale_slope");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "rescale_slope": 1e6, "type": "uint8"})"), "bytes");
    has(with(R"({"dims": [4, 3, 2)"), "invalid JSON");
    has(with(""), "invalid JSON");
    has(with("[" + std::string(10000, '[')), "nesting");
    has(with("[1, 2]"), "object");
    // Values that overflow int16 after rescaling.
    test::spit(dir / "x.raw", std::string(24 * 2, '\x7f'));
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "rescale_slope": 2)" + tail), "int16");
    // Zero-length data file.
    test::spit(dir / "x.raw", "");
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1])" + tail), "bytes");
    // NaN voxels in float data.
    std::vector<float> nan(24, std::nanf(""));
    test::spit(dir / "x.raw", bytesOf(nan));
    has(with(R"({"dims": [4, 3, 2], "spacing": [1, 1, 1], "type": "float32", "byte_order": "little"})"), "not finite");
}
