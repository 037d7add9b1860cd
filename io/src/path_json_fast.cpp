// The fast route of parsePath (json_files.cpp): a path file as vcnav writes it, or any other
// plain one, read in one pass straight into a Path, with no JSON tree built. An hour's
// recording (108000 frames, 12 MB): 28.9 ms, against 345 ms through nlohmann's tree in the
// same run (tests/benchmarks/bench_recovery_copy: BM_ParseWhole, BM_ParseCheckedRoute;
// nlohmann's lexer alone, with a SAX handler that keeps nothing, took about half of that).
//
// The contract that keeps the two routes one parser: this route accepts a strict subset of
// JSON, and for every text it accepts it gives the very Path the checked route gives (the
// same doubles, bit for bit). On anything outside that subset, and on anything the checked
// route would refuse, it returns false and the checked route reads the text again, so every
// error message, and every rarer form (escapes in strings, non-ASCII text, repeated keys, a
// byte-order mark, numbers out of range), comes from one place. What it accepts:
// - JSON's grammar (RFC 8259) with the whitespace JSON allows; any value under unknown keys
//   (checked as strictly, numbers in range included, nested at most kMaxDepth deep, as
//   checkDepth counts);
// - strings of printable ASCII with no backslash;
// - each known key at most once in its object; every field the checked route requires, of
//   the type it requires, within the ranges it requires.
// Numbers: the checked route keeps an integer literal as a 64-bit integer and converts it to
// double when asked (exact, then rounded to nearest: the correctly rounded value of the
// literal), falls back to strtod for integers out of 64-bit range, and reads every other
// literal with strtod (correctly rounded in glibc). std::from_chars is correctly rounded too,
// so both give the same double, with one exception: "-0" is the integer 0, i.e. +0.0, where
// from_chars gives -0.0; it is mapped to +0.0 below. from_chars refuses values out of range
// (1e999 and 400-digit integers, which the checked route refuses as "number overflow"
// wherever they stand, and underflows): those defer, under unknown keys too. tests/io/test_json_files.cpp compares the two routes on the
// files vcnav writes and on thousands of mutations of them.
#include "vcnav/io/json_files.hpp"

#include <charconv>
#include <cstdint>
#include <string_view>
#include <utility>

namespace vcnav::io::detail {
namespace {

constexpr int kMaxDepth = 64;                 // as checkDepth (json_files.cpp)
constexpr std::size_t kMaxFrames = 10'000'000; // as parsePathChecked

class Reader {
public:
    explicit Reader(std::string_view text) : p_(text.data()), end_(text.data() + text.size()) {}

    bool document(Path& out) {
        Path path;
        bool haveFormat = false, haveVersion = false, haveSpace = false, haveFov = false, haveFrames = false;
        if (!open('{')) return false;
        if (peek('}')) return false; // no 'format': the checked route says so
        do {
            std::string_view key;
            if (!string(key) || !colon()) return false;
            if (key == "format") {
                std::string_view v;
                if (haveFormat || !string(v) || v != "vcnav-path") return false;
                haveFormat = true;
            } else if (key == "version") {
                std::string_view token;
                bool integer = false;
                if (haveVersion || !numberToken(token, integer) || token != "1") return false;
                haveVersion = true;
            } else if (key == "space") {
                std::string_view v;
                if (haveSpace || !string(v) || v != "world-mm") return false;
                haveSpace = true;
            } else if (key == "fov_deg") {
                if (haveFov || !number(path.fovDeg) || !(path.fovDeg > 0.0 && path.fovDeg < 180.0)) return false;
                haveFov = true;
            } else if (key == "frames") {
                if (haveFrames || !frames(path)) return false;
                haveFrames = true;
            } else if (!value()) {
                return false;
            }
        } while (next('}'));
        if (failed_ || !haveFormat || !haveVersion || !haveFrames) return false;
        skipSpace();
        if (p_ != end_) return false;
        out = std::move(path);
        return true;
    }

private:
    const char* p_;
    const char* end_;
    int depth_ = 0;
    bool failed_ = false; // set where a loop ends on an error rather than its closing bracket

    void skipSpace() {
        while (p_ != end_ && (*p_ == ' ' || *p_ == '\n' || *p_ == '\r' || *p_ == '\t')) ++p_;
    }
    bool peek(char c) {
        skipSpace();
        if (p_ != end_ && *p_ == c) {
            ++p_;
            --depth_;
            return true;
        }
        return false;
    }
    // '{' or '[' opening a level.
    bool open(char c) {
        skipSpace();
        if (p_ == end_ || *p_ != c || ++depth_ > kMaxDepth) return false;
        ++p_;
        return true;
    }
    bool colon() {
        skipSpace();
        if (p_ == end_ || *p_ != ':') return false;
        ++p_;
        return true;
    }
    // After a member or element: true on ',' (another follows), false on the closing bracket
    // (failed_ stays clear) or anything else (failed_ set).
    bool next(char close) {
        skipSpace();
        if (p_ != end_ && *p_ == ',') {
            ++p_;
            return true;
        }
        if (p_ != end_ && *p_ == close) {
            ++p_;
            --depth_;
            return false;
        }
        failed_ = true;
        return false;
    }

