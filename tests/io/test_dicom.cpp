// DICOM folders: series generated in the test with vcnav's slice writer (GDCM underneath), with
// the quirks real archives have, and the broken series that must be refused with a clear message.
#include "io_test_util.hpp"
#include "support/support.hpp"
#include "vcnav/io/dicom_slice.hpp"
#include "vcnav/io/errors.hpp"
#include "vcnav/io/volume_io.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>

using namespace vcnav;
using namespace vcnav::io;
using vcnav::test::TempDir;
namespace fs = std::filesystem;

namespace {

// A 4 x 3 slice (columns x rows) at z (mm, on the normal of an axial IOP), with value base + pixel index.
DicomSliceSpec slice(const std::string& seriesUid, double z, int base, int instance) {
    DicomSliceSpec s;
    s.seriesUid = seriesUid;
    s.seriesDescription = "test " + seriesUid;
    s.instanceNumber = instance;
    s.rows = 3;
    s.columns = 4;
    s.pixelSpacing = std::array<double, 2>{0.75, 0.5}; // between rows (y), between columns (x)
    s.imageOrientation = std::array<double, 6>{1, 0, 0, 0, 1, 0};
    s.imagePosition = std::array<double, 3>{-10.0, 20.0, z};
    std::vector<std::int16_t> px(12);
    for (int i = 0; i < 12; ++i) px[static_cast<std::size_t>(i)] = static_cast<std::int16_t>(base + i);
    s.pixelData = std::vector<std::uint8_t>(reinterpret_cast<const std::uint8_t*>(px.data()),
                                            reinterpret_cast<const std::uint8_t*>(px.data()) + 24);
    return s;
}

std::string randomName(std::mt19937& rng) {
    static const char* alphabet = "abcdefghijklmnopqrstuvwxyz0123456789";
    std::string n;
    for (int i = 0; i < 12; ++i) n += alphabet[rng() % 36];
    return n; // no extension, like many archives
}

// Writes a series of slices at the given z positions; file names random, instance numbers
// reversed against position, so that neither can be mistaken for the order.
void writeSeries(const fs::path& dir, const std::string& uid, const std::vector<double>& z, std::mt19937& rng,
                 const std::function<void(DicomSliceSpec&, std::size_t)>& tweak = {}) {
    for (std::size_t k = 0; k < z.size(); ++k) {
        DicomSliceSpec s = slice(uid, z[k], static_cast<int>(100 * k), static_cast<int>(z.size() - k));
        if (tweak) tweak(s, k);
        writeDicomSlice(dir / randomName(rng), s);
    }
}

std::string dicomError(const fs::path& dir, const LoadOptions& opt = {}) {
    try {
        (void)loadVolume(dir, opt);
    } catch (const DicomError& e) {
        const std::string m = e.what();
        EXPECT_EQ(m.find('\n'), std::string::npos);
        return m;
    } catch (const InputError& e) {
        return std::string("other InputError: ") + e.what();
    }
    return "<no error>";
}

#define EXPECT_CONTAINS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << (text)

} // namespace

TEST(Dicom, WriteSeriesRoundTripObliqueExact) {
    TempDir dir;
    const Grid g = Grid::uniform({5, 4, 6}, {0.5, 0.75, 1.25}, {-100.5, 50.25, -300.0}, test::obliqueDirection());
    const Volume v = test::patternVolume(g);
    writeDicomSeries(dir / "series", v, "round trip");
    const LoadedVolume l = loadVolume(dir / "series");
    EXPECT_EQ(l.format, "dicom");
    ASSERT_TRUE(l.series);
    EXPECT_EQ(l.series->slices, 6);
    EXPECT_EQ(l.series->modality, "CT");
    EXPECT_EQ(l.series->description, "round trip");
    EXPECT_TRUE(l.otherSeries.empty());
    const Grid& r = l.volume.grid();
    ASSERT_EQ(r.dims(), g.dims());
    EXPECT_EQ(r.kind(), GridKind::Regular);
    for (int a = 0; a < 3; ++a) {
        EXPECT_NEAR(r.spacing(a), g.spacing(a), 1e-9);
        EXPECT_NEAR(r.origin()[a], g.origin()[a], 1e-9);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(r.direction()[c][a], g.direction()[c][a], 1e-9);
    }
    EXPECT_EQ(l.volume.values(), v.values());
}

