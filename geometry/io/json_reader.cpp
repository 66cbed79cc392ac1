#include "geometry/io/json_reader.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <system_error>

namespace crownprep::geo {

namespace {

bool is_digit(char c) {
    return c >= '0' && c <= '9';
}

/// A character for a message: 'x' when printable, else its byte ("byte 0x9C").
std::string describe(char c) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7F) return std::string("'") + c + "'";
    static const char* hex = "0123456789ABCDEF";
    return std::string("byte 0x") + hex[u >> 4] + hex[u & 15];
}

int hex_value(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

void append_utf8(std::string& out, std::uint32_t cp) {
    if (cp < 0x80) {
        out.push_back(char(cp));
    } else if (cp < 0x800) {
        out.push_back(char(0xC0 | (cp >> 6)));
        out.push_back(char(0x80 | (cp & 0x3F)));
    } else if (cp < 0x10000) {
        out.push_back(char(0xE0 | (cp >> 12)));
        out.push_back(char(0x80 | ((cp >> 6) & 0x3F)));
        out.push_back(char(0x80 | (cp & 0x3F)));
    } else {
        out.push_back(char(0xF0 | (cp >> 18)));
        out.push_back(char(0x80 | ((cp >> 12) & 0x3F)));
        out.push_back(char(0x80 | ((cp >> 6) & 0x3F)));
        out.push_back(char(0x80 | (cp & 0x3F)));
    }
}

/// The length of the well-formed UTF-8 sequence starting at s[i] (a byte >= 0x80), or 0: no
/// overlong forms, no surrogates, nothing above U+10FFFF.
std::size_t utf8_sequence(std::string_view s, std::size_t i) {
    const auto byte = [&](std::size_t k) { return std::uint8_t(s[k]); };
    const std::uint8_t b0 = byte(i);
    std::size_t n = 0;
    std::uint8_t lo = 0x80, hi = 0xBF;  // the range of the second byte
    if (b0 >= 0xC2 && b0 <= 0xDF) {
        n = 2;
    } else if (b0 >= 0xE0 && b0 <= 0xEF) {
        n = 3;
        if (b0 == 0xE0) lo = 0xA0;
        if (b0 == 0xED) hi = 0x9F;
    } else if (b0 >= 0xF0 && b0 <= 0xF4) {
        n = 4;
        if (b0 == 0xF0) lo = 0x90;
        if (b0 == 0xF4) hi = 0x8F;
    } else {
        return 0;
    }
    if (i + n > s.size()) return 0;
    if (byte(i + 1) < lo || byte(i + 1) > hi) return 0;
    for (std::size_t k = 2; k < n; ++k)
        if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
    return n;
}

}  // namespace

JsonReader::JsonReader(std::string_view text, int max_depth) : text_(text), max_depth_(max_depth) {
    first_.reserve(16);
}

bool JsonReader::fail(std::string_view what) {
    if (!error_.empty()) return false;
    // Line and column only now: counting them as the reader goes would cost every byte.
    std::size_t line = 1, column = 1;
    const std::size_t at = std::min(pos_, text_.size());
    for (std::size_t i = 0; i < at; ++i) {
        if (text_[i] == '\n') {
            ++line;
            column = 1;
        } else {
            ++column;
        }
    }
    error_ = "line " + std::to_string(line) + ", column " + std::to_string(column) + " (byte " +
             std::to_string(at) + "): ";
    error_.append(what);
    return false;
}

void JsonReader::skip_whitespace() {
    while (pos_ < text_.size()) {
        const char c = text_[pos_];
        if (c != ' ' && c != '\n' && c != '\r' && c != '\t') return;
        ++pos_;
    }
}

JsonReader::Kind JsonReader::peek() {
    if (!ok()) return Kind::Invalid;
    skip_whitespace();
    if (pos_ >= text_.size()) {
        fail("the text ends where a value should be");
        return Kind::Invalid;
    }
    switch (text_[pos_]) {
        case '{':
            return Kind::Object;
        case '[':
            return Kind::Array;
        case '"':
            return Kind::String;
        case 't':
        case 'f':
            return Kind::Bool;
        case 'n':
            return Kind::Null;
        default:
            if (text_[pos_] == '-' || is_digit(text_[pos_])) return Kind::Number;
            fail(describe(text_[pos_]) + " cannot start a value");
            return Kind::Invalid;
    }
}

bool JsonReader::enter(Kind kind, const char* expected) {
    const Kind k = peek();
    if (k != kind) return k == Kind::Invalid ? false : fail(expected);
    if (int(first_.size()) >= max_depth_)
        return fail("nested deeper than " + std::to_string(max_depth_) + " levels");
    ++pos_;
    first_.push_back(1);
    return true;
}

bool JsonReader::begin_object() {
    return enter(Kind::Object, "expected an object");
}

bool JsonReader::begin_array() {
    return enter(Kind::Array, "expected an array");
}

