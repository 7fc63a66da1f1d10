// What reading a checkpoint costs, in this process and through the
// sandboxed reader (src/checkpoint/checkpoint_sandbox.hpp); perf/README.md.
//   vibrotriax_read_cost write-lattice SIDE OUT.h5   a checkpoint of the SIDE^3 lattice
//   vibrotriax_read_cost read FILE [READER] [REPS]   REPS reads (default 5), in this
//       process or, with READER (build/vibrotriax), through its sandbox
// Prints each read's wall time, then the peak resident memory of this
// process and of the largest reader child (getrusage).
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "checkpoint/checkpoint.hpp"
#include "config/config.hpp"
#include "protocol/protocol.hpp"
#include "setup/lattice_pack.hpp"

namespace {

int write_lattice(int side, const std::string& out) {
  vt::Config config;
  config.particles.count = static_cast<std::int64_t>(side) * side * side;
  // Large enough for the config to be valid (a random cloud of that many
  // spheres fills at most 0.3 of it); the lattice's walls stand where it puts them.
  const double sphere = 4.0 / 3.0 * 3.14159265358979 * std::pow(config.particles.radius, 3);
  config.cell.size = std::cbrt(static_cast<double>(config.particles.count) * sphere / 0.25);
  vt::Simulation sim = vt::lattice_pack(side, config);
  sim.advance_one_step();  // the neighbour lists and the contacts
  vt::ProtocolState protocol;
  protocol.stage = vt::Stage::Shear;
  vt::write_checkpoint(out, config, sim, protocol, vt::RunRecord{});
  std::printf("wrote %s: %lld particles, %zu pair slots\n", out.c_str(),
              static_cast<long long>(config.particles.count), sim.pairs.size());
  return 0;
}

double peak_mib(int who) {
  rusage usage{};
  getrusage(who, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

int read(const std::string& file, const std::string& reader, int reps) {
  if (!reader.empty()) vt::use_checkpoint_reader(reader);
  std::vector<double> seconds;
  for (int r = 0; r < reps; ++r) {
    const auto start = std::chrono::steady_clock::now();
    const vt::Checkpoint c = vt::read_checkpoint(file);
    seconds.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    std::printf("read %d: %.4f s (%zu particles)\n", r, seconds.back(), c.sim.particles.size());
  }
  std::sort(seconds.begin(), seconds.end());
  std::printf("%s: min %.4f s, median %.4f s; peak RSS %.1f MiB, reader child %.1f MiB\n",
              reader.empty() ? "in-process" : "sandboxed", seconds.front(),
              seconds[seconds.size() / 2], peak_mib(RUSAGE_SELF), peak_mib(RUSAGE_CHILDREN));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.size() == 3 && args[0] == "write-lattice") return write_lattice(std::stoi(args[1]), args[2]);
  if (args.size() >= 2 && args[0] == "read")
    return read(args[1], args.size() > 2 && args[2] != "-" ? args[2] : "",
                args.size() > 3 ? std::stoi(args[3]) : 5);
  std::fprintf(stderr, "usage: %s write-lattice SIDE OUT.h5 | read FILE [READER|-] [REPS]\n", argv[0]);
  return 2;
}