TEST(Dicom, WriteSeriesRectilinearZ) {
    TempDir dir;
    const std::vector<double> z = {0.0, 1.0, 2.0, 4.5, 5.0};
    const Grid g = Grid::rectilinear({std::vector<double>{0, 1, 2}, std::vector<double>{0, 1}, z}, {1, 2, 3});
    const Volume v = test::patternVolume(g);
    writeDicomSeries(dir.path(), v, "rect");
    const LoadedVolume l = loadVolume(dir.path());
    EXPECT_EQ(l.volume.grid().kind(), GridKind::Rectilinear);
    for (std::size_t k = 0; k < z.size(); ++k) EXPECT_DOUBLE_EQ(l.volume.grid().coord(2, static_cast<int>(k)), z[k]);
    EXPECT_EQ(l.volume.values(), v.values());
    EXPECT_FALSE(l.notes.empty());
}

TEST(Dicom, FailedSeriesWriteLeavesNoPartialSeries) {
    TempDir dir;
    const Grid g = Grid::uniform({64, 64, 5}, {1, 1, 1});
    const Volume v = test::patternVolume(g);
    fs::create_directory(dir / "empty");
    for (const fs::path& target : {dir / "series", dir / "empty"}) {
        // A slice holds 8 KiB of pixels: the disk fills in the middle of the first one. GDCM
        // asserted (aborted the process) when its file stream failed there.
        const test::FileSizeLimit limit(4000);
        EXPECT_THROW(writeDicomSeries(target, v, "full disk"), FileError);
    }
    EXPECT_EQ(test::folderEntries(dir.path()), std::vector<std::string>{"empty"});
    EXPECT_TRUE(fs::is_empty(dir / "empty"));
    // A folder that holds files is refused, and keeps them.
    test::spit(dir / "empty" / "x.txt", "x");
    EXPECT_THROW(writeDicomSeries(dir / "empty", v, "not empty"), FileError);
    EXPECT_EQ(test::folderEntries(dir / "empty"), std::vector<std::string>{"x.txt"});
    // An empty one receives the series.
    fs::remove(dir / "empty" / "x.txt");
    writeDicomSeries(dir / "empty", v, "fits");
    EXPECT_EQ(loadVolume(dir / "empty").volume.values(), v.values());
}

TEST(Dicom, SeveralSeriesShuffledNamesOtherFiles) {
    TempDir dir;
    std::mt19937 rng(7);
    writeSeries(dir.path(), "1.2.3.100", {0, 2, 4, 6, 8}, rng);
    writeSeries(dir.path(), "1.2.3.200", {0, 1, 2}, rng);
    fs::create_directories(dir / "sub" / "deeper");
    writeSeries(dir / "sub" / "deeper", "1.2.3.300", {0, 1, 2, 3, 4, 5, 6, 7}, rng,
                [](DicomSliceSpec& s, std::size_t) { s.modality = "MR"; });
    test::spit(dir / "README.txt", "not a DICOM file\n");
    test::spit(dir / "DICM_fake", std::string(128, '\0') + "DICMgarbage");
    test::spit(dir / "empty", "");
    test::spit(dir / "sub" / "binary.bin", std::string(4096, '\x08'));

    const LoadedVolume l = loadVolume(dir.path());
    ASSERT_TRUE(l.series);
    EXPECT_EQ(l.series->uid, "1.2.3.100"); // CT with most slices; the MR has more but is not CT
    EXPECT_EQ(l.volume.dims(), (std::array<int, 3>{4, 3, 5}));
    ASSERT_EQ(l.otherSeries.size(), 2u);
    std::vector<std::string> others = {l.otherSeries[0].uid, l.otherSeries[1].uid};
    std::sort(others.begin(), others.end());
    EXPECT_EQ(others, (std::vector<std::string>{"1.2.3.200", "1.2.3.300"}));

    LoadOptions opt;
    opt.seriesUid = "1.2.3.200";
    const LoadedVolume b = loadVolume(dir.path(), opt);
    EXPECT_EQ(b.series->uid, "1.2.3.200");
    EXPECT_EQ(b.volume.dims()[2], 3);
    for (const std::string& n : l.notes) EXPECT_EQ(n.find("not CT"), std::string::npos) << n;
    opt.seriesUid = "1.2.3.300";
    const LoadedVolume mr = loadVolume(dir.path(), opt);
    EXPECT_EQ(mr.series->modality, "MR");
    // Its values are read as HU all the same, and a note says it is not a CT.
    EXPECT_TRUE(std::any_of(mr.notes.begin(), mr.notes.end(),
                            [](const std::string& n) { return n.find("the series is MR, not CT") != std::string::npos; }));
    opt.seriesUid = "9.9.9";
    const std::string e = dicomError(dir.path(), opt);
    EXPECT_CONTAINS(e, "no series with UID 9.9.9");
    EXPECT_CONTAINS(e, "1.2.3.100");
}

