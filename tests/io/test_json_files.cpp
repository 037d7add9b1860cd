// Path and transfer-function JSON: round trips and validation messages that name the field.
#include "io_test_util.hpp"
#include "support/support.hpp"
#include "vcnav/io/errors.hpp"
#include "vcnav/io/json_files.hpp"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <future>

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
    has(tfError(R"("opacity":[],)" + col), "'opacity' has no points");
    has(tfError(R"("opacity":"x",)" + col), "'opacity' must be an array");
    has(tfError(R"("opacity":[[0,0.5]],"color":[[0,[1,2,1]]])"), "'color' point 0");
    has(tfError(R"("opacity":[[0,0.5]],"color":[[0,[1,1]]])"), "'color' point 0");
    has(tfError(R"("opacity":[[0,0.5]])"), "'color' is missing");
    has(tfError(R"("opacity_unit_mm":0,"opacity":[[0,0.5]],)" + col), "opacity_unit_mm");
    has(errorOf(R"({"format":"vcnav-tf","version":1,"opacity":)" + std::string(1000, '['), true), "nesting");
}
