#pragma once
// Error types and the exit codes every softdeca command uses.
#include <stdexcept>
#include <string>

namespace softdeca {

/// Process exit codes, shared by all subcommands and the job scripts.
enum ExitCode : int {
  kExitOk = 0,
  kExitFailure = 1,   ///< a computation failed (recorded in summary.json)
  kExitBadInput = 2,  ///< bad input: message names the file, the field and the expected range
  kExitSamplesFailed = 3,  ///< sweep finished, but some samples failed (recorded; --allow-failures: 0)
  kExitRequeue = 75,  ///< interrupted by SIGTERM/SIGUSR1 after a clean flush: requeue me (EX_TEMPFAIL)
};

/// Bad user input. what() reads "FILE: FIELD: problem (expected ...)".
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, const std::string& field, const std::string& problem)
      : std::runtime_error(compose(file, field, problem)), file_(file), field_(field) {}
  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }

 private:
  static std::string compose(const std::string& file, const std::string& field,
                             const std::string& problem) {
    std::string s;
    if (!file.empty()) s += file + ": ";
    if (!field.empty()) s += field + ": ";
    return s + problem;
  }
  std::string file_, field_;
};

/// A numerical invariant broke (det F <= 0 where it must not, NaN in a result, ...).
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace softdeca
