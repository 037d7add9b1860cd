// Path and transfer-function JSON: round trips and validation messages that name the field.
#include "io_test_util.hpp"
#include "support/support.hpp"
#include "vcnav/io/errors.hpp"
#include "vcnav/io/json_files.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <chrono>
#include <future>
#include <random>

using namespace vcnav;
using namespace vcnav::io;
using vcnav::test::TempDir;

namespace {
const char* kPath = R"({ "format": "vcnav-path", "version": 1, "space": "world-mm", "fov_deg": 75.5,
  "extra": {"ignored": [1, 2]},
  "frames": [ { "t": 0.0, "eye": [1, 2, 3], "forward": [0, 0, 2], "up": [0, -1, 0], "note": "x" },
              { "t": 0.04, "eye": [1.5, 2, 3.25], "forward": [0.1, 0, 1], "up": [0, -1, 0] } ] })";

std::string errorOf(const std::string& json, bool tf = false) {
    try {
        if (tf) (void)parseTransferFunction(json);
        else (void)parsePath(json);
    } catch (const JsonError& e) {
        return e.what();
    }
    return "<no error>";
}
std::string frame1(const std::string& f) {
    return std::string(R"({"format":"vcnav-path","version":1,"frames":[{"t":0,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]},)") +
           f + "]}";
}
} // namespace

TEST(PathJson, ParseAndRoundTrip) {
    const Path p = parsePath(kPath);
    EXPECT_DOUBLE_EQ(p.fovDeg, 75.5);
    ASSERT_EQ(p.frames.size(), 2u);
    EXPECT_DOUBLE_EQ(p.frames[1].t, 0.04);
    EXPECT_DOUBLE_EQ(p.frames[1].pose.eye.z, 3.25);
    EXPECT_DOUBLE_EQ(p.frames[0].pose.forward.z, 2.0); // not normalised on input
    const Path q = parsePath(serializePath(p));
    ASSERT_EQ(q.frames.size(), 2u);
    for (std::size_t i = 0; i < 2; ++i) {
        EXPECT_EQ(q.frames[i].t, p.frames[i].t);
        EXPECT_EQ(q.frames[i].pose.eye, p.frames[i].pose.eye);
        EXPECT_EQ(q.frames[i].pose.forward, p.frames[i].pose.forward);
        EXPECT_EQ(q.frames[i].pose.up, p.frames[i].pose.up);
    }
    TempDir dir;
    Path r = p;
    r.frames[0].pose.eye = {0.1, 1.0 / 3.0, -1e-300};
    writePath(dir / "p.json", r);
    const Path s = readPath(dir / "p.json");
    EXPECT_EQ(s.frames[0].pose.eye, r.frames[0].pose.eye); // exact doubles
}

