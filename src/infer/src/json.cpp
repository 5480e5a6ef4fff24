#include "json.hpp"

#include <cctype>
#include <cstdlib>
#include <stdexcept>

namespace softdeca::infer::detail {

const Json* Json::find(std::string_view key) const {
  for (const auto& [k, v] : object)
    if (k == key) return &v;
  return nullptr;
}

namespace {

// Recursive descent over RFC 8259; depth is bounded so hostile files cannot exhaust the stack.
class Parser {
 public:
  explicit Parser(std::string_view t) : t_(t) {}

  Json document() {
    Json v = value(0);
    skip_space();
    if (i_ != t_.size()) fail("end of text");
    return v;
  }

 private:
  [[noreturn]] void fail(const char* expected) const {
    throw std::runtime_error("offset " + std::to_string(i_) + ": expected " + expected);
  }
  void skip_space() {
    while (i_ < t_.size() && (t_[i_] == ' ' || t_[i_] == '\t' || t_[i_] == '\n' || t_[i_] == '\r')) ++i_;
  }
  bool eat(char c) {
    skip_space();
    if (i_ < t_.size() && t_[i_] == c) { ++i_; return true; }
    return false;
  }
  void literal(std::string_view word) {
    if (t_.substr(i_, word.size()) != word) fail("a JSON value");
    i_ += word.size();
  }

  Json value(int depth) {
    if (depth > 64) fail("nesting depth <= 64");
    skip_space();
    if (i_ >= t_.size()) fail("a JSON value");
    Json v;
    v.begin = i_;
    const char c = t_[i_];
    if (c == '{') {
      v.type = Json::Type::object;
      ++i_;
      if (!eat('}')) {
        do {
          skip_space();
          if (i_ >= t_.size() || t_[i_] != '"') fail("a string key");
          std::string key = string_body();
          if (!eat(':')) fail("':'");
          v.object.emplace_back(std::move(key), value(depth + 1));
        } while (eat(','));
        if (!eat('}')) fail("',' or '}'");
      }
    } else if (c == '[') {
      v.type = Json::Type::array;
      ++i_;
      if (!eat(']')) {
        do v.array.push_back(value(depth + 1));
        while (eat(','));
        if (!eat(']')) fail("',' or ']'");
      }
    } else if (c == '"') {
      v.type = Json::Type::string;
      v.string = string_body();
    } else if (c == 't') { literal("true"); v.type = Json::Type::boolean; v.boolean = true; }
    else if (c == 'f') { literal("false"); v.type = Json::Type::boolean; }
    else if (c == 'n') { literal("null"); }
    else {
      v.type = Json::Type::number;
      const std::size_t start = i_;
      if (i_ < t_.size() && t_[i_] == '-') ++i_;
      while (i_ < t_.size() && (std::isdigit(static_cast<unsigned char>(t_[i_])) || t_[i_] == '.' ||
                                t_[i_] == 'e' || t_[i_] == 'E' || t_[i_] == '+' || t_[i_] == '-'))
        ++i_;
      const std::string num(t_.substr(start, i_ - start));
      char* end = nullptr;
      v.number = std::strtod(num.c_str(), &end);
      if (num.empty() || end != num.c_str() + num.size()) { i_ = start; fail("a JSON value"); }
    }
    v.end = i_;
    return v;
  }

  // At the opening quote; returns the decoded string and moves past the closing quote.
  std::string string_body() {
    ++i_;
    std::string s;
    while (true) {
      if (i_ >= t_.size()) fail("'\"' closing the string");
      const char c = t_[i_++];
      if (c == '"') return s;
      if (static_cast<unsigned char>(c) < 0x20) fail("no control characters in a string");
      if (c != '\\') { s += c; continue; }
      if (i_ >= t_.size()) fail("an escape");
      const char e = t_[i_++];
      switch (e) {
        case '"': s += '"'; break;
        case '\\': s += '\\'; break;
        case '/': s += '/'; break;
        case 'b': s += '\b'; break;
        case 'f': s += '\f'; break;
        case 'n': s += '\n'; break;
        case 'r': s += '\r'; break;
        case 't': s += '\t'; break;
        case 'u': append_utf8(s, code_point()); break;
        default: fail("a valid escape");
      }
    }
  }
  unsigned hex4() {
    if (i_ + 4 > t_.size()) fail("4 hex digits");
    unsigned u = 0;
    for (int k = 0; k < 4; ++k) {
      const char h = t_[i_++];
      u <<= 4;
      if (h >= '0' && h <= '9') u |= unsigned(h - '0');
      else if (h >= 'a' && h <= 'f') u |= unsigned(h - 'a' + 10);
      else if (h >= 'A' && h <= 'F') u |= unsigned(h - 'A' + 10);
      else fail("4 hex digits");
    }
    return u;
  }
  unsigned code_point() {
    unsigned u = hex4();
    if (u >= 0xD800 && u < 0xDC00) {  // high surrogate: a low one must follow
      if (i_ + 2 > t_.size() || t_[i_] != '\\' || t_[i_ + 1] != 'u') fail("a low surrogate");
      i_ += 2;
      const unsigned lo = hex4();
      if (lo < 0xDC00 || lo >= 0xE000) fail("a low surrogate");
      u = 0x10000 + ((u - 0xD800) << 10) + (lo - 0xDC00);
    }
    return u;
  }
  static void append_utf8(std::string& s, unsigned u) {
    if (u < 0x80) s += char(u);
    else if (u < 0x800) { s += char(0xC0 | (u >> 6)); s += char(0x80 | (u & 0x3F)); }
    else if (u < 0x10000) {
      s += char(0xE0 | (u >> 12)); s += char(0x80 | ((u >> 6) & 0x3F)); s += char(0x80 | (u & 0x3F));
    } else {
      s += char(0xF0 | (u >> 18)); s += char(0x80 | ((u >> 12) & 0x3F));
      s += char(0x80 | ((u >> 6) & 0x3F)); s += char(0x80 | (u & 0x3F));
    }
  }

  std::string_view t_;
  std::size_t i_ = 0;
};

}  // namespace

Json parse_json(std::string_view text) { return Parser(text).document(); }

std::string json_quote(std::string_view s) {
  static const char* hex = "0123456789abcdef";
  std::string q = "\"";
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"') q += "\\\"";
    else if (c == '\\') q += "\\\\";
    else if (c == '\n') q += "\\n";
    else if (c == '\t') q += "\\t";
    else if (c == '\r') q += "\\r";
    else if (u < 0x20) { q += "\\u00"; q += hex[u >> 4]; q += hex[u & 15]; }
    else q += c;
  }
  return q + "\"";
}

}  // namespace softdeca::infer::detail
