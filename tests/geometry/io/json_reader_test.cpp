// JsonReader: it walks what nlohmann accepts, refuses what nlohmann refuses, reads numbers and
// strings to the same values, and says where a document breaks.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "geometry/io/json_reader.h"

using namespace crownprep::geo;

namespace {

/// Whether the reader accepts the whole text as one JSON value.
bool accepts(const std::string& text, std::string* error = nullptr) {
    JsonReader in(text);
    const bool ok = in.skip_value() && in.end();
    if (error) *error = in.error();
    return ok;
}

bool nlohmann_accepts(const std::string& text) {
    return nlohmann::json::accept(text);
}

/// Reads any value into an nlohmann tree through the reader, to compare with nlohmann's own parse.
bool read_tree(JsonReader& in, nlohmann::json& out) {
    switch (in.peek()) {
        case JsonReader::Kind::Object: {
            out = nlohmann::json::object();
            in.begin_object();
            std::string_view key;
            while (in.next_key(key)) {
                const std::string name(key);
                if (!read_tree(in, out[name])) return false;
            }
            return in.ok();
        }
        case JsonReader::Kind::Array: {
            out = nlohmann::json::array();
            in.begin_array();
            while (in.next_element()) {
                out.push_back(nullptr);
                if (!read_tree(in, out.back())) return false;
            }
            return in.ok();
        }
        case JsonReader::Kind::String: {
            std::string s;
            if (!in.read_string(s)) return false;
            out = s;
            return true;
        }
        case JsonReader::Kind::Number: {
            double v = 0;
            if (!in.read_number(v)) return false;
            out = v;
            return true;
        }
        case JsonReader::Kind::Bool: {
            bool b = false;
            if (!in.read_bool(b)) return false;
            out = b;
            return true;
        }
        case JsonReader::Kind::Null:
            return in.skip_value();
        case JsonReader::Kind::Invalid:
            return false;
    }
    return false;
}

}  // namespace

TEST(JsonReader, AcceptsWhatJsonIsAndRefusesTheRestAsNlohmannDoes) {
    const std::vector<std::string> texts = {
        "{}", "[]", " [ ] ", "0", "-0", "1.5e-3", "1E+2", "-12.25", "true", "false", "null",
        R"("a\"b\\c\/d\b\f\n\r\t")", R"("\u00e9\u4e2d\ud83d\ude00")", "\"\xc3\xa9\"",
        R"({"a": [1, 2, {"b": null}], "c": "d"})", "[[[[[]]]]]", "\t\r\n[1]\n",
        // refused
        "", " ", "{", "[", "[1,]", "[,1]", "{\"a\":1,}", "{\"a\" 1}", "{a: 1}", "{'a': 1}", "01",
        "1.", ".5", "-", "1e", "1e+", "+1", "0x10", "NaN", "Infinity", "tru", "nulll", "[1 2]",
        "{\"a\":1 \"b\":2}", "\"unterminated", "\"tab\there\"", R"("\x")", R"("\u12")",
        R"("\ud83d")", R"("\ude00")", "\"\xc3\"", "\"\xff\"",
        "\"\xed\xa0\x80\"",  // a raw surrogate
        "[1] 2", "// comment\n[]", "[1]]", "{\"a\":}", "[\"a\":1]", "1 ", " 1"};
    for (const std::string& t : texts) {
        std::string error;
        EXPECT_EQ(accepts(t, &error), nlohmann_accepts(t)) << "text: " << t << "\nerror: " << error;
    }
}