TEST(Dicom, SortsByPositionNotInstanceOrName) {
    TempDir dir;
    std::mt19937 rng(11);
    // Written in a shuffled order, instance numbers reversed; slice k has values 100k + i.
    std::vector<double> z = {-50, -48, -46, -44, -42, -40};
    std::vector<std::size_t> perm = {3, 0, 5, 1, 4, 2};
    for (std::size_t p : perm) {
        DicomSliceSpec s = slice("1.5", z[p], static_cast<int>(100 * p), static_cast<int>(10 - p));
        writeDicomSlice(dir / randomName(rng), s);
    }
    const LoadedVolume l = loadVolume(dir.path());
    ASSERT_EQ(l.volume.dims()[2], 6);
    for (int k = 0; k < 6; ++k) EXPECT_EQ(l.volume.at(0, 0, k), 100 * k) << k;
    EXPECT_DOUBLE_EQ(l.volume.grid().origin().z, -50.0);
    EXPECT_DOUBLE_EQ(l.volume.grid().spacing(2), 2.0);
    EXPECT_DOUBLE_EQ(l.volume.grid().spacing(0), 0.5);  // between columns
    EXPECT_DOUBLE_EQ(l.volume.grid().spacing(1), 0.75); // between rows
    EXPECT_EQ(l.volume.at(3, 0, 0), 3);                 // pixel index i + 4 j: x fastest
    EXPECT_EQ(l.volume.at(0, 1, 0), 4);
}

// Patient Position (0018,5100), which says where gravity pulls (the cleansing's up): read from
// the series by vcnav's own header walk, absent when the files have none; writeDicomSeries
// writes it.
TEST(Dicom, PatientPositionIsReadAndWritten) {
    TempDir dir;
    std::mt19937 rng(4);
    fs::create_directory(dir / "prone");
    fs::create_directory(dir / "none");
    writeSeries(dir / "prone", "1.7", {0, 2, 4}, rng, [](DicomSliceSpec& s, std::size_t) { s.patientPosition = "HFP"; });
    writeSeries(dir / "none", "1.8", {0, 2, 4}, rng);
    const LoadedVolume prone = loadVolume(dir / "prone");
    EXPECT_EQ(prone.patientPosition, "HFP");
    ASSERT_TRUE(prone.series);
    EXPECT_EQ(prone.series->patientPosition, "HFP");
    EXPECT_EQ(loadVolume(dir / "none").patientPosition, "");
    writeDicomSeries(dir / "written", prone.volume, "round trip", "FFDL");
    EXPECT_EQ(loadVolume(dir / "written").patientPosition, "FFDL");
    writeMha(dir / "p.mha", prone.volume); // MetaImage has no such field
    EXPECT_EQ(loadVolume(dir / "p.mha").patientPosition, "");
    // Words are written as their DICOM codes; anything else is refused before a file is written.
    writeDicomSeries(dir / "word", prone.volume, "word", "prone");
    EXPECT_EQ(loadVolume(dir / "word").patientPosition, "HFP");
    EXPECT_THROW(writeDicomSeries(dir / "bad", prone.volume, "bad", "sideways"), FileError);
    EXPECT_FALSE(fs::exists(dir / "bad"));
    // Slices that disagree: the first along the normal counts, and a note says so.
    fs::create_directory(dir / "mixed");
    writeSeries(dir / "mixed", "1.9", {0, 2, 4}, rng,
                [](DicomSliceSpec& s, std::size_t k) { s.patientPosition = k == 0 ? "FFS" : "HFS"; });
    const LoadedVolume mixed = loadVolume(dir / "mixed");
    EXPECT_EQ(mixed.patientPosition, "FFS");
    ASSERT_FALSE(mixed.notes.empty());
    EXPECT_CONTAINS(mixed.notes.back(), "the slices disagree on Patient Position (FFS, HFS)");
}

