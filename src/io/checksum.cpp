#include "io/checksum.hpp"

#include <cstring>

#include <fmt/format.h>

namespace vt {

namespace {

// splitmix64's output function (Steele, Lea, Flood 2014; the constants are
// Stafford's "Mix13"): full avalanche at about 1 ns per word.
std::uint64_t avalanche(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// Little-endian on every host, so that a file checks the same everywhere.
std::uint64_t load_le(const unsigned char* p) {
  std::uint64_t word = 0;
  for (int k = 7; k >= 0; --k) word = (word << 8) | p[k];
  return word;
}

}  // namespace

void Checksum::mix_word(std::uint64_t word) { state_ = avalanche(state_ ^ word); }

void Checksum::add(const void* data, std::size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  length_ += bytes;
  // Words are taken at multiples of 8 bytes of the whole stream, however it
  // is split into calls (the file is read in chunks).
  while (pending_bytes_ > 0 && pending_bytes_ < 8 && bytes > 0) {
    pending_[pending_bytes_++] = *p++;
    --bytes;
  }
  if (pending_bytes_ > 0) {
    if (pending_bytes_ < 8) return;  // the word is still incomplete
    mix_word(load_le(pending_));
    pending_bytes_ = 0;
  }
  for (; bytes >= 8; p += 8, bytes -= 8) mix_word(load_le(p));
  std::memcpy(pending_, p, bytes);
  pending_bytes_ = bytes;
}

std::uint64_t Checksum::value() const {
  // The last partial word is zero-padded; the length tells it apart from a
  // word that really ends in zeros.
  std::uint64_t state = state_;
  if (pending_bytes_ > 0) {
    unsigned char last[8] = {};
    std::memcpy(last, pending_, pending_bytes_);
    state = avalanche(state ^ load_le(last));
  }
  return avalanche(state ^ length_);
}

std::string Checksum::hex() const { return fmt::format("{:016x}", value()); }

}  // namespace vt
