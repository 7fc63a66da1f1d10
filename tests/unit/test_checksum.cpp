// The checkpoint checksum (io/checksum.hpp): independent of how the
// input is split into calls, and sensitive to the changes the format-1
// checksum missed (flips confined to the top bits of 8-byte words).
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "io/checksum.hpp"

namespace {

std::uint64_t checksum_of(const std::string& bytes) {
  vt::Checksum c;
  c.add(bytes.data(), bytes.size());
  return c.value();
}

std::string sample_bytes(std::size_t n) {
  std::string bytes(n, '\0');
  std::uint64_t x = 12345;
  for (char& b : bytes) {
    x = x * 6364136223846793005ull + 1442695040888963407ull;
    b = static_cast<char>(x >> 56);
  }
  return bytes;
}

TEST(Checksum, DoesNotDependOnHowTheInputIsSplit) {
  const std::string bytes = sample_bytes(1003);  // not a multiple of 8
  const std::uint64_t whole = checksum_of(bytes);
  for (std::size_t piece : {1u, 3u, 7u, 8u, 9u, 64u, 1000u}) {
    vt::Checksum c;
    for (std::size_t at = 0; at < bytes.size(); at += piece)
      c.add(bytes.data() + at, std::min(piece, bytes.size() - at));
    EXPECT_EQ(c.value(), whole) << "pieces of " << piece << " bytes";
  }
  EXPECT_EQ(vt::Checksum().hex().size(), 16u);
}

// Every pair of flips of the same high bit in two different words, and every
// single flip, gives a distinct checksum, different from the original.
TEST(Checksum, PairsOfHighBitFlipsDoNotCancel) {
  std::vector<double> values(32);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = 0.1 * static_cast<double>(i) - 1.3;
  std::string bytes(values.size() * 8, '\0');
  std::memcpy(bytes.data(), values.data(), bytes.size());
  std::set<std::uint64_t> seen = {checksum_of(bytes)};
  std::size_t variants = 1;
  for (int bit : {63, 62, 56, 0}) {
    const auto flip = [&](std::string& b, std::size_t word) {
      b[word * 8 + static_cast<std::size_t>(bit / 8)] ^= static_cast<char>(1 << (bit % 8));
    };
    for (std::size_t i = 0; i < values.size(); ++i) {
      std::string one = bytes;
      flip(one, i);
      seen.insert(checksum_of(one));
      ++variants;
      for (std::size_t j = i + 1; j < values.size(); ++j) {
        std::string two = one;
        flip(two, j);
        seen.insert(checksum_of(two));
        ++variants;
      }
    }
  }
  EXPECT_EQ(seen.size(), variants) << "some changes left the checksum unchanged or collided";
}

TEST(Checksum, TrailingZerosChangeTheSum) {
  const std::string bytes = sample_bytes(64);
  EXPECT_NE(checksum_of(bytes), checksum_of(bytes + std::string(1, '\0')));
  EXPECT_NE(checksum_of(bytes), checksum_of(bytes + std::string(8, '\0')));
  EXPECT_NE(checksum_of(""), checksum_of(std::string(1, '\0')));
  EXPECT_NE(checksum_of(std::string(7, '\0')), checksum_of(std::string(8, '\0')));
}

}  // namespace
