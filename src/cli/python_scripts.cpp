#include "cli/python_scripts.hpp"

#include <cstdlib>
#include <filesystem>
#include <vector>

#include <fmt/format.h>

namespace vt::cli {

namespace fs = std::filesystem;

std::string find_project_file(const std::string& relative) {
  std::error_code ec;
  const fs::path exe_dir = fs::read_symlink("/proc/self/exe", ec).parent_path();
  const fs::path source_dir = fs::path(__FILE__).parent_path().parent_path().parent_path();
  const fs::path file(relative);
  for (const fs::path& candidate :
       {exe_dir / ".." / file, exe_dir / ".." / "share" / "vibrotriax" / file.filename(),
        source_dir / file})
    if (fs::is_regular_file(candidate, ec)) return candidate.lexically_normal().string();
  return "";
}

std::string find_script(const std::string& name) {
  if (const char* dir = std::getenv("VIBROTRIAX_SCRIPTS_DIR")) return (fs::path(dir) / name).string();
  return find_project_file("scripts/" + name);
}

std::string find_python() {
  for (const char* python : {"/usr/bin/python3", "python3"}) {
    const std::string probe =
        fmt::format("{} -c 'import matplotlib, h5py, numpy' >/dev/null 2>&1", python);
    if (std::system(probe.c_str()) == 0) return python;
  }
  return "";
}

std::string python_missing_message() {
  return "no python3 with matplotlib, h5py and numpy (tried /usr/bin/python3 and python3 on "
         "PATH). Install them: on Debian/Ubuntu `apt-get install python3 python3-matplotlib "
         "python3-h5py python3-numpy` (or scripts/install-deps.sh), elsewhere `python3 -m pip "
         "install matplotlib h5py numpy`";
}

}  // namespace vt::cli
