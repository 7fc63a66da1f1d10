// Reading per-particle values through a sorted index: the pair slots' "a"
// ends (contacts.hpp). Each particle's slots as "a" are consecutive, about
// three of them, so eight consecutive slots name a few neighbouring
// particles. With AVX-512, one contiguous load of eight particles' values
// and an in-register permutation (vpermpd) then stand for eight scattered
// loads and the inserts that assemble them into a vector: the pair loop,
// issue-bound on those loads, is 13 % faster on the 10^3 lattice and the
// whole step 8 %, on the reference specimen too (Zen 5). Without AVX-512 (F, VL)
// there is no such permutation of doubles, and copying the values out one
// by one costs more than the scattered loads save (4 % slower), so the pair
// loop keeps its direct loads (kSortedGatherPermutes).
#pragma once

#include <cstddef>

#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
#endif

#include "engine/contacts.hpp"

namespace vt {

#if defined(__AVX512F__) && defined(__AVX512VL__)
constexpr bool kSortedGatherPermutes = true;
#else
constexpr bool kSortedGatherPermutes = false;
#endif

// Internal linkage, as in pair_loop.hpp: the two builds of the pair
// loop are compiled with different flags, and each keeps its own copy.
namespace {

// out[m][c - first] = values[m][index[c]] for the slots c in [first, last)
// (at most Capacity of them) and the first Members arrays of `values`,
// each of `size` elements, which index[] stays below; `out` is 64-byte
// aligned (its rows are stored as whole vectors). Correct for any index,
// fast for an ascending one: eight slots whose particles all lie in the
// eight from the first one's are read by permuted loads, others by scalar
// loads (where they span more, at the end of the arrays, in the last
// incomplete vector, or where the index does not ascend, as in slots built
// by hand). Returns how many slots took permuted loads, so that tests can
// see both ways taken.
template <std::size_t Members, std::size_t Capacity>
std::size_t gather_sorted(const Index* __restrict index, std::size_t first, std::size_t last,
                          std::size_t size, const double* const* values,
                          double (&out)[Members][Capacity]) {
  std::size_t c = first, permuted = 0;
#if defined(__AVX512F__) && defined(__AVX512VL__)
  for (; c + 8 <= last; c += 8) {
    const std::size_t base = as_size(index[c]);
    // Each slot's particle as a lane of the eight loaded from `base`, if all
    // are among them (an unsigned compare: below base wraps around).
    const __m256i slots = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(index + c));
    const __m256i offset = _mm256_sub_epi32(slots, _mm256_set1_epi32(index[c]));
    if (_mm256_cmplt_epu32_mask(offset, _mm256_set1_epi32(8)) == 0xFF && base + 8 <= size) {
      // (The zero-masked forms with all lanes kept: GCC 12 warns of the
      // plain ones' undefined source, PR 105593.)
      const __m512i lane = _mm512_maskz_cvtepi32_epi64(0xFF, offset);
      for (std::size_t m = 0; m < Members; ++m)
        _mm512_store_pd(out[m] + (c - first),
                         _mm512_maskz_permutexvar_pd(0xFF, lane, _mm512_loadu_pd(values[m] + base)));
      permuted += 8;
    } else {
      for (std::size_t k = c; k < c + 8; ++k)
        for (std::size_t m = 0; m < Members; ++m) out[m][k - first] = values[m][index[k]];
    }
  }
#endif
  for (; c < last; ++c)
    for (std::size_t m = 0; m < Members; ++m) out[m][c - first] = values[m][index[c]];
  return permuted;
}

}  // namespace

}  // namespace vt