bool JsonReader::next_key(std::string_view& key) {
    if (!ok() || first_.empty()) return false;
    skip_whitespace();
    if (pos_ >= text_.size()) return fail("the text ends inside an object");
    char c = text_[pos_];
    if (c == '}') {
        ++pos_;
        first_.pop_back();
        return false;
    }
    if (!first_.back()) {
        if (c != ',') return fail("expected ',' or '}' after an object member");
        ++pos_;
        skip_whitespace();
        if (pos_ >= text_.size()) return fail("the text ends inside an object");
        c = text_[pos_];
    }
    if (c != '"') return fail("expected a member's name in double quotes");
    first_.back() = 0;
    if (!scan_string(key, key_buffer_)) return false;
    skip_whitespace();
    if (pos_ >= text_.size() || text_[pos_] != ':') return fail("expected ':' after a name");
    ++pos_;
    return true;
}

bool JsonReader::next_element() {
    if (!ok() || first_.empty()) return false;
    skip_whitespace();
    if (pos_ >= text_.size()) return fail("the text ends inside an array");
    const char c = text_[pos_];
    if (c == ']') {
        ++pos_;
        first_.pop_back();
        return false;
    }
    if (first_.back()) {
        first_.back() = 0;
        return true;
    }
    if (c != ',') return fail("expected ',' or ']' after an array element");
    ++pos_;
    skip_whitespace();
    if (pos_ < text_.size() && text_[pos_] == ']') return fail("a ',' before ']'");
    return true;
}

bool JsonReader::scan_number(std::size_t& begin, std::size_t& end, bool& integral) {
    begin = pos_;
    std::size_t i = pos_;
    const std::size_t n = text_.size();
    if (i < n && text_[i] == '-') ++i;
    // A file cut short most often ends inside a number: say so rather than what digit is missing.
    const auto missing_digit = [&](const char* what) {
        pos_ = i;
        return fail(i >= n ? "the text ends inside a number" : what);
    };
    if (i >= n || !is_digit(text_[i])) return missing_digit("a number needs a digit here");
    if (text_[i] == '0') {
        ++i;
    } else {
        while (i < n && is_digit(text_[i])) ++i;
    }
    integral = true;
    if (i < n && text_[i] == '.') {
        integral = false;
        ++i;
        if (i >= n || !is_digit(text_[i]))
            return missing_digit("a number needs a digit after its '.'");
        while (i < n && is_digit(text_[i])) ++i;
    }
    if (i < n && (text_[i] == 'e' || text_[i] == 'E')) {
        integral = false;
        ++i;
        if (i < n && (text_[i] == '+' || text_[i] == '-')) ++i;
        if (i >= n || !is_digit(text_[i]))
            return missing_digit("a number needs a digit in its exponent");
        while (i < n && is_digit(text_[i])) ++i;
    }
    // "01" or "1x": a value may be followed only by a delimiter or whitespace.
    if (i < n && (is_digit(text_[i]) || text_[i] == '.' || text_[i] == '-' || text_[i] == '+' ||
                  (text_[i] >= 'a' && text_[i] <= 'z') || (text_[i] >= 'A' && text_[i] <= 'Z'))) {
        pos_ = i;
        return fail("a number runs on into " + describe(text_[i]));
    }
    end = i;
    pos_ = i;
    return true;
}

bool JsonReader::read_number(double& out, bool* integral) {
    const Kind k = peek();
    if (k != Kind::Number) return k == Kind::Invalid ? false : fail("expected a number");
    std::size_t b = 0, e = 0;
    bool whole = false;
    if (!scan_number(b, e, whole)) return false;
    if (integral) *integral = whole;
    const auto r = std::from_chars(text_.data() + b, text_.data() + e, out);
    if (r.ec == std::errc::result_out_of_range || !std::isfinite(out)) {
        // from_chars reports underflow the same way: a number that small is zero.
        bool nonzero_digit = false;
        for (std::size_t i = b; i < e && text_[i] != 'e' && text_[i] != 'E'; ++i)
            nonzero_digit |= text_[i] >= '1' && text_[i] <= '9';
        std::size_t exp = b;
        while (exp < e && text_[exp] != 'e' && text_[exp] != 'E') ++exp;
        if (nonzero_digit && exp + 1 < e && text_[exp + 1] == '-') {
            out = text_[b] == '-' ? -0.0 : 0.0;
            return true;
        }
        pos_ = b;
        return fail("the number " + std::string(text_.substr(b, std::min<std::size_t>(e - b, 40))) +
                    " lies beyond a double's range");
    }
    if (r.ec != std::errc() || r.ptr != text_.data() + e) {
        pos_ = b;
        return fail("unreadable number");
    }
    return true;
}

