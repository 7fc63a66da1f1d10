// The mutations of a real checkpoint that the robustness test feeds to the
// checkpoint reader (test_robustness.cpp): damaged files (truncated,
// bit-flipped, zeroed, junk) and forged ones resealed with a correct
// checksum (raw dataset values, the stored config, the header), reproducible
// from Rng's seed.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "checkpoint_forgery.hpp"
#include "config/config.hpp"
#include "config_mutations.hpp"  // kHugeNumbers, for a forged config

namespace vt_forgery {


struct CheckpointCase {
  std::string kind;
  std::string bytes;
  bool forged = false;  // carries a correct checksum
};

inline const std::vector<std::string> kHeaderForgeries = {
    "vibrotriax checkpoint\nformat 3\nchecksum {sum}\n",
    "vibrotriax checkpoint\nformat 1\nchecksum {sum}\n",  // the older format
    "vibrotriax checkpoint\nformat 999999999999\nchecksum {sum}\n",
    "vibrotriax checkpoint\nformat 99999999999999999999999\nchecksum {sum}\n",
    "vibrotriax checkpoint\nformat -1\nchecksum 0000000000000000\n",
    "vibrotriax checkpoint\nformat 0\nchecksum {sum}x\n",
    "vibrotriax checkpoint\nformat 2\nchecksum \n",
    "vibrotriax checkpoint\nformat 2\nchecksum {sum}{sum}{sum}\n",
    "vibrotriax checkpoint\nformat 2\nchecksum 12345\n",
    "vibrotriax checkpoint\nformat 2\n",
    "vibrotriax checkpoint\nformat one\nchecksum {sum}\n",
    "vibrotriax checkpoint\r\nformat 2\r\nchecksum {sum}\r\n",
    "vibrotriax checkpoint\n",
    "vibrotriax  checkpoint\nformat 2\nchecksum {sum}\n",
    "VIBROTRIAX CHECKPOINT\nformat 2\nchecksum {sum}\n",
    "",
    "\x89HDF\r\n\x1a\n",
    "vibrotriax checkpoint\nformat 2\nchecksum %s%s%s%n\n",
    "vibrotriax checkpoint\nformat 2\nchecksum {sum}\n" + std::string(480, 'A'),
};

inline std::string forged_header(Rng& rng, const std::string& bytes) {
  std::string header = rng.pick(kHeaderForgeries);
  char sum[32];
  std::snprintf(sum, sizeof sum, "%016llx",
                static_cast<unsigned long long>(
                    checkpoint_checksum(bytes.data() + kHeaderBytes, bytes.size() - kHeaderBytes)));
  for (auto at = header.find("{sum}"); at != std::string::npos; at = header.find("{sum}"))
    header.replace(at, 5, sum);
  header.resize(kHeaderBytes, rng.chance(80) ? '\0' : static_cast<char>(rng.next() & 0xff));
  return header;
}

inline CheckpointCase mutate_checkpoint(Rng& rng, const std::string& base,
                                        const std::vector<RawData>& raw, std::size_t config_offset,
                                        std::size_t config_bytes, int kind) {
  CheckpointCase c;
  c.bytes = base;
  const std::size_t size = base.size();
  switch (kind) {
    case 0: {
      c.kind = "truncated";
      const std::vector<std::size_t> edges = {0, 1, 21, 22, kHeaderBytes - 1, kHeaderBytes,
                                              kHeaderBytes + 1, size / 2, size - 8, size - 1};
      c.bytes.resize(rng.chance(20) ? std::min(rng.pick(edges), size) : rng.below(size));
      break;
    }
    case 1:
      c.kind = "header bit flips";
      flip_bits(rng, c.bytes, 0, rng.chance(70) ? 64 : kHeaderBytes, 1 + static_cast<int>(rng.below(3)));
      break;
    case 2:
      c.kind = "body bit flips";
      flip_bits(rng, c.bytes, kHeaderBytes, size, 1 + static_cast<int>(rng.below(3)));
      break;
    case 3: {
      c.kind = "zeroed range";
      const std::size_t at = rng.below(size);
      const std::size_t n = std::min(size - at, 1 + rng.below(rng.chance(50) ? 64 : 8192));
      std::fill_n(c.bytes.begin() + static_cast<std::ptrdiff_t>(at), n, '\0');
      break;
    }
    case 4: {
      c.kind = "junk range";
      const std::size_t at = rng.below(size);
      const std::size_t n = std::min(size - at, 1 + rng.below(4096));
      c.bytes.replace(at, n, random_bytes(rng, n));
      break;
    }
    case 5:
      c.kind = "junk file";
      c.bytes = random_bytes(rng, rng.below(size + size / 4));
      if (rng.chance(40)) c.bytes = "vibrotriax checkpoint\nformat 2\nchecksum " + c.bytes;
      break;
    case 6:
      c.kind = "appended";
      c.bytes += rng.chance(50) ? std::string(1 + rng.below(10000), '\0')
                                : random_bytes(rng, 1 + rng.below(10000));
      break;
    case 7:
      c.kind = "forged header";
      c.bytes.replace(0, kHeaderBytes, forged_header(rng, c.bytes));
      break;
    case 8: {
      // A correct checksum over changed values: only the consistency checks
      // (and HDF5's own) stand between these and the solver.
      c.kind = "forged: value bits";
      c.forged = true;
      const RawData& d = rng.pick(raw);
      flip_bits(rng, c.bytes, d.offset, d.offset + d.bytes, 1 + static_cast<int>(rng.below(4)));
      reseal(c.bytes);
      break;
    }
    case 9: {
      c.kind = "forged: extreme value";
      c.forged = true;
      const RawData& d = rng.pick(raw);
      const std::size_t at = d.offset + d.element * rng.below(d.bytes / d.element);
      if (d.integer) {
        const std::vector<std::int64_t> values = {-1, 0, 1, 5, 6, 255, 40, 41, 1 << 20,
                                                  std::numeric_limits<std::int32_t>::max(),
                                                  std::numeric_limits<std::int32_t>::min(),
                                                  std::numeric_limits<std::int64_t>::max(),
                                                  std::numeric_limits<std::int64_t>::min()};
        const std::int64_t v = rng.pick(values);
        if (d.element == 8) std::memcpy(c.bytes.data() + at, &v, 8);
        else if (d.element == 4) {
          const auto v32 = static_cast<std::int32_t>(v);
          std::memcpy(c.bytes.data() + at, &v32, 4);
        } else {
          c.bytes[at] = static_cast<char>(v);
        }
      } else {
        const std::vector<double> values = {std::numeric_limits<double>::quiet_NaN(),
                                            std::numeric_limits<double>::infinity(),
                                            -std::numeric_limits<double>::infinity(), 0.0, -0.0,
                                            1e308, -1e308, 4.9e-324, -1.0};
        const double v = rng.pick(values);
        std::memcpy(c.bytes.data() + at, &v, 8);
      }
      reseal(c.bytes);
      break;
    }
    case 10: {
      c.kind = "forged: config text";
      c.forged = true;
      if (config_bytes > 0) {
        const std::size_t at = config_offset + rng.below(config_bytes);
        if (rng.chance(50)) {
          flip_bits(rng, c.bytes, at, std::min(at + 16, config_offset + config_bytes), 1);
        } else {
          const std::string junk = rng.pick(kHugeNumbers);
          c.bytes.replace(at, std::min(junk.size(), config_offset + config_bytes - at), junk, 0,
                          std::min(junk.size(), config_offset + config_bytes - at));
        }
      }
      reseal(c.bytes);
      break;
    }
    default: {
      c.kind = "forged: zeroed values";
      c.forged = true;
      const RawData& d = rng.pick(raw);
      const std::size_t n = std::max<std::size_t>(1, rng.below(d.bytes));
      const std::size_t at = d.offset + rng.below(d.bytes - n + 1);
      std::fill_n(c.bytes.begin() + static_cast<std::ptrdiff_t>(at), n, '\0');
      reseal(c.bytes);
    }
  }
  return c;
}

}  // namespace vt_forgery
