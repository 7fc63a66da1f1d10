#include "io/atomic_file.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace vt {

namespace {

// errno after a failed call; EIO in case the call did not set it, so that a
// failure can never read as success.
int last_error() { return errno != 0 ? errno : EIO; }

[[noreturn]] void fail(const std::string& path, const std::string& operation, int error) {
  throw std::runtime_error(path + ": " + operation + " (" + std::strerror(error) + ")");
}

}  // namespace

void write_file_atomically(const std::string& path, const std::string& content) {
  const std::string temporary = path + ".tmp";
  std::FILE* file = std::fopen(temporary.c_str(), "wb");
  if (file == nullptr) fail(temporary, "cannot create file", last_error());
  // fsync before rename: otherwise a crash can leave the new name pointing
  // at a file whose data never reached the disk.
  int error = 0;
  if (std::fwrite(content.data(), 1, content.size(), file) != content.size() ||
      std::fflush(file) != 0 || fsync(fileno(file)) != 0)
    error = last_error();
  if (std::fclose(file) != 0 && error == 0) error = last_error();
  if (error != 0) {
    std::remove(temporary.c_str());
    fail(temporary, "cannot write file", error);
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    error = last_error();
    std::remove(temporary.c_str());
    fail(path, "cannot rename " + temporary + " over it", error);
  }
}

}  // namespace vt