TEST(Dicom, NormalPointingDownAndFeetFirst) {
    // Column direction (0,-1,0): the normal is -z; slices are ordered along it, and the voxel at
    // (0,0,k) sits at the IPP of the file that holds its values.
    TempDir dir;
    std::mt19937 rng(3);
    writeSeries(dir.path(), "1.6", {10, 12, 14, 16}, rng, [](DicomSliceSpec& s, std::size_t) {
        s.imageOrientation = std::array<double, 6>{1, 0, 0, 0, -1, 0};
    });
    const LoadedVolume l = loadVolume(dir.path());
    const Grid& g = l.volume.grid();
    EXPECT_NEAR(g.direction()[2].z, -1.0, 1e-12);
    for (int k = 0; k < 4; ++k) {
        const glm::dvec3 w = g.indexToWorld({0, 0, static_cast<double>(k)});
        // Slice written k-th (value 100k) sits at z = 10 + 2k.
        const int kk = l.volume.at(0, 0, k) / 100;
        EXPECT_NEAR(w.z, 10 + 2 * kk, 1e-9);
        EXPECT_NEAR(w.x, -10, 1e-9);
        EXPECT_NEAR(w.y, 20, 1e-9);
    }
    EXPECT_EQ(l.volume.at(0, 0, 0), 300); // the highest z comes first along -z
}

TEST(Dicom, UnsignedTwelveBitsWithInterceptAndGarbageHighBits) {
    TempDir dir;
    std::mt19937 rng(5);
    writeSeries(dir.path(), "1.7", {0, 3, 6}, rng, [](DicomSliceSpec& s, std::size_t k) {
        s.bitsStored = 12;
        s.highBit = 11;
        s.pixelRepresentation = 0;
        s.rescaleIntercept = -1024.0;
        s.rescaleSlope = 1.0;
        std::vector<std::uint16_t> px(12);
        for (std::size_t i = 0; i < 12; ++i)
            px[i] = static_cast<std::uint16_t>(0xF000u | (i == 0 ? 0u : i == 1 ? 4095u : 1000u + 10u * k)); // overlay bits set
        s.pixelData = std::vector<std::uint8_t>(reinterpret_cast<const std::uint8_t*>(px.data()),
                                                reinterpret_cast<const std::uint8_t*>(px.data()) + 24);
    });
    const LoadedVolume l = loadVolume(dir.path());
    EXPECT_EQ(l.volume.at(0, 0, 0), -1024);
    EXPECT_EQ(l.volume.at(1, 0, 0), 4095 - 1024);
    EXPECT_EQ(l.volume.at(2, 0, 2), 1000 + 20 - 1024);
}

TEST(Dicom, SignedTwelveBitsSlopeAndEightBit) {
    TempDir dir;
    std::mt19937 rng(6);
    writeSeries(dir / "", "1.8", {0, 1}, rng, [](DicomSliceSpec& s, std::size_t) {
        s.bitsStored = 12;
        s.highBit = 11;
        s.pixelRepresentation = 1;
        s.rescaleSlope = 2.5;
        s.rescaleIntercept = 10;
        std::vector<std::uint16_t> px(12, 0x0FFB); // -5 in 12-bit two's complement, high bits clear
        px[1] = 0x07FF;                            // +2047
        s.pixelData = std::vector<std::uint8_t>(reinterpret_cast<const std::uint8_t*>(px.data()),
                                                reinterpret_cast<const std::uint8_t*>(px.data()) + 24);
    });
    const LoadedVolume l = loadVolume(dir.path());
    EXPECT_EQ(l.volume.at(0, 0, 0), static_cast<int>(std::nearbyint(-5 * 2.5 + 10)));
    EXPECT_EQ(l.volume.at(1, 0, 1), static_cast<int>(std::nearbyint(2047 * 2.5 + 10)));

    TempDir dir8;
    writeSeries(dir8.path(), "1.9", {0, 1}, rng, [](DicomSliceSpec& s, std::size_t) {
        s.bitsAllocated = 8;
        s.bitsStored = 8;
        s.highBit = 7;
        s.pixelRepresentation = 0;
        s.rescaleIntercept = -100;
        s.pixelData = std::vector<std::uint8_t>(12, 200);
    });
    EXPECT_EQ(loadVolume(dir8.path()).volume.at(3, 2, 1), 100);
}

