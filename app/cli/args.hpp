#pragma once
// A small command-line parser for vcnav-cli subcommands: positional arguments, --name VALUE
// (or --name=VALUE) options that may repeat, and --flags. Unknown options and missing values
// are UsageError (exit code 2).
#include "vcnav/engine/errors.hpp"

#include <array>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace vcnav::cli {

class UsageError : public InputError {
public:
    using InputError::InputError;
};

struct OptionSpec {
    std::set<std::string> valued; // options taking a value, e.g. "-o", "--size"
    std::set<std::string> flags;  // options without a value, e.g. "--json"
};

class Args {
public:
    Args(const std::vector<std::string>& argv, const OptionSpec& spec);

    [[nodiscard]] bool help() const { return help_; }
    [[nodiscard]] const std::vector<std::string>& positional() const { return positional_; }
    [[nodiscard]] bool flag(const std::string& name) const { return flags_.count(name) > 0; }
    [[nodiscard]] bool has(const std::string& name) const { return values_.count(name) > 0; }
    [[nodiscard]] std::optional<std::string> value(const std::string& name) const;
    [[nodiscard]] std::vector<std::string> values(const std::string& name) const;
    [[nodiscard]] std::string required(const std::string& name) const;

    // Typed accessors: throw UsageError naming the option on malformed values.
    [[nodiscard]] double number(const std::string& name, double fallback) const;
    [[nodiscard]] int integer(const std::string& name, int fallback) const;
    [[nodiscard]] std::array<double, 3> vec3(const std::string& name) const;    // "x,y,z"
    [[nodiscard]] std::array<int, 2> size(const std::string& name, std::array<int, 2> fallback) const; // "WxH"

    // Exactly n positional arguments, else UsageError with `what` in the message.
    void expectPositional(std::size_t n, const std::string& what) const;

private:
    bool help_ = false;
    std::vector<std::string> positional_;
    std::set<std::string> flags_;
    std::multimap<std::string, std::string> values_;
};

// Parsers shared by subcommands (also for option values inside lists).
[[nodiscard]] double parseNumber(const std::string& text, const std::string& what);
[[nodiscard]] int parseInt(const std::string& text, const std::string& what);
[[nodiscard]] std::array<double, 3> parseVec3(const std::string& text, const std::string& what);

// path when its file name ends in extension (".png"; any case), else UsageError naming the
// option: DESIGN.md sec. 6 fixes each output's format (images .png, depth maps and volumes
// .mha, paths .json) and a file named otherwise would hold data of another format.
const std::string& requireExtension(const std::string& option, const std::string& path, const std::string& extension);

} // namespace vcnav::cli
