#pragma once
// JsonReader: a pull reader for JSON text (RFC 8259). The caller walks the document value by
// value and keeps what it wants; nothing else is built. A molar's PATH.json is ~110 MB and ten
// million numbers: a DOM (nlohmann) spent 7.7 s on it allocating a node per number, a pull reader
// spends the time of converting the numbers.
//
// Strict: it accepts JSON and nothing else (no comments, trailing commas, NaN, leading zeros or
// '+'); strings are valid UTF-8 without raw control characters; nesting is at most max_depth
// deep, so no input can exhaust the stack. The first syntax error stops the reader: every later
// call returns false, and error() says what and where ("line 3, column 17 (byte 52): expected ','
// or ']' after an array element").
//
// Use:
//   JsonReader in(text);
//   if (!in.begin_object()) ...;
//   std::string_view key;
//   while (in.next_key(key)) {            // false at the closing '}' or on an error
//       if (key == "points") { in.begin_array(); while (in.next_element()) in.read_number(x); }
//       else in.skip_value();
//   }
//   if (!in.ok() || !in.end()) ...;       // end(): only whitespace is left
// A value's kind can be asked first (peek) to report a wrong type in the caller's own words.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace crownprep::geo {

class JsonReader {
  public:
    enum class Kind { Object, Array, String, Number, Bool, Null, Invalid };

    explicit JsonReader(std::string_view text, int max_depth = 512);

    /// The kind of the next value, from its first character. Invalid, with an error set, when
    /// the next character cannot start a value (or the reader has already failed).
    Kind peek();

    /// Consume '{' and enter the object; false (and an error) when the next value is not one.
    bool begin_object();
    /// The next member's key, after its ':' (valid until the next call); the caller then reads
    /// or skips the value. False at the object's '}' (consumed) or on an error: see ok().
    bool next_key(std::string_view& key);

    /// Consume '[' and enter the array; false (and an error) when the next value is not one.
    bool begin_array();
    /// True when another element follows (the caller reads or skips it); false at the array's
    /// ']' (consumed) or on an error: see ok().
    bool next_element();

    /// A number, as the nearest double (one too small for a double reads as 0). An error when
    /// the value is not a number or lies beyond a double's range. `integral`, when given, says
    /// whether it was written without fraction or exponent (an integer, as JSON tells them).
    bool read_number(double& out, bool* integral = nullptr);
    bool read_bool(bool& out);
    /// A string, unescaped (UTF-8).
    bool read_string(std::string& out);
    /// Reads past the next value, whatever it is (nested values included).
    bool skip_value();

    /// True when only whitespace is left; else an error ("trailing characters").
    bool end();

    bool ok() const { return error_.empty(); }
    /// What went wrong and where, or empty.
    const std::string& error() const { return error_; }
    /// The byte at which the reader stands (for a caller's own messages).
    std::size_t offset() const { return pos_; }

  private:
    bool fail(std::string_view what);
    /// Consumes the '{' or '[' of a value of `kind` and opens it; else `expected` as the error.
    bool enter(Kind kind, const char* expected);
    void skip_whitespace();
    /// Scans a number's extent at pos_; integral: no fraction and no exponent.
    bool scan_number(std::size_t& begin, std::size_t& end, bool& integral);
    /// Reads a string at pos_ (at its opening quote) into a view of the text when it has no
    /// escapes, else decodes it into `buffer` and views that.
    bool scan_string(std::string_view& out, std::string& buffer);
    bool expect_literal(std::string_view word);

    std::string_view text_;
    std::size_t pos_ = 0;
    int max_depth_;
    /// Per open object or array, whether its first member is still to come.
    std::vector<char> first_;
    std::string key_buffer_;
    std::string error_;
};

}  // namespace crownprep::geo