// A rescale that puts values above int16 is refused (no CT value lies there); one that puts
// them below (padding) clamps them to -32768 and says so in a note.
TEST(Dicom, RescaleAboveInt16IsRefusedBelowIsClamped) {
    TempDir big, pad;
    std::mt19937 rng(9);
    writeSeries(big.path(), "1.11", {0, 1}, rng, [](DicomSliceSpec& s, std::size_t) { s.rescaleSlope = 1e30; });
    test::expectInputError(big.path(), "does not fit int16 HU");
    writeSeries(pad.path(), "1.12", {0, 1}, rng, [](DicomSliceSpec& s, std::size_t) {
        s.pixelRepresentation = 1;
        s.rescaleIntercept = -1024;
        std::vector<std::int16_t> px(12, 100);
        px[0] = -32768; // padding
        s.pixelData = std::vector<std::uint8_t>(reinterpret_cast<const std::uint8_t*>(px.data()),
                                                reinterpret_cast<const std::uint8_t*>(px.data()) + 24);
    });
    const LoadedVolume l = loadVolume(pad.path());
    EXPECT_EQ(l.volume.at(0, 0, 0), -32768);
    EXPECT_EQ(l.volume.at(1, 0, 0), 100 - 1024);
    EXPECT_NE(std::find_if(l.notes.begin(), l.notes.end(), [](const std::string& n) { return n.find("clamped") != std::string::npos; }),
              l.notes.end());
    // A Pixel Padding Value at the top of an unsigned range (65535 - 1024 lies above int16): the
    // padded pixels are -32768, the series loads; without the padding tag it is refused.
    for (const bool tagged : {true, false}) {
        TempDir top;
        writeSeries(top.path(), tagged ? "1.13" : "1.14", {0, 1}, rng, [&](DicomSliceSpec& s, std::size_t) {
            s.pixelRepresentation = 0;
            s.rescaleIntercept = -1024;
            if (tagged) s.pixelPaddingValue = 65535;
            std::vector<std::uint16_t> px(12, 1100);
            px[0] = 65535;
            s.pixelData = std::vector<std::uint8_t>(reinterpret_cast<const std::uint8_t*>(px.data()),
                                                    reinterpret_cast<const std::uint8_t*>(px.data()) + 24);
        });
        if (!tagged) {
            test::expectInputError(top.path(), "does not fit int16 HU");
            continue;
        }
        const LoadedVolume t = loadVolume(top.path());
        EXPECT_EQ(t.volume.at(0, 0, 1), -32768);
        EXPECT_EQ(t.volume.at(2, 0, 1), 1100 - 1024);
    }
}

TEST(Dicom, UnevenGapsGiveRectilinearExactPositions) {
    TempDir dir;
    std::mt19937 rng(8);
    const std::vector<double> z = {-20.0, -19.0, -18.0, -15.5, -15.0, -12.0};
    writeSeries(dir.path(), "1.10", z, rng);
    const LoadedVolume l = loadVolume(dir.path());
    const Grid& g = l.volume.grid();
    EXPECT_EQ(g.kind(), GridKind::Rectilinear);
    EXPECT_DOUBLE_EQ(g.origin().z, -20.0);
    for (int k = 0; k < 6; ++k) {
        EXPECT_DOUBLE_EQ(g.indexToWorld({0, 0, static_cast<double>(k)}).z, z[static_cast<std::size_t>(k)]);
        EXPECT_EQ(l.volume.at(0, 0, k), 100 * k);
    }
    ASSERT_FALSE(l.notes.empty());
    EXPECT_CONTAINS(l.notes[0], "uneven");
    // A convert-like round trip through .mha keeps the exact positions.
    TempDir out;
    writeMha(out / "r.mha", l.volume);
    const LoadedVolume m = loadVolume(out / "r.mha");
    EXPECT_TRUE(m.volume.grid().sameGeometry(g));
    EXPECT_EQ(m.volume.grid().kind(), GridKind::Rectilinear);
    EXPECT_EQ(m.volume.values(), l.volume.values());
}

