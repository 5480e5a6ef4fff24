// A small JSON reader and string escaper: just enough for the META section and the identity
// file's meta (the library depends on Eigen only).
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace softdeca::infer::detail {

struct Json {
  enum class Type { null, boolean, number, string, array, object } type = Type::null;
  bool boolean = false;
  double number = 0.0;
  std::string string;
  std::vector<Json> array;
  std::vector<std::pair<std::string, Json>> object;
  std::size_t begin = 0, end = 0;  ///< byte span of this value in the parsed text

  /// Member `key` of an object, or nullptr.
  const Json* find(std::string_view key) const;
};

/// Parses one JSON value filling all of `text` (whitespace around it allowed); throws
/// std::runtime_error("offset N: expected ...") on malformed text.
Json parse_json(std::string_view text);

/// `s` as a JSON string literal, quotes included.
std::string json_quote(std::string_view s);

}  // namespace softdeca::infer::detail
