#pragma once
// Stable 64-bit hashing for spec and sample identities (not cryptographic: it only has to be
// deterministic across runs, ranks and machines).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace softdeca::sweep {

/// FNV-1a, 64 bit: h = (h XOR byte) * 0x100000001b3 over the bytes, from the offset basis.
class Hasher {
 public:
  Hasher& bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h_ = (h_ ^ p[i]) * 0x100000001b3ull;
    return *this;
  }
  Hasher& str(std::string_view s) {
    std::uint64_t n = s.size();
    bytes(&n, sizeof n);
    return bytes(s.data(), s.size());
  }
  Hasher& f64(double v) {
    if (v == 0.0) v = 0.0;  // -0 and +0 hash alike
    return bytes(&v, sizeof v);
  }
  Hasher& u64(std::uint64_t v) { return bytes(&v, sizeof v); }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ull;
};

/// SplitMix64 finaliser: a bijective mix of all 64 bits (Steele et al. 2014).
inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

/// Deterministic stream of uniform numbers from a seed (SplitMix64 sequence). Portable: unlike
/// std distributions, the values are the same with every standard library.
class Stream {
 public:
  explicit Stream(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next_u64() {
    const std::uint64_t z = splitmix64(state_);
    state_ += 0x9e3779b97f4a7c15ull;
    return z;
  }
  /// Uniform in [0, 1): top 53 bits.
  double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  /// Uniform integer in [0, n).
  std::uint64_t below(std::uint64_t n) { return static_cast<std::uint64_t>(uniform() * n) % n; }

 private:
  std::uint64_t state_;
};

inline std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace softdeca::sweep