TEST(PathJson, ErrorsNameFrameAndField) {
    auto has = [](const std::string& msg, const std::string& a, const std::string& b = "") {
        EXPECT_NE(msg.find(a), std::string::npos) << msg;
        if (!b.empty()) {
            EXPECT_NE(msg.find(b), std::string::npos) << msg;
        }
    };
    has(errorOf(frame1(R"({"t":1,"eye":[0,0],"forward":[0,0,1],"up":[0,1,0]})")), "frame 1", "'eye'");
    has(errorOf(frame1(R"({"t":1,"eye":[0,0,"a"],"forward":[0,0,1],"up":[0,1,0]})")), "frame 1", "'eye'");
    has(errorOf(frame1(R"({"t":"1","eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]})")), "frame 1", "'t'");
    has(errorOf(frame1(R"({"t":1,"eye":[0,0,0],"up":[0,1,0]})")), "frame 1", "'forward' is missing");
    has(errorOf(frame1(R"({"t":1,"eye":[0,0,0],"forward":[0,0,0],"up":[0,1,0]})")), "frame 1", "'forward'");
    has(errorOf(frame1(R"({"t":1,"eye":[0,0,0],"forward":[0,0,1],"up":null})")), "frame 1", "'up'");
    has(errorOf(frame1(R"({"t":-1,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]})")), "frame 1", "earlier");
    has(errorOf(frame1(R"({"t":1,"eye":[1e999,0,0],"forward":[0,0,1],"up":[0,1,0]})")), "");
    has(errorOf(frame1("[1,2,3]")), "frame 1", "object");
    has(errorOf(frame1(R"({"t":NaN,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]})")), "invalid JSON");
    has(errorOf(R"({"format":"vcnav-tf","version":1,"frames":[]})"), "'format'");
    has(errorOf(R"({"format":"vcnav-path","version":2,"frames":[]})"), "version");
    has(errorOf(R"({"format":"vcnav-path","version":1,"frames":[]})"), "'frames' is empty");
    has(errorOf(R"({"format":"vcnav-path","version":1,"frames":{}})"), "'frames' must be an array");
    has(errorOf(R"({"format":"vcnav-path","version":1,"fov_deg":200,"frames":[]})"), "'fov_deg'");
    has(errorOf(R"({"format":"vcnav-path","version":1,"fov_deg":"wide","frames":[]})"), "'fov_deg'");
    has(errorOf(R"([1,2])"), "top level");
    has(errorOf(""), "invalid JSON");
    has(errorOf(frame1(R"({"t":1,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]})") + std::string("\0junk", 5)), "NUL byte");
    has(errorOf(frame1(R"({"t":1,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0],"x":1e999})")), "invalid JSON");
    has(errorOf(R"({"format":"vcnav-path","version":1,"frames":[)"), "invalid JSON");
    has(errorOf(std::string(100000, '[') + std::string(100000, ']')), "nesting");
    has(errorOf(R"({"format":"vcnav-path","version":1,"frames":[{"t":0,"eye":)" + std::string(70, '[')), "nesting");
}

TEST(PathJson, ReadErrorsNameTheFile) {
    TempDir dir;
    EXPECT_THROW((void)readPath(dir / "missing.json"), FileError);
    test::spit(dir / "bad.json", "{");
    try {
        (void)readPath(dir / "bad.json");
        ADD_FAILURE();
    } catch (const JsonError& e) {
        EXPECT_NE(std::string(e.what()).find("bad.json"), std::string::npos);
    }
    EXPECT_THROW((void)readPath(dir.path()), FileError);
}

TEST(JsonFiles, FifoIsRefusedWithoutBlocking) {
    TempDir dir;
    const auto fifo = dir / "fifo.json";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    for (const bool tf : {false, true}) {
        auto read = std::async(std::launch::async, [&]() -> std::string {
            try {
                if (tf) (void)readTransferFunction(fifo);
                else (void)readPath(fifo);
            } catch (const FileError& e) {
                return e.what();
            } catch (const InputError& e) {
                return std::string("other error: ") + e.what();
            }
            return "<no error>";
        });
        if (read.wait_for(std::chrono::seconds(5)) == std::future_status::timeout) {
            // The reader blocks in open() or read(): a writer that opens and closes releases it.
            const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
            if (fd >= 0) ::close(fd);
            ADD_FAILURE() << "reading a FIFO blocked";
        }
        EXPECT_EQ(read.get(), "cannot read " + fifo.string() + ": not a regular file");
    }
}

TEST(PathJson, LargePathIsFine) {
    Path p;
    for (int i = 0; i < 20000; ++i) p.frames.push_back({i * 0.04, {{i * 0.5, 1, 2}, {0, 0, 1}, {0, -1, 0}}});
    const Path q = parsePath(serializePath(p));
    ASSERT_EQ(q.frames.size(), p.frames.size());
    EXPECT_EQ(q.frames.back().pose.eye, p.frames.back().pose.eye);
}

