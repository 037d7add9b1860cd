#include "cli/json_out.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace vcnav::cli {

Json& Json::set(const std::string& key, Json value) {
    if (type_ != Type::Object) throw std::logic_error("Json::set on a non-object");
    for (auto& [k, v] : object_)
        if (k == key) {
            v = std::move(value);
            return *this;
        }
    object_.emplace_back(key, std::move(value));
    return *this;
}

Json& Json::push(Json value) {
    if (type_ != Type::Array) throw std::logic_error("Json::push on a non-array");
    array_.push_back(std::move(value));
    return *this;
}

namespace {
// Length of the well-formed UTF-8 sequence at s[i] (RFC 3629: no overlong forms, no
// surrogates, at most U+10FFFF), 0 if there is none.
std::size_t utf8Length(std::string_view s, std::size_t i) {
    const auto b = [&](std::size_t k) { return i + k < s.size() ? static_cast<unsigned char>(s[i + k]) : 0u; };
    const unsigned c = b(0);
    const auto cont = [&](std::size_t k, unsigned lo = 0x80, unsigned hi = 0xBF) { return b(k) >= lo && b(k) <= hi; };
    if (c < 0x80) return 1;
    if (c >= 0xC2 && c <= 0xDF) return cont(1) ? 2 : 0;
    if (c == 0xE0) return cont(1, 0xA0) && cont(2) ? 3 : 0;
    if ((c >= 0xE1 && c <= 0xEC) || c == 0xEE || c == 0xEF) return cont(1) && cont(2) ? 3 : 0;
    if (c == 0xED) return cont(1, 0x80, 0x9F) && cont(2) ? 3 : 0;
    if (c == 0xF0) return cont(1, 0x90) && cont(2) && cont(3) ? 4 : 0;
    if (c >= 0xF1 && c <= 0xF3) return cont(1) && cont(2) && cont(3) ? 4 : 0;
    if (c == 0xF4) return cont(1, 0x80, 0x8F) && cont(2) && cont(3) ? 4 : 0;
    return 0;
}
} // namespace

std::string jsonQuoted(std::string_view s) {
    std::string out = "\"";
    for (std::size_t i = 0; i < s.size();) {
        const char ch = s[i];
        const auto c = static_cast<unsigned char>(ch);
        if (c >= 0x80) {
            const std::size_t n = utf8Length(s, i);
            if (n == 0) {
                out += "\xEF\xBF\xBD"; // U+FFFD for the byte
                ++i;
            } else {
                out.append(s.substr(i, n));
                i += n;
            }
            continue;
        }
        switch (ch) {
        case '"': out += "\\\""; break;
        case '\\': out += "\\\\"; break;
        case '\n': out += "\\n"; break;
        case '\t': out += "\\t"; break;
        case '\r': out += "\\r"; break;
        default:
            if (c < 0x20) {
                char buf[8];
                std::snprintf(buf, sizeof buf, "\\u%04x", c);
                out += buf;
            } else {
                out += ch;
            }
        }
        ++i;
    }
    return out + '"';
}

namespace {
void newline(std::string& out, int indent, int depth) {
    if (indent <= 0) return;
    out += '\n';
    out.append(static_cast<std::size_t>(indent * depth), ' ');
}
} // namespace

void Json::write(std::string& out, int indent, int depth) const {
    switch (type_) {
    case Type::Null: out += "null"; break;
    case Type::Bool: out += bool_ ? "true" : "false"; break;
    case Type::Number: {
        char buf[32];
        if (!std::isfinite(number_)) std::snprintf(buf, sizeof buf, "null");
        else if (std::floor(number_) == number_ && std::fabs(number_) < 9e15) std::snprintf(buf, sizeof buf, "%.0f", number_);
        else std::snprintf(buf, sizeof buf, "%.9g", number_);
        out += buf;
        break;
    }
    case Type::String: out += jsonQuoted(string_); break;
    case Type::Array: {
        // Arrays of scalars stay on one line: per-frame series are long.
        bool flat = true;
        for (const auto& x : array_)
            if (x.type_ == Type::Array || x.type_ == Type::Object) flat = false;
        out += '[';
        for (std::size_t i = 0; i < array_.size(); ++i) {
            if (i) out += flat ? ", " : ",";
            if (!flat) newline(out, indent, depth + 1);
            array_[i].write(out, indent, depth + 1);
        }
        if (!flat && !array_.empty()) newline(out, indent, depth);
        out += ']';
        break;
    }
    case Type::Object:
        out += '{';
        for (std::size_t i = 0; i < object_.size(); ++i) {
            if (i) out += ',';
            newline(out, indent, depth + 1);
            out += jsonQuoted(object_[i].first);
            out += indent > 0 ? ": " : ":";
            object_[i].second.write(out, indent, depth + 1);
        }
        if (!object_.empty()) newline(out, indent, depth);
        out += '}';
        break;
    }
}

std::string Json::dump(int indent) const {
    std::string out;
    write(out, indent, 0);
    out += '\n';
    return out;
}

} // namespace vcnav::cli
