#include "io/json_reader.hpp"

#include <cctype>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace ringflow {

namespace {

class JsonParser {
 public:
  explicit JsonParser(const std::string& text) : s_(text) {}

  toml::table object_document() {
    skip_space();
    toml::table t = object();
    skip_space();
    if (pos_ != s_.size()) fail("text after the end of the object");
    return t;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("malformed JSON at offset " + std::to_string(pos_) + ": " + what);
  }
  void skip_space() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void expect(char c) {
    skip_space();
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  bool literal(const char* word) {
    const std::string w(word);
    if (s_.compare(pos_, w.size(), w) != 0) return false;
    pos_ += w.size();
    return true;
  }

  std::string string() {
    expect('"');
    std::string out;
    while (true) {
      if (pos_ >= s_.size()) fail("unterminated string");
      const char c = s_[pos_++];
      if (c == '"') return out;
      if (c != '\\') {
        out += c;
        continue;
      }
      if (pos_ >= s_.size()) fail("unterminated escape");
      const char e = s_[pos_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          if (pos_ + 4 > s_.size()) fail("short \\u escape");
          const unsigned long code = std::strtoul(s_.substr(pos_, 4).c_str(), nullptr, 16);
          pos_ += 4;
          // UTF-8 of a code point in the basic plane (summaries hold ASCII; enough for messages).
          if (code < 0x80) out += static_cast<char>(code);
          else if (code < 0x800) {
            out += static_cast<char>(0xC0 | (code >> 6));
            out += static_cast<char>(0x80 | (code & 0x3F));
          } else {
            out += static_cast<char>(0xE0 | (code >> 12));
            out += static_cast<char>(0x80 | ((code >> 6) & 0x3F));
            out += static_cast<char>(0x80 | (code & 0x3F));
          }
          break;
        }
        default: fail("unknown escape");
      }
    }
  }

  double number() {
    const char* begin = s_.c_str() + pos_;
    char* end = nullptr;
    const double v = std::strtod(begin, &end);
    if (end == begin) fail("expected a value");
    pos_ += static_cast<std::size_t>(end - begin);
    return v;
  }

  // Appends the value at pos_ to a table (under key) or an array; null is skipped.
  template <class Add>
  void value(Add&& add) {
    skip_space();
    const char c = peek();
    if (c == '{') add(object());
    else if (c == '[') add(array());
    else if (c == '"') add(string());
    else if (literal("true")) add(true);
    else if (literal("false")) add(false);
    else if (literal("null")) return;
    else add(number());
  }

  toml::table object() {
    expect('{');
    toml::table t;
    skip_space();
    if (peek() == '}') {
      ++pos_;
      return t;
    }
    while (true) {
      skip_space();
      const std::string key = string();
      expect(':');
      value([&](auto&& v) { t.insert_or_assign(key, std::forward<decltype(v)>(v)); });
      skip_space();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      expect('}');
      return t;
    }
  }

  toml::array array() {
    expect('[');
    toml::array a;
    skip_space();
    if (peek() == ']') {
      ++pos_;
      return a;
    }
    while (true) {
      value([&](auto&& v) { a.push_back(std::forward<decltype(v)>(v)); });
      skip_space();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      expect(']');
      return a;
    }
  }

  const std::string& s_;
  std::size_t pos_ = 0;
};

}  // namespace

toml::table parse_json_object(const std::string& text) { return JsonParser(text).object_document(); }

toml::table read_json_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return parse_json_object(ss.str());
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(file.string() + ": " + e.what());
  }
}

}  // namespace ringflow