// parsePath's fast route (io/src/path_json_fast.cpp) against its checked route (nlohmann's tree):
// wherever the fast route accepts a text, both give the same Path bit for bit; where it
// defers, parsePath's answer (Path or error) is the checked route's.
namespace {
std::uint64_t bitsOf(double v) { return std::bit_cast<std::uint64_t>(v); }
// "" when equal bit for bit, else what differs.
std::string differs(const Path& a, const Path& b) {
    if (bitsOf(a.fovDeg) != bitsOf(b.fovDeg)) return "fov_deg";
    if (a.frames.size() != b.frames.size()) return "frame count";
    for (std::size_t i = 0; i < a.frames.size(); ++i) {
        const PathFrame &x = a.frames[i], &y = b.frames[i];
        if (bitsOf(x.t) != bitsOf(y.t)) return "frame " + std::to_string(i) + " t";
        for (int c = 0; c < 3; ++c)
            if (bitsOf(x.pose.eye[c]) != bitsOf(y.pose.eye[c]) || bitsOf(x.pose.forward[c]) != bitsOf(y.pose.forward[c]) ||
                bitsOf(x.pose.up[c]) != bitsOf(y.pose.up[c]))
                return "frame " + std::to_string(i) + " vectors";
    }
    return "";
}
// The checked route's answer: a Path, or the error's text.
std::string checkedOf(const std::string& text, Path& out) {
    try {
        out = io::detail::parsePathChecked(text);
    } catch (const JsonError& e) {
        return e.what();
    }
    return "";
}
// Returns whether the fast route accepted the text; fails the test where the routes disagree.
bool routesAgree(const std::string& text) {
    Path fast, checked;
    const bool accepted = io::detail::parsePathFast(text, fast);
    const std::string error = checkedOf(text, checked);
    if (accepted) {
        EXPECT_EQ(error, "") << "the fast route accepted what the checked route refuses:\n" << text;
        EXPECT_EQ(differs(fast, checked), "") << text;
    }
    // parsePath itself: the checked route's Path or error.
    try {
        const Path p = parsePath(text);
        EXPECT_EQ(error, "") << text;
        if (error.empty()) {
            EXPECT_EQ(differs(p, checked), "") << text;
        }
    } catch (const JsonError& e) {
        EXPECT_EQ(std::string(e.what()), error) << text;
    }
    return accepted;
}
} // namespace

// The forms the fast route is for, and numbers at the edges of what it reads: it accepts them,
// with the checked route's doubles.
TEST(PathJson, FastRouteAcceptsPlainFilesWithTheSameDoubles) {
    Path p;
    p.fovDeg = 1.0 / 3.0;
    const double odd[] = {0.0, -0.0, 1e-300, -4.9406564584124654e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
                          0.1, 1.0 / 3.0, 123456789012345678.0, -9007199254740993.0, 1e22, 5e-324};
    for (std::size_t i = 0; i < std::size(odd); ++i)
        p.frames.push_back({static_cast<double>(i), {{odd[i], -odd[i], odd[(i + 1) % std::size(odd)]}, {odd[i], 0, 1}, {0, -1, odd[i]}}});
    EXPECT_TRUE(routesAgree(serializePath(p)));
    EXPECT_TRUE(routesAgree(kPath)); // unknown keys with nested values, key order, spacing
    // Integer literals (the checked route keeps them as 64-bit integers) and other spellings.
    for (const char* number : {"0", "-0", "7", "-12", "9007199254740993", "-9223372036854775808", "9223372036854775808",
                               "18446744073709551615", "18446744073709551616", "-9223372036854775809",
                               "123456789012345678901234567890", "1E3", "1e+3", "-0.0", "0.5e-3", "2.5E-310",
                               "100000000000000000000000.0"}) {
        const std::string text = std::string(R"({"frames":[{"up":[0,1,0],"forward":[0,0,1],"eye":[)") + number +
                                 ",\t" + number + "\r\n," + number + R"(],"t":)" + number +
                                 R"(}],"version":1,"format":"vcnav-path","space":"world-mm"} )";
        EXPECT_TRUE(routesAgree(text)) << number;
    }
    // Deferred, with the checked route's answer: escapes, repeated keys, out-of-range numbers,
    // errors of every kind.
    for (const std::string& text : {
             std::string(R"({"format":"vcnav-\u0070ath","version":1,"frames":[{"t":0,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]}]})"),
             frame1(R"({"t":1,"t":2,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]})"),
             frame1(R"({"t":1e999,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]})"),
             frame1(R"({"t":1e-999,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]})"),
             frame1(R"({"t":1,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0],"note":[-1e400]})"),
             frame1(R"({"t":1,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]})").insert(1, R"("x":)" + std::string(401, '7') + ","),
             frame1(R"({"t":1,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]})") + std::string("\0{{ junk", 8),
             frame1(R"({"t":-1,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]})"),
             frame1(R"({"t":1,"eye":[0,0,0],"forward":[0,0,0],"up":[0,1,0]})"),
             frame1(R"({"t":1,"eye":[0,0,0],"forward":[0,0,1]})"), frame1("{}"),
             frame1(R"({"t":1,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0],})"),
             frame1(R"({"t":01,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]})"),
             std::string("\xEF\xBB\xBF") + frame1(R"({"t":1,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]})"),
             std::string(R"({"format":"vcnav-path","version":1.0,"frames":[{"t":0,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]}]})"),
             std::string(R"({"format":"vcnav-path","version":1,"fov_deg":180,"frames":[{"t":0,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]}]})"),
             std::string(R"({"format":"vcnav-path","version":1,"frames":[]})"),
             std::string(R"({"format":"vcnav-path","version":1,"frames":[{"t":0,"eye":[0,0,0],"forward":[0,0,1],"up":[0,1,0]}]} x)"),
         })
        EXPECT_FALSE(routesAgree(text)) << text;
}