bool JsonReader::expect_literal(std::string_view word) {
    if (text_.substr(pos_, word.size()) != word)
        return fail("expected '" + std::string(word) + "'");
    pos_ += word.size();
    const char c = pos_ < text_.size() ? text_[pos_] : ' ';
    if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || is_digit(c))
        return fail("'" + std::string(word) + "' runs on into " + describe(c));
    return true;
}

bool JsonReader::read_bool(bool& out) {
    const Kind k = peek();
    if (k != Kind::Bool) return k == Kind::Invalid ? false : fail("expected true or false");
    out = text_[pos_] == 't';
    return expect_literal(out ? "true" : "false");
}

bool JsonReader::read_string(std::string& out) {
    const Kind k = peek();
    if (k != Kind::String) return k == Kind::Invalid ? false : fail("expected a string");
    std::string_view view;
    if (!scan_string(view, out)) return false;
    if (view.data() != out.data()) out.assign(view);
    return true;
}

bool JsonReader::scan_string(std::string_view& out, std::string& buffer) {
    const std::size_t n = text_.size();
    std::size_t i = pos_ + 1;  // past the opening quote
    const std::size_t begin = i;
    bool escaped = false;
    buffer.clear();
    std::size_t run = begin;  // start of the bytes not yet copied into buffer
    while (true) {
        if (i >= n) {
            pos_ = i;
            return fail("the text ends inside a string");
        }
        const auto c = std::uint8_t(text_[i]);
        if (c == '"') break;
        if (c < 0x20) {
            pos_ = i;
            return fail("a control character inside a string (write it as \\u00XX)");
        }
        if (c >= 0x80) {
            const std::size_t len = utf8_sequence(text_, i);
            if (len == 0) {
                pos_ = i;
                return fail("a string that is not valid UTF-8");
            }
            i += len;
            continue;
        }
        if (c != '\\') {
            ++i;
            continue;
        }
        escaped = true;
        buffer.append(text_.substr(run, i - run));
        if (i + 1 >= n) {
            pos_ = i;
            return fail("the text ends inside a string");
        }
        const char e = text_[i + 1];
        i += 2;
        // The one-letter escapes and what they stand for.
        constexpr std::string_view kEscaped = "\"\\/bfnrt", kMeaning = "\"\\/\b\f\n\r\t";
        if (const auto one = kEscaped.find(e); one != std::string_view::npos) {
            buffer.push_back(kMeaning[one]);
            run = i;
            continue;
        }
        if (e != 'u') {
            pos_ = i - 1;
            return fail(std::string("unknown escape '\\") + e + "'");
        }
        const auto hex4 = [&](std::size_t at, std::uint32_t& v) {
            if (at + 4 > n) return false;
            v = 0;
            for (std::size_t k = 0; k < 4; ++k) {
                const int h = hex_value(text_[at + k]);
                if (h < 0) return false;
                v = v * 16 + std::uint32_t(h);
            }
            return true;
        };
        std::uint32_t cp = 0;
        if (!hex4(i, cp)) {
            pos_ = i;
            return fail("\\u needs four hex digits");
        }
        i += 4;
        if (cp >= 0xD800 && cp <= 0xDBFF) {  // a high surrogate needs its low half
            std::uint32_t lo = 0;
            if (i + 1 >= n || text_[i] != '\\' || text_[i + 1] != 'u' || !hex4(i + 2, lo) ||
                lo < 0xDC00 || lo > 0xDFFF) {
                pos_ = i;
                return fail("a \\u surrogate without its pair");
            }
            i += 6;
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
        } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
            pos_ = i;
            return fail("a \\u surrogate without its pair");
        }
        append_utf8(buffer, cp);
        run = i;
    }
    if (escaped) {
        buffer.append(text_.substr(run, i - run));
        out = buffer;
    } else {
        out = text_.substr(begin, i - begin);
    }
    pos_ = i + 1;
    return true;
}

bool JsonReader::skip_value() {
    switch (peek()) {
        case Kind::Object: {
            if (!begin_object()) return false;
            std::string_view key;
            while (next_key(key))
                if (!skip_value()) return false;
            return ok();
        }
        case Kind::Array:
            if (!begin_array()) return false;
            while (next_element())
                if (!skip_value()) return false;
            return ok();
        case Kind::String: {
            std::string_view s;
            std::string scratch;
            return scan_string(s, scratch);
        }
        case Kind::Number: {
            std::size_t b = 0, e = 0;
            bool integral = false;
            return scan_number(b, e, integral);
        }
        case Kind::Bool:
            return expect_literal(text_[pos_] == 't' ? "true" : "false");
        case Kind::Null:
            return expect_literal("null");
        case Kind::Invalid:
            return false;
    }
    return false;
}

bool JsonReader::end() {
    if (!ok()) return false;
    if (!first_.empty()) return fail("the text ends inside an object or array");
    skip_whitespace();
    if (pos_ < text_.size()) return fail("trailing characters after the value");
    return true;
}

}  // namespace crownprep::geo