TEST(Dicom, EmptySeriesUidFallsBackToOtherKeys) {
    TempDir dir;
    std::mt19937 rng(9);
    auto noUid = [](int number) {
        return [number](DicomSliceSpec& s, std::size_t) {
            s.seriesUid.reset();
            s.seriesNumber = number;
        };
    };
    writeSeries(dir.path(), "", {0, 1, 2, 3}, rng, noUid(2));
    writeSeries(dir.path(), "", {0, 1}, rng, noUid(3));
    const LoadedVolume l = loadVolume(dir.path());
    ASSERT_TRUE(l.series);
    EXPECT_EQ(l.series->uid, "");
    EXPECT_EQ(l.volume.dims()[2], 4);
    EXPECT_EQ(l.otherSeries.size(), 1u);
}

TEST(DicomBroken, Refusals) {
    std::mt19937 rng(10);
    {
        TempDir dir;
        writeSeries(dir.path(), "2.1", {0, 1, 1, 2}, rng);
        EXPECT_CONTAINS(dicomError(dir.path()), "duplicate slice position");
    }
    {
        TempDir dir;
        writeSeries(dir.path(), "2.2", {0, 1, 2}, rng, [](DicomSliceSpec& s, std::size_t k) {
            if (k == 1) {
                s.rows = 2;
                s.pixelData->resize(16);
            }
        });
        EXPECT_CONTAINS(dicomError(dir.path()), "mixed image sizes");
    }
    {
        TempDir dir;
        writeSeries(dir.path(), "2.3", {0, 1, 2}, rng, [](DicomSliceSpec& s, std::size_t k) {
            if (k == 2) s.imageOrientation = std::array<double, 6>{0, 1, 0, 0, 0, -1};
        });
        EXPECT_CONTAINS(dicomError(dir.path()), "mixed orientations");
    }
    {
        TempDir dir; // gantry tilt: positions drift in y by 0.3 mm per mm of z (about 17 deg)
        writeSeries(dir.path(), "2.4", {0, 1, 2, 3}, rng, [](DicomSliceSpec& s, std::size_t k) {
            (*s.imagePosition)[1] += 0.3 * static_cast<double>(k);
        });
        EXPECT_CONTAINS(dicomError(dir.path()), "gantry tilt");
    }
    {
        TempDir dir;
        writeSeries(dir.path(), "2.5", {0, 1, 2}, rng, [](DicomSliceSpec& s, std::size_t k) {
            if (k == 1) s.pixelData.reset();
        });
        EXPECT_CONTAINS(dicomError(dir.path()), "pixel data");
    }
    {
        TempDir dir;
        writeSeries(dir.path(), "2.6", {0, 1, 2}, rng, [](DicomSliceSpec& s, std::size_t k) {
            if (k == 1) s.pixelData->resize(10);
        });
        EXPECT_CONTAINS(dicomError(dir.path()), "pixel data");
    }
    {
        TempDir dir;
        writeSeries(dir.path(), "2.7", {0, 1, 2}, rng, [](DicomSliceSpec& s, std::size_t k) {
            if (k == 0) s.imagePosition.reset();
        });
        EXPECT_CONTAINS(dicomError(dir.path()), "Image Position");
    }
    {
        TempDir dir;
        writeSeries(dir.path(), "2.8", {0, 1, 2}, rng, [](DicomSliceSpec& s, std::size_t) {
            s.imageOrientation = std::array<double, 6>{1, 0, 0, 0.5, 0.5, 0};
        });
        EXPECT_CONTAINS(dicomError(dir.path()), "Orientation");
    }
    {
        TempDir dir;
        writeSeries(dir.path(), "2.9", {0, 1, 2}, rng, [](DicomSliceSpec& s, std::size_t k) {
            if (k == 2) s.pixelSpacing = std::array<double, 2>{0.8, 0.5};
        });
        EXPECT_CONTAINS(dicomError(dir.path()), "mixed pixel spacings");
    }
    {
        TempDir dir; // a truncated slice file
        writeSeries(dir.path(), "2.10", {0, 1, 2}, rng);
        for (const auto& e : fs::directory_iterator(dir.path())) {
            const std::string bytes = test::slurp(e.path());
            test::spit(e.path(), bytes.substr(0, bytes.size() - 7));
            break;
        }
        EXPECT_CONTAINS(dicomError(dir.path()), "truncated");
    }
    {
        // Cut inside the header: Debian's GDCM asserts (aborts) on such a file, so the reader
        // must refuse it before GDCM parses it. Every cut position in the first 400 bytes.
        TempDir dir;
        writeSeries(dir.path(), "2.12", {0}, rng);
        const fs::path one = fs::directory_iterator(dir.path())->path();
        const std::string bytes = test::slurp(one);
        for (std::size_t cut = 0; cut < std::min<std::size_t>(400, bytes.size()); cut += 7) {
            test::spit(one, bytes.substr(0, cut));
            const std::string m = dicomError(dir.path());
            EXPECT_TRUE(m.find("truncated") != std::string::npos || m.find("no DICOM images") != std::string::npos)
                << "cut at " << cut << ": " << m;
        }
    }
    {
        TempDir dir;
        test::spit(dir / "a.txt", "hello");
        EXPECT_CONTAINS(dicomError(dir.path()), "no DICOM images");
        TempDir empty;
        EXPECT_CONTAINS(dicomError(empty.path()), "no DICOM images");
    }
    {
        // A slice file emptied or overwritten with other bytes: once it was skipped as "not
        // DICOM" and the series loaded with a gap where the slice was.
        for (const std::string& bytes : {std::string(), std::string(3000, '\x5c')}) {
            TempDir dir;
            writeSeries(dir.path(), "2.13", {0, 1, 2, 3}, rng);
            test::spit(dir / "slice-0004.DCM", bytes);
            const std::string m = dicomError(dir.path());
            EXPECT_CONTAINS(m, "slice-0004.DCM");
            EXPECT_CONTAINS(m, "named as a DICOM file");
            fs::rename(dir / "slice-0004.DCM", dir / "slice-0004.bak"); // another name: ignored
            EXPECT_EQ(loadVolume(dir.path()).volume.dims()[2], 4);
        }
    }
    {
        TempDir dir; // NaN in a position
        writeSeries(dir.path(), "2.11", {0, 1}, rng, [](DicomSliceSpec& s, std::size_t k) {
            if (k == 1) (*s.imagePosition)[0] = std::nan("");
        });
        EXPECT_CONTAINS(dicomError(dir.path()), "Image Position");
    }
}

