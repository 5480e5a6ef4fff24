#pragma once
// Minimal progress logging. Messages go to stderr; with MPI only rank 0 prints unless `all`.
#include <cstdarg>
#include <string>

namespace softdeca::log {

/// Set the rank used to filter messages (call once after MPI_Init). Default 0.
void set_rank(int rank);
/// Quiet mode suppresses info() (errors still print).
void set_quiet(bool quiet);

void info(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
void warn(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
void error(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
/// Printed on every rank, prefixed with the rank.
void all(const char* fmt, ...) __attribute__((format(printf, 1, 2)));

}  // namespace softdeca::log