    bool string(std::string_view& out) {
        skipSpace();
        if (p_ == end_ || *p_ != '"') return false;
        const char* s = ++p_;
        while (p_ != end_) {
            const auto c = static_cast<unsigned char>(*p_);
            if (c == '"') {
                out = std::string_view(s, static_cast<std::size_t>(p_ - s));
                ++p_;
                return true;
            }
            if (c < 0x20 || c >= 0x7f || c == '\\') return false; // control, non-ASCII or escape: defer
            ++p_;
        }
        return false;
    }

    static bool digit(char c) { return c >= '0' && c <= '9'; }
    // A number literal by JSON's grammar: -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)?
    bool numberToken(std::string_view& token, bool& integer) {
        skipSpace();
        const char* s = p_;
        if (p_ != end_ && *p_ == '-') ++p_;
        if (p_ == end_) return false;
        if (*p_ == '0') ++p_;
        else if (digit(*p_)) while (p_ != end_ && digit(*p_)) ++p_;
        else return false;
        integer = true;
        if (p_ != end_ && *p_ == '.') {
            integer = false;
            ++p_;
            if (p_ == end_ || !digit(*p_)) return false;
            while (p_ != end_ && digit(*p_)) ++p_;
        }
        if (p_ != end_ && (*p_ == 'e' || *p_ == 'E')) {
            integer = false;
            ++p_;
            if (p_ != end_ && (*p_ == '+' || *p_ == '-')) ++p_;
            if (p_ == end_ || !digit(*p_)) return false;
            while (p_ != end_ && digit(*p_)) ++p_;
        }
        token = std::string_view(s, static_cast<std::size_t>(p_ - s));
        return true;
    }
    bool number(double& v) {
        std::string_view token;
        bool integer = false;
        if (!numberToken(token, integer)) return false;
        const auto r = std::from_chars(token.data(), token.data() + token.size(), v);
        if (r.ec != std::errc() || r.ptr != token.data() + token.size()) return false; // out of range: defer
        if (integer && v == 0.0) v = 0.0; // "-0" is the integer 0 there (+0.0)
        return true;
    }
    bool vec3(glm::dvec3& v) {
        if (!open('[')) return false;
        for (int i = 0; i < 3; ++i) {
            if (!number(v[i])) return false;
            skipSpace();
            if (p_ == end_ || *p_ != (i < 2 ? ',' : ']')) return false;
            ++p_;
        }
        --depth_;
        return true;
    }
    bool literal(std::string_view word) {
        if (static_cast<std::size_t>(end_ - p_) < word.size() || std::string_view(p_, word.size()) != word) return false;
        p_ += word.size();
        return true;
    }
    // Any JSON value, checked and skipped.
    bool value() {
        skipSpace();
        if (p_ == end_) return false;
        switch (*p_) {
        case '{':
            if (!open('{')) return false;
            if (peek('}')) return true;
            do {
                std::string_view key;
                if (!string(key) || !colon() || !value()) return false;
            } while (next('}'));
            return !failed_;
        case '[':
            if (!open('[')) return false;
            if (peek(']')) return true;
            do {
                if (!value()) return false;
            } while (next(']'));
            return !failed_;
        case '"': {
            std::string_view s;
            return string(s);
        }
        case 't': return literal("true");
        case 'f': return literal("false");
        case 'n': return literal("null");
        default: {
            // Converted, not only scanned: the checked route refuses a number whose value is not
            // finite (1e999, a 400-digit integer) wherever it stands.
            double v = 0.0;
            return number(v);
        }
        }
    }

    bool frames(Path& path) {
        if (!open('[')) return false;
        if (peek(']')) return false; // empty: an error there
        do {
            if (path.frames.size() == kMaxFrames) return false;
            PathFrame f;
            if (!frame(f)) return false;
            if (!path.frames.empty() && f.t < path.frames.back().t) return false;
            path.frames.push_back(f);
        } while (next(']'));
        return !failed_;
    }
    bool frame(PathFrame& f) {
        if (!open('{')) return false;
        if (peek('}')) return false; // 't' missing
        bool haveT = false, haveEye = false, haveForward = false, haveUp = false;
        do {
            std::string_view key;
            if (!string(key) || !colon()) return false;
            // A known key seen twice defers (there the last one counts).
            auto first = [](bool& seen) { return !std::exchange(seen, true); };
            bool ok = false;
            if (key == "t") ok = first(haveT) && number(f.t);
            else if (key == "eye") ok = first(haveEye) && vec3(f.pose.eye);
            else if (key == "forward") ok = first(haveForward) && vec3(f.pose.forward);
            else if (key == "up") ok = first(haveUp) && vec3(f.pose.up);
            else ok = value();
            if (!ok) return false;
        } while (next('}'));
        // Exactly zero only, as the checked route.
        return !failed_ && haveT && haveEye && haveForward && haveUp && f.pose.forward != glm::dvec3(0.0) &&
               f.pose.up != glm::dvec3(0.0);
    }
};

} // namespace

bool parsePathFast(std::string_view text, Path& out) { return Reader(text).document(out); }

} // namespace vcnav::io::detail