TEST(DicomRealData, ChestLungFcp) {
    const auto p = test::sharedData("chest-ct-lungfcp");
    if (!p) GTEST_SKIP() << "shared data chest-ct-lungfcp absent";
    const LoadedVolume l = loadVolume(*p);
    const Grid& g = l.volume.grid();
    EXPECT_EQ(g.dims(), (std::array<int, 3>{512, 512, 98}));
    EXPECT_NEAR(g.spacing(0), 0.76, 0.005);
    EXPECT_NEAR(g.spacing(1), 0.76, 0.005);
    // 2 mm thick slices reconstructed every 1 mm (the IPP gaps are what counts for geometry).
    EXPECT_NEAR(g.spacing(2), 1.0, 1e-6);
    EXPECT_NE(g.kind(), GridKind::Rectilinear);
    ASSERT_TRUE(l.series);
    EXPECT_EQ(l.series->slices, 98);
    EXPECT_EQ(l.patientPosition, "HFS");
    // Air outside the body is about -1000 HU: the mean of the first row of slice 0.
    double air = 0.0;
    for (int i = 0; i < 512; ++i) air += l.volume.at(i, 0, 0);
    air /= 512.0;
    EXPECT_NEAR(air, -1000.0, 60.0);
    const auto [lo, hi] = std::minmax_element(l.volume.values().begin(), l.volume.values().end());
    EXPECT_GE(*lo, -2048);
    EXPECT_GE(*hi, 500); // bone
    TempDir dir;
    writeMha(dir / "c.mha", l.volume);
    const LoadedVolume m = loadVolume(dir / "c.mha");
    EXPECT_TRUE(m.volume.grid().sameGeometry(g));
    EXPECT_EQ(m.volume.values(), l.volume.values());
}

