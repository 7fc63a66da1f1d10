// gather_sorted (sorted_gather.hpp) against plain indexing: for sorted
// indices as the pair slots' "a" ends are (runs of 0 to 5 slots per
// particle, gaps of particles without any, slots up to the last particle),
// over windows of every alignment and length up to a block, every value must
// be the indexed one, bit for bit. With AVX-512 both of its ways must have
// been taken: permuted loads and the scalar ones. And for indices that do
// not ascend, the same. The arrays end where an unreadable page begins, so
// that a load past their end crashes the test.
#include <gtest/gtest.h>

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <random>
#include <stdexcept>
#include <vector>

#include "engine/detail/sorted_gather.hpp"

namespace {

constexpr std::size_t kParticles = 400, kCapacity = 256;

// Slot indices in ascending order: mostly 0 to 5 slots per particle, a gap
// of 9 to 20 particles without slots now and then (so that eight slots span
// eight particles or more), and slots on the last particles.
std::vector<vt::Index> sorted_index(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> run(0, 5), gap(9, 20), chance(0, 29);
  std::vector<vt::Index> index;
  for (std::size_t i = 0; i < kParticles; ++i) {
    if (chance(rng) == 0 && i + 40 < kParticles) i += static_cast<std::size_t>(gap(rng));
    const int slots = i + 3 >= kParticles ? 2 : run(rng);
    for (int s = 0; s < slots; ++s) index.push_back(static_cast<vt::Index>(i));
  }
  return index;
}

// n doubles that end where an unreadable page begins.
class GuardedArray {
 public:
  explicit GuardedArray(std::size_t n) {
    const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
    bytes_ = (n * sizeof(double) + page - 1) / page * page + page;
    void* region = mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (region == MAP_FAILED) throw std::runtime_error("mmap failed");
    region_ = static_cast<char*>(region);
    char* guard = region_ + bytes_ - page;
    if (mprotect(guard, page, PROT_NONE) != 0) throw std::runtime_error("mprotect failed");
    data_ = reinterpret_cast<double*>(guard) - n;
  }
  GuardedArray(const GuardedArray&) = delete;
  GuardedArray& operator=(const GuardedArray&) = delete;
  ~GuardedArray() { munmap(region_, bytes_); }
  double* data() { return data_; }

 private:
  char* region_ = nullptr;
  std::size_t bytes_ = 0;
  double* data_ = nullptr;
};

// Indices that do not ascend: in each group of eight, particles from three
// below the group's first to ten above it, so that some groups span fewer
// than eight from their first and last but reach below the first.
std::vector<vt::Index> unsorted_index(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> offset(-3, 9), first(3, static_cast<int>(kParticles) - 11);
  std::vector<vt::Index> index;
  while (index.size() < 3 * kCapacity) {
    const int base = first(rng);
    index.push_back(base);
    for (int k = 1; k < 8; ++k) index.push_back(base + offset(rng));
    if (index.size() % 16 == 0) index.back() = base + 1;  // first and last close
  }
  return index;
}

template <std::size_t Members>
void expect_indexed_values(const std::vector<vt::Index>& index, std::uint64_t seed,
                           std::size_t& permuted, std::size_t& gathered) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> value(-1.0, 1.0);
  std::vector<std::unique_ptr<GuardedArray>> arrays;
  const double* values[Members];
  for (std::size_t m = 0; m < Members; ++m) {
    arrays.push_back(std::make_unique<GuardedArray>(kParticles));
    std::generate_n(arrays.back()->data(), kParticles, [&] { return value(rng); });
    values[m] = arrays.back()->data();
  }
  ASSERT_GT(index.size(), 2 * kCapacity);

  alignas(64) double out[Members][kCapacity];
  for (std::size_t first = 0; first + 1 < index.size(); first += 37)
    for (const std::size_t length : {std::size_t{1}, std::size_t{7}, std::size_t{8},
                                     std::size_t{9}, std::size_t{64}, std::size_t{131},
                                     kCapacity}) {
      const std::size_t last = std::min(index.size(), first + length);
      permuted += vt::gather_sorted(index.data(), first, last, kParticles, values, out);
      gathered += last - first;
      for (std::size_t m = 0; m < Members; ++m)
        for (std::size_t c = first; c < last; ++c) {
          const double expected = values[m][index[c]];
          ASSERT_EQ(std::memcmp(&out[m][c - first], &expected, sizeof expected), 0)
              << "member " << m << ", slot " << c << " of [" << first << ", " << last << ")";
        }
    }
}

}  // namespace

TEST(SortedGather, GivesTheIndexedValuesForEveryWindow) {
  std::size_t permuted = 0, gathered = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const std::vector<vt::Index> index = sorted_index(seed);
    expect_indexed_values<9>(index, seed, permuted, gathered);   // alike spheres
    expect_indexed_values<10>(index, seed, permuted, gathered);  // with the radii
  }
  if (vt::kSortedGatherPermutes) {
    EXPECT_GT(permuted, gathered / 2) << "the permuted loads were hardly used";
    EXPECT_LT(permuted, gathered) << "the scalar way was never taken";
  } else {
    EXPECT_EQ(permuted, 0u);
  }
}

// Correct for any index, not only an ascending one (slots built by hand).
TEST(SortedGather, GivesTheIndexedValuesForAnIndexThatDoesNotAscend) {
  std::size_t permuted = 0, gathered = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const std::vector<vt::Index> index = unsorted_index(seed);
    expect_indexed_values<9>(index, seed, permuted, gathered);
  }
  if (vt::kSortedGatherPermutes) {
    EXPECT_GT(permuted, 0u) << "no group within eight of its first";
  }
}
