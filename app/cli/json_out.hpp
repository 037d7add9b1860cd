#pragma once
// A small JSON value for the CLI's reports (bench, sweep): objects keep their keys in insertion
// order so the files read in the order the table prints. Non-finite numbers are written as
// null (JSON has no infinity; bench documents null PSNR as "identical images").
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vcnav::cli {

// s as a JSON string literal: quotes, backslashes and control characters escaped, and every
// byte that is not part of well-formed UTF-8 (a file name in Latin-1, say) replaced by U+FFFD,
// so that the report stays valid JSON (the path-file reader, nlohmann, refuses such bytes).
[[nodiscard]] std::string jsonQuoted(std::string_view s);

class Json {
public:
    Json() = default; // null
    Json(std::nullptr_t) {}
    Json(bool b) : type_(Type::Bool), bool_(b) {}
    Json(int v) : type_(Type::Number), number_(static_cast<double>(v)) {}
    Json(std::int64_t v) : type_(Type::Number), number_(static_cast<double>(v)) {}
    Json(std::uint64_t v) : type_(Type::Number), number_(static_cast<double>(v)) {}
    Json(double v) : type_(Type::Number), number_(v) {}
    Json(const char* s) : type_(Type::String), string_(s) {}
    Json(std::string s) : type_(Type::String), string_(std::move(s)) {}
    template <class T> Json(const std::optional<T>& v) {
        if (v) *this = Json(*v);
    }
    template <class T> Json(const std::vector<T>& list) : type_(Type::Array) {
        for (const auto& x : list) array_.push_back(Json(x));
    }

    static Json object() {
        Json j;
        j.type_ = Type::Object;
        return j;
    }
    static Json array() {
        Json j;
        j.type_ = Type::Array;
        return j;
    }
    // Object: sets (or replaces) key. Returns *this for chaining.
    Json& set(const std::string& key, Json value);
    // Array: appends.
    Json& push(Json value);
    [[nodiscard]] std::string dump(int indent = 2) const;

private:
    enum class Type { Null, Bool, Number, String, Array, Object };
    void write(std::string& out, int indent, int depth) const;
    Type type_ = Type::Null;
    bool bool_ = false;
    double number_ = 0.0;
    std::string string_;
    std::vector<Json> array_;
    std::vector<std::pair<std::string, Json>> object_;
};

} // namespace vcnav::cli