// Thousands of small edits of valid files (a byte replaced, inserted, deleted or doubled, from
// JSON's own characters): the two routes never disagree, and the fast route still accepts a
// good share of the edits that leave a valid file.
TEST(PathJson, FastAndCheckedRoutesAgreeOnEditedFiles) {
    Path p;
    p.fovDeg = 70.0;
    for (int i = 0; i < 3; ++i) p.frames.push_back({i * 0.04, {{i * 0.5, -1.0 / 3.0, 1e-5}, {0, 0, 1}, {0, -1, 0}}});
    const std::vector<std::string> seeds = {serializePath(p), kPath};
    const std::string alphabet = "{}[],:\"0123456789-+.eE tfnrula\\\n";
    std::mt19937 rng(20261221);
    int accepted = 0, valid = 0;
    for (int n = 0; n < 6000; ++n) {
        std::string text = seeds[static_cast<std::size_t>(n) % seeds.size()];
        const int edits = 1 + static_cast<int>(rng() % 3);
        for (int e = 0; e < edits; ++e) {
            const std::size_t at = rng() % text.size();
            const char c = alphabet[rng() % alphabet.size()];
            switch (rng() % 4) {
            case 0: text[at] = c; break;
            case 1: text.insert(text.begin() + static_cast<std::ptrdiff_t>(at), c); break;
            case 2: text.erase(at, 1); break;
            default: text.insert(at, text.substr(at, 1 + rng() % 8)); break;
            }
        }
        Path ignored;
        valid += checkedOf(text, ignored).empty();
        accepted += routesAgree(text);
        if (::testing::Test::HasFailure()) break;
    }
    EXPECT_GT(valid, 100);
    EXPECT_GT(accepted, valid / 2) << valid << " valid edits";
}

// A recording's text built up a few frames at a time, with its last frame replaced between
// updates (a second change within one tick does that), equals serializePath's at every step;
// a shorter path (a new recording) starts again, and reset() does too.
TEST(PathText, GrowsAsSerializePathWrites) {
    Path p;
    p.fovDeg = 80.0;
    PathText text;
    EXPECT_EQ(text.text(p, 80.0), serializePath(p));
    for (int i = 0; i < 200; ++i) {
        p.frames.push_back({i / 30.0, {{i * 0.25, 1.0 / 3.0, -2}, {0, 0.6, 0.8}, {0, 0.8, -0.6}}});
        if (i % 7 == 3) p.frames.back().pose.eye.x += 0.125; // the last frame changed in its tick
        if (i % 5 == 0) text.update(p);
        if (i % 11 == 0) p.frames.back().pose.eye.y = 1e-7 * i; // changed after the update
        ASSERT_EQ(text.text(p, 80.0), serializePath(p)) << "after frame " << i;
    }
    EXPECT_EQ(parsePath(text.text(p, 80.0)).frames.size(), 200u);
    Path q = p;
    q.fovDeg = 60.0;
    EXPECT_EQ(text.text(p, 60.0), serializePath(q));
    q.frames.resize(20);
    q.frames[5].pose.eye.z = 99.0; // another recording, shorter than the one formatted
    text.update(q);
    EXPECT_EQ(text.text(q, 60.0), serializePath(q));
    text.reset();
    text.update(q);
    EXPECT_EQ(text.text(q, 60.0), serializePath(q));
    EXPECT_THROW((void)text.text(q, 200.0), JsonError);
}

