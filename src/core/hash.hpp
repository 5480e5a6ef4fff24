#pragma once
// FNV-1a 64, the content hash of cache keys and spec hashes (not cryptographic: it names cache
// entries and rows, it does not guard against tampering):
//     h_0 = 1469598103934665603,   h_{k+1} = (h_k xor byte_k) * 1099511628211   (mod 2^64)
#include <Eigen/Core>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

namespace softdeca {

struct Fnv1a64 {
  std::uint64_t h = 1469598103934665603ull;

  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ull;
  }
  void integer(long long v) { bytes(&v, sizeof v); }
  /// The characters and the terminating 0 (so "ab","c" and "a","bc" differ).
  void text(const char* s) { bytes(s, std::strlen(s) + 1); }
  /// rows, cols (two long long), then the coefficients in storage order.
  template <class Derived>
  void eigen(const Eigen::DenseBase<Derived>& m) {
    const auto r = m.derived().eval();
    const long long dims[2] = {static_cast<long long>(r.rows()), static_cast<long long>(r.cols())};
    bytes(dims, sizeof dims);
    bytes(r.data(), sizeof(typename Derived::Scalar) * static_cast<std::size_t>(r.size()));
  }
  /// 16 lower-case hex digits.
  std::string hex() const {
    char s[17];
    std::snprintf(s, sizeof s, "%016llx", static_cast<unsigned long long>(h));
    return s;
  }
};

}  // namespace softdeca
