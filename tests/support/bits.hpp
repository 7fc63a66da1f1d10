// Bitwise equality, the suite's one definition: what "the same results"
// means wherever a test compares two runs, two thread counts or a restart.
#pragma once

#include <cmath>
#include <cstring>
#include <type_traits>

namespace vt_test {

// The same double, bit for bit; any two NaNs count as equal (a NaN is a
// NaN wherever the tests meet one, whatever its payload).
inline bool same_bits(double a, double b) {
  if (std::isnan(a) && std::isnan(b)) return true;
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// Two arrays of trivially copyable values (AlignedVector, std::vector,
// std::array), of equal length and equal bytes.
template <class Array>
  requires requires(const Array& a) {
    a.data();
    a.size();
  }
bool same_bits(const Array& a, const Array& b) {
  using Value = std::remove_cvref_t<decltype(*a.data())>;
  static_assert(std::is_trivially_copyable_v<Value>);
  // (memcmp of the null data() of empty vectors is undefined, even for 0 bytes.)
  return a.size() == b.size() &&
         (a.size() == 0 || std::memcmp(a.data(), b.data(), a.size() * sizeof(Value)) == 0);
}

}  // namespace vt_test