TEST(DicomRealData, Jpeg2000EmptySeriesUid) {
    const auto p = test::sharedData("abdomen-ct-totalseg/dicom-j2k");
    if (!p) GTEST_SKIP() << "shared data dicom-j2k absent";
    const LoadedVolume l = loadVolume(*p);
    const Grid& g = l.volume.grid();
    EXPECT_EQ(g.dims(), (std::array<int, 3>{512, 512, 20}));
    EXPECT_EQ(l.patientPosition, "HFS");
    ASSERT_TRUE(l.series);
    EXPECT_EQ(l.series->uid, "");
    EXPECT_EQ(l.series->slices, 20);
    const auto [lo, hi] = std::minmax_element(l.volume.values().begin(), l.volume.values().end());
    EXPECT_EQ(*lo, -1024); // 12-bit unsigned stored, intercept -1024: stored 0 is -1024
    EXPECT_GT(*hi, 500);
    double air = 0.0;
    for (int i = 0; i < 512; ++i) air += l.volume.at(i, 0, 10);
    EXPECT_LT(air / 512.0, -900.0);
    TempDir dir;
    writeMha(dir / "j.mha", l.volume);
    EXPECT_TRUE(loadVolume(dir / "j.mha").volume.grid().sameGeometry(g));
}

TEST(DicomBroken, RandomByteCorruptionNeverCrashes) {
    // Hostile input: bytes of a valid slice overwritten at random. Loading must either succeed
    // or throw an InputError; an abort or a crash fails the whole test program.
    std::mt19937 rng(1234);
    TempDir dir;
    writeSeries(dir.path(), "3.1", {0, 1}, rng);
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir.path())) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    const std::string original = test::slurp(files[0]);
    int errors = 0, loads = 0;
    for (int trial = 0; trial < 300; ++trial) {
        std::string b = original;
        const int flips = 1 + static_cast<int>(rng() % 4);
        for (int f = 0; f < flips; ++f) b[rng() % b.size()] = static_cast<char>(rng() & 0xff);
        test::spit(files[0], b);
        const auto t0 = std::chrono::steady_clock::now();
        try {
            (void)loadVolume(dir.path());
            ++loads;
        } catch (const InputError& e) {
            ++errors;
            if (std::getenv("VCNAV_TEST_VERBOSE")) std::printf("%s\n", e.what());
        }
        const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        EXPECT_LT(secs, 2.0) << "trial " << trial;
        if (secs > 2.0 && std::getenv("VCNAV_TEST_VERBOSE")) test::spit("/tmp/slow_" + std::to_string(trial) + ".dcm", b);
        if (std::getenv("VCNAV_TEST_VERBOSE")) std::printf("trial %d %.3f s\n", trial, secs);
    }
    EXPECT_EQ(errors + loads, 300);
}

TEST(Dicom, SingleSliceFilePathLoadsItsSeries) {
    TempDir dir;
    std::mt19937 rng(21);
    writeSeries(dir.path(), "4.1", {0, 1, 2, 3}, rng);
    DicomSliceSpec s = slice("4.2", 0.0, 0, 1);
    writeDicomSlice(dir / "mine.dcm", s);
    s.imagePosition = std::array<double, 3>{-10.0, 20.0, 2.0};
    writeDicomSlice(dir / "other", s);
    const LoadedVolume l = loadVolume(dir / "mine.dcm");
    ASSERT_TRUE(l.series);
    EXPECT_EQ(l.series->uid, "4.2"); // the file's series, although 4.1 has more slices
    EXPECT_EQ(l.volume.dims()[2], 2);
}
