// Writes small real checkpoints for the seed corpus of fuzz_checkpoint
// (fuzz/make_corpus.sh): the small test config with fewer spheres, saved
// after the first step, early and mid-compaction.
//   fuzz_make_checkpoints CONFIG OUT_DIR
#include <cstdio>
#include <filesystem>
#include <string>

#include "checkpoint/checkpoint.hpp"
#include "config/config.hpp"
#include "protocol/protocol.hpp"
#include "run/experiment.hpp"
#include "setup/specimen.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s CONFIG OUT_DIR\n", argv[0]);
    return 2;
  }
  const std::string out = argv[2];
  std::filesystem::create_directories(out);
  int written = 0;
  for (const int count : {8, 30}) {
    const vt::Config config = vt::load_config(
        argv[1], {"particles.count=" + std::to_string(count), "cell.size=0.1"});
    vt::Simulation sim = vt::build_simulation(config);
    vt::Protocol protocol(config, sim);
    for (const long steps : {1L, 50L, 400L}) {
      while (sim.step < steps) protocol.advance();
      const std::string path =
          out + "/n" + std::to_string(count) + "-step" + std::to_string(steps) + ".h5";
      vt::write_checkpoint(path, config, sim, protocol.state, vt::RunRecord{});
      ++written;
    }
  }
  std::printf("wrote %d checkpoints into %s\n", written, out.c_str());
  return 0;
}
