// The inference library's one error type.
#pragma once

#include <stdexcept>
#include <string>

namespace softdeca::infer {

/// Every failure of the library: a bad model or identity file, bad arguments (weights of the
/// wrong count, NaN, out of 0..1), an unknown name. what() names the file (or the call), the
/// section and the field, and what was expected, e.g.
///   "head.sdm: section HYPER, field layer 1 W[3]: value nan (expected a finite number)".
class Error : public std::runtime_error {
 public:
  Error(const std::string& where, const std::string& section, const std::string& field,
        const std::string& problem)
      : std::runtime_error(compose(where, section, field, problem)),
        where_(where), section_(section), field_(field) {}

  const std::string& where() const { return where_; }
  const std::string& section() const { return section_; }
  const std::string& field() const { return field_; }

 private:
  static std::string compose(const std::string& where, const std::string& section,
                             const std::string& field, const std::string& problem) {
    std::string s = where;
    if (!section.empty()) s += ": section " + section;
    if (!field.empty()) s += (section.empty() ? ": field " : ", field ") + field;
    return s + ": " + problem;
  }
  std::string where_, section_, field_;
};

}  // namespace softdeca::infer
