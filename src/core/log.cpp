#include "core/log.hpp"

#include <cstdio>

namespace softdeca::log {
namespace {
int g_rank = 0;
bool g_quiet = false;
void emit(const char* prefix, const char* fmt, va_list ap) {
  std::fputs(prefix, stderr);
  std::vfprintf(stderr, fmt, ap);
  std::fputc('\n', stderr);
  std::fflush(stderr);
}
}  // namespace

void set_rank(int rank) { g_rank = rank; }
void set_quiet(bool quiet) { g_quiet = quiet; }

void info(const char* fmt, ...) {
  if (g_rank != 0 || g_quiet) return;
  va_list ap;
  va_start(ap, fmt);
  emit("[softdeca] ", fmt, ap);
  va_end(ap);
}
void warn(const char* fmt, ...) {
  if (g_rank != 0) return;
  va_list ap;
  va_start(ap, fmt);
  emit("[softdeca] warning: ", fmt, ap);
  va_end(ap);
}
void error(const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  emit("[softdeca] error: ", fmt, ap);
  va_end(ap);
}
void all(const char* fmt, ...) {
  char prefix[32];
  std::snprintf(prefix, sizeof prefix, "[softdeca %d] ", g_rank);
  va_list ap;
  va_start(ap, fmt);
  emit(prefix, fmt, ap);
  va_end(ap);
}

}  // namespace softdeca::log