TEST(JsonReader, ReadsNumbersAndStringsToNlohmannsValues) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
    std::uniform_int_distribution<int> exponent(-30, 30);
    nlohmann::json doc = {
        {"name", "caf\xc3\xa9 \"quoted\" \\ \n"}, {"flag", true}, {"none", nullptr}};
    auto& numbers = doc["numbers"] = nlohmann::json::array();
    for (int i = 0; i < 2000; ++i) numbers.push_back(mantissa(rng) * std::pow(10.0, exponent(rng)));
    numbers.push_back(0);
    numbers.push_back(-123456789);
    numbers.push_back(1.7976931348623157e308);
    numbers.push_back(5e-324);
    doc["escaped"] = nlohmann::json::parse(R"("\u0041\u00e9\ud83d\ude00\t")");
    for (const std::string& text : {doc.dump(), doc.dump(2)}) {
        JsonReader in(text);
        nlohmann::json back;
        ASSERT_TRUE(read_tree(in, back)) << in.error();
        ASSERT_TRUE(in.end()) << in.error();
        // Every number compares as a double: nlohmann keeps integers apart, the reader does not.
        EXPECT_EQ(back["name"], doc["name"]);
        EXPECT_EQ(back["escaped"], doc["escaped"]);
        EXPECT_EQ(back["flag"], true);
        EXPECT_TRUE(back["none"].is_null());
        ASSERT_EQ(back["numbers"].size(), doc["numbers"].size());
        for (std::size_t i = 0; i < numbers.size(); ++i)
            ASSERT_EQ(back["numbers"][i].get<double>(), numbers[i].get<double>()) << i;
    }
}

TEST(JsonReader, TellsIntegersAndRefusesNumbersBeyondADouble) {
    const auto read = [](const std::string& text, double& v, bool& integral) {
        JsonReader in(text);
        return in.read_number(v, &integral) && in.end();
    };
    double v = 0;
    bool integral = false;
    ASSERT_TRUE(read("42", v, integral));
    EXPECT_EQ(v, 42.0);
    EXPECT_TRUE(integral);
    ASSERT_TRUE(read("4.0", v, integral));
    EXPECT_FALSE(integral);
    ASSERT_TRUE(read("4e0", v, integral));
    EXPECT_FALSE(integral);
    ASSERT_TRUE(read("1e-400", v, integral));  // below a double's smallest: zero, as strtod has it
    EXPECT_EQ(v, 0.0);
    JsonReader big("1e400");
    EXPECT_FALSE(big.read_number(v));
    EXPECT_NE(big.error().find("beyond a double's range"), std::string::npos) << big.error();
    JsonReader word("\"1\"");
    EXPECT_FALSE(word.read_number(v));
    EXPECT_NE(word.error().find("expected a number"), std::string::npos) << word.error();
}

TEST(JsonReader, SaysWhereTheTextBreaks) {
    const std::string text = "{\"a\": [1, 2],\n \"b\": [3 4]}";
    std::string error;
    ASSERT_FALSE(accepts(text, &error));
    EXPECT_NE(error.find("line 2, column 10"), std::string::npos) << error;
    EXPECT_NE(error.find("expected ',' or ']'"), std::string::npos) << error;
    // A file cut inside a number says so; a byte that is not text is shown by its value.
    ASSERT_FALSE(accepts("[1.", &error));
    EXPECT_NE(error.find("the text ends inside a number"), std::string::npos) << error;
    ASSERT_FALSE(accepts("[1.x]", &error));
    EXPECT_NE(error.find("needs a digit after its '.'"), std::string::npos) << error;
    ASSERT_FALSE(accepts("\x9c\x01", &error));
    EXPECT_NE(error.find("byte 0x9C cannot start a value"), std::string::npos) << error;
    // A failed reader stays failed: the first error is the one kept.
    JsonReader in("[1 2]");
    in.begin_array();
    double v = 0;
    EXPECT_TRUE(in.next_element());
    EXPECT_TRUE(in.read_number(v));
    EXPECT_FALSE(in.next_element());
    EXPECT_FALSE(in.ok());
    const std::string first = in.error();
    EXPECT_FALSE(in.read_number(v));
    EXPECT_FALSE(in.end());
    EXPECT_EQ(in.error(), first);
}

TEST(JsonReader, DeepNestingIsAnErrorNotAStackOverflow) {
    const std::string deep = std::string(1000000, '[') + std::string(1000000, ']');
    std::string error;
    EXPECT_FALSE(accepts(deep, &error));
    EXPECT_NE(error.find("nested deeper than 512"), std::string::npos) << error;
    const std::string fine = std::string(500, '[') + std::string(500, ']');
    EXPECT_TRUE(accepts(fine, &error)) << error;
}
