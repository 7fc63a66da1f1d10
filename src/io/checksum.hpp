// A 64-bit checksum for detecting damaged files (an integrity check, not a
// signature: anyone can recompute it).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace vt {

// Each 8-byte little-endian word is xor-ed into the state and the state is
// then run through splitmix64's finalizer, a bijection in which every input
// bit flips each output bit with probability about 1/2. So a change in one
// word reaches every bit of the state before the next word comes in, and
// two changes cancel only with probability about 2^-64, wherever their bits
// are. (The format-1 checksum multiplied by a prime instead, which carries
// differences only towards the high bits: flipping the sign bits of two
// doubles left it unchanged.) The total length is mixed in last, so that
// appended or removed zero bytes change the sum too.
class Checksum {
 public:
  void add(const void* data, std::size_t bytes);
  std::uint64_t value() const;
  std::string hex() const;  // value() as 16 lowercase hex digits

 private:
  void mix_word(std::uint64_t word);

  std::uint64_t state_ = 0x9e3779b97f4a7c15ull;
  std::uint64_t length_ = 0;
  unsigned char pending_[8] = {};  // bytes of a word split across add() calls
  std::size_t pending_bytes_ = 0;
};

}  // namespace vt