TEST(TransferFunctionJson, ParseAndRoundTrip) {
    const char* text = R"({ "format": "vcnav-tf", "version": 1, "opacity_unit_mm": 1.5, "comment": "ignored",
      "opacity": [[-1024, 0.0], [-750, 0.0], [-450, 1.0], [3071, 1.0]],
      "color":   [[-1024, [0.85, 0.45, 0.40]], [3071, [0.95, 0.80, 0.75]]] })";
    const TransferFunction tf = parseTransferFunction(text);
    EXPECT_DOUBLE_EQ(tf.opacityUnitMm, 1.5);
    ASSERT_EQ(tf.opacity.size(), 4u);
    EXPECT_DOUBLE_EQ(tf.opacity[2].first, -450.0);
    EXPECT_DOUBLE_EQ(tf.color[0].second.y, 0.45);
    const TransferFunction back = parseTransferFunction(serializeTransferFunction(tf));
    EXPECT_EQ(back.opacity, tf.opacity);
    ASSERT_EQ(back.color.size(), tf.color.size());
    for (std::size_t i = 0; i < tf.color.size(); ++i) EXPECT_EQ(back.color[i].second, tf.color[i].second);
    TempDir dir;
    writeTransferFunction(dir / "tf.json", TransferFunction::colonDefault());
    const TransferFunction d = readTransferFunction(dir / "tf.json");
    EXPECT_EQ(d.opacity, TransferFunction::colonDefault().opacity);
}

TEST(TransferFunctionJson, Errors) {
    auto tfError = [](const std::string& body) {
        return errorOf(R"({"format":"vcnav-tf","version":1,)" + body + "}", true);
    };
    auto has = [](const std::string& msg, const std::string& a) { EXPECT_NE(msg.find(a), std::string::npos) << msg; };
    const std::string col = R"("color":[[0,[1,1,1]]])";
    has(tfError(R"("opacity":[[0,0.5],[10,1.5]],)" + col), "point 1");
    has(tfError(R"("opacity":[[0,0.5],[10]],)" + col), "point 1");
    has(tfError(R"("opacity":[[0,0.5],["a",1]],)" + col), "point 1");
    has(tfError(R"("opacity":[[10,0.5],[0,1]],)" + col), "increasing");
    has(tfError(R"("opacity":[[-1e308,0],[1e308,1]],)" + col), "point 0 lies beyond +-1e6 HU");
    has(tfError(R"("opacity":[[0,0.5]],"color":[[0,[1,1,1]],[2e6,[1,1,1]]])"), "'color' point 1 lies beyond");
    has(tfError(R"("opacity":[],)" + col), "'opacity' has no points");
    has(tfError(R"("opacity":"x",)" + col), "'opacity' must be an array");
    has(tfError(R"("opacity":[[0,0.5]],"color":[[0,[1,2,1]]])"), "'color' point 0");
    has(tfError(R"("opacity":[[0,0.5]],"color":[[0,[1,1]]])"), "'color' point 0");
    has(tfError(R"("opacity":[[0,0.5]])"), "'color' is missing");
    has(tfError(R"("opacity_unit_mm":0,"opacity":[[0,0.5]],)" + col), "opacity_unit_mm");
    has(errorOf(R"({"format":"vcnav-tf","version":1,"opacity":)" + std::string(1000, '['), true), "nesting");
}
