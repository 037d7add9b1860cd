#include "cli/args.hpp"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace vcnav::cli {

namespace {
// An option name rather than a value: "-o", "--size"; not "-12.5,3,4" or "-.5".
bool looksLikeOption(const std::string& a) {
    return a.size() > 1 && a[0] == '-' && !std::isdigit(static_cast<unsigned char>(a[1])) && a[1] != '.';
}
} // namespace

Args::Args(const std::vector<std::string>& argv, const OptionSpec& spec) {
    for (std::size_t i = 0; i < argv.size(); ++i) {
        std::string a = argv[i];
        if (a == "--help" || a == "-h") {
            help_ = true;
            continue;
        }
        if (looksLikeOption(a)) {
            std::string name = a, val;
            bool inlineVal = false;
            if (const auto eq = a.find('='); eq != std::string::npos && a.rfind("--", 0) == 0) {
                name = a.substr(0, eq);
                val = a.substr(eq + 1);
                inlineVal = true;
            }
            if (spec.flags.count(name)) {
                if (inlineVal) throw UsageError("option " + name + " takes no value");
                flags_.insert(name);
            } else if (spec.valued.count(name)) {
                if (!inlineVal) {
                    if (i + 1 >= argv.size()) throw UsageError("option " + name + " needs a value");
                    // `--size -o out.png`: the value was left out, not "-o" meant as one.
                    if (looksLikeOption(argv[i + 1]) && (spec.valued.count(argv[i + 1]) || spec.flags.count(argv[i + 1]) ||
                                                         argv[i + 1] == "--help" || argv[i + 1] == "-h"))
                        throw UsageError("option " + name + " needs a value before " + argv[i + 1]);
                    val = argv[++i];
                }
                values_.emplace(name, val);
            } else {
                throw UsageError("unknown option " + name + " (see --help)");
            }
            continue;
        }
        positional_.push_back(a);
    }
}

std::optional<std::string> Args::value(const std::string& name) const {
    auto range = values_.equal_range(name);
    if (range.first == range.second) return std::nullopt;
    auto last = range.second;
    --last;
    return last->second; // the last occurrence wins
}

std::vector<std::string> Args::values(const std::string& name) const {
    std::vector<std::string> out;
    auto range = values_.equal_range(name);
    for (auto it = range.first; it != range.second; ++it) out.push_back(it->second);
    return out;
}

std::string Args::required(const std::string& name) const {
    auto v = value(name);
    if (!v) throw UsageError("option " + name + " is required (see --help)");
    return *v;
}

double parseNumber(const std::string& text, const std::string& what) {
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    // ERANGE with a finite result is an underflow (1e-320, a subnormal, or 0): a number all the same.
    if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v))
        throw UsageError(what + ": '" + text + "' is not a finite number");
    return v;
}

int parseInt(const std::string& text, const std::string& what) {
    errno = 0;
    char* end = nullptr;
    const long v = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || end != text.c_str() + text.size())
        throw UsageError(what + ": '" + text + "' is not an integer");
    if (errno == ERANGE || v < -2147483647L || v > 2147483647L)
        throw UsageError(what + ": '" + text + "' is out of range (-2147483647 to 2147483647)");
    return static_cast<int>(v);
}

std::array<double, 3> parseVec3(const std::string& text, const std::string& what) {
    std::array<double, 3> out{};
    std::stringstream ss(text);
    std::string part;
    int n = 0;
    while (std::getline(ss, part, ',')) {
        if (n >= 3) throw UsageError(what + ": expected x,y,z, got '" + text + "'");
        out[static_cast<std::size_t>(n++)] = parseNumber(part, what);
    }
    if (n != 3) throw UsageError(what + ": expected x,y,z, got '" + text + "'");
    return out;
}

double Args::number(const std::string& name, double fallback) const {
    auto v = value(name);
    return v ? parseNumber(*v, name) : fallback;
}

int Args::integer(const std::string& name, int fallback) const {
    auto v = value(name);
    return v ? parseInt(*v, name) : fallback;
}

std::array<double, 3> Args::vec3(const std::string& name) const { return parseVec3(required(name), name); }

std::array<int, 2> Args::size(const std::string& name, std::array<int, 2> fallback) const {
    auto v = value(name);
    if (!v) return fallback;
    const auto x = v->find('x');
    if (x == std::string::npos || v->find('x', x + 1) != std::string::npos)
        throw UsageError(name + ": expected WxH, got '" + *v + "'");
    const int w = parseInt(v->substr(0, x), name), h = parseInt(v->substr(x + 1), name);
    if (w < 1 || h < 1 || w > 16384 || h > 16384)
        throw UsageError(name + ": image size must be between 1x1 and 16384x16384, got '" + *v + "'");
    return {w, h};
}

void Args::expectPositional(std::size_t n, const std::string& what) const {
    if (positional_.size() != n) {
        std::ostringstream s;
        s << "expected " << what << " (see --help)";
        if (positional_.size() > n) s << "; unexpected argument '" << positional_[n] << "'";
        throw UsageError(s.str());
    }
}

const std::string& requireExtension(const std::string& option, const std::string& path, const std::string& extension) {
    std::string tail = path.size() > extension.size() ? path.substr(path.size() - extension.size()) : std::string();
    for (char& c : tail) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (tail != extension || path[path.size() - extension.size() - 1] == '/')
        throw UsageError(option + " " + path + ": expected a file name ending in " + extension);
    return path;
}

} // namespace vcnav::cli
