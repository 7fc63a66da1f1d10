#include "io/row_journal.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

#include "base/test_hooks.hpp"
#include "io/checksum.hpp"

namespace vt {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[] = "vibrotriax row journal 1\n";
constexpr std::size_t kMagicBytes = sizeof kMagic - 1;
// As SeriesFile: few enough rows that a record is small, enough to amortise.
constexpr std::size_t kRecordRows = 1024;
// A record claiming more is damage, not data (a run of 10^8 rows is absurd).
constexpr std::uint64_t kMaxRecordRows = std::uint64_t{1} << 24;

// Little-endian bytes of the record fields (every machine we build on).
template <class T> void put(std::string& out, T value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof value);
}

void write_all(int fd, const std::string& bytes, const std::string& path) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0)
      throw std::runtime_error(fmt::format("{}: cannot write the row journal: {}", path,
                                           std::strerror(errno)));
    done += static_cast<std::size_t>(n);
  }
}

std::string header_bytes(const std::vector<std::size_t>& widths, const std::string& config) {
  std::string body;
  put(body, static_cast<std::uint32_t>(widths.size()));
  for (const std::size_t w : widths) put(body, static_cast<std::uint32_t>(w));
  put(body, static_cast<std::uint64_t>(config.size()));
  body += config;
  Checksum sum;
  sum.add(body.data(), body.size());
  put(body, sum.value());
  return std::string(kMagic, kMagicBytes) + body;
}

std::string record_bytes(std::size_t table, std::span<const double> values, std::size_t width) {
  std::string record;
  put(record, static_cast<std::uint32_t>(table));
  put(record, static_cast<std::uint64_t>(values.size() / width));
  record.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(double));
  Checksum sum;
  sum.add(record.data(), record.size());
  put(record, sum.value());
  return record;
}

// Reads a file's bytes in order; `take` fails when too few are left.
class Cursor {
 public:
  explicit Cursor(const std::string& path) : in_(path, std::ios::binary) {
    if (in_) size_ = static_cast<std::uint64_t>(fs::file_size(path));
  }
  bool is_open() const { return static_cast<bool>(in_); }
  bool take(void* out, std::uint64_t n) {
    if (left() < n) return false;
    in_.read(static_cast<char*>(out), static_cast<std::streamsize>(n));
    at_ += n;
    return static_cast<bool>(in_);
  }
  std::uint64_t at() const { return at_; }
  std::uint64_t left() const { return size_ - at_; }

 private:
  std::ifstream in_;
  std::uint64_t size_ = 0, at_ = 0;
};

}  // namespace

RowJournal::RowJournal(const std::string& path, const std::vector<std::size_t>& widths,
                       const std::string& config_toml,
                       const std::vector<std::vector<double>>& rows)
    : path_(path), widths_(widths), pending_(widths.size()) {
  const std::string temporary = path + ".tmp";
  fd_ = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw std::runtime_error(fmt::format("{}: cannot create the row journal: {}", temporary,
                                         std::strerror(errno)));
  try {
    write_all(fd_, header_bytes(widths, config_toml), path_);
    for (std::size_t k = 0; k < rows.size() && k < widths.size(); ++k)
      for (std::size_t first = 0; first < rows[k].size(); first += kRecordRows * widths[k]) {
        const std::size_t n = std::min(kRecordRows * widths[k], rows[k].size() - first);
        write_all(fd_, record_bytes(k, std::span(rows[k]).subspan(first, n), widths[k]), path_);
      }
    if (::fdatasync(fd_) != 0 || ::rename(temporary.c_str(), path.c_str()) != 0)
      throw std::runtime_error(fmt::format("{}: cannot write the row journal: {}", path,
                                           std::strerror(errno)));
  } catch (...) {
    ::close(fd_);
    ::unlink(temporary.c_str());
    throw;
  }
}

RowJournal::~RowJournal() {
  try {
    for (std::size_t k = 0; k < pending_.size(); ++k) write_record(k);
  } catch (const std::exception&) {
    // rows after the last checkpoint: a resumed run recomputes them
  }
  ::close(fd_);
}

void RowJournal::write_record(std::size_t table) {
  if (pending_[table].empty()) return;
  failed_ = true;  // until the record is written
  const std::string record = record_bytes(table, pending_[table], widths_[table]);
  delay_write_for_tests();
  write_all(fd_, record.substr(0, record.size() / 2), path_);
  delay_write_for_tests();
  write_all(fd_, record.substr(record.size() / 2), path_);
  pending_[table].clear();
  failed_ = false;
}

void RowJournal::append(std::size_t table, std::span<const double> row) {
  std::vector<double>& pending = pending_.at(table);
  pending.insert(pending.end(), row.begin(), row.end());
  if (pending.size() >= kRecordRows * widths_[table]) write_record(table);
}

void RowJournal::sync() {
  for (std::size_t k = 0; k < pending_.size(); ++k) write_record(k);
  if (::fdatasync(fd_) != 0) {
    failed_ = true;
    throw std::runtime_error(fmt::format("{}: cannot write the row journal to the disk: {}",
                                         path_, std::strerror(errno)));
  }
}

RowJournal::Contents RowJournal::read(const std::string& path,
                                      const std::vector<std::size_t>& widths, Part part) {
  Cursor c(path);
  if (!c.is_open()) throw std::runtime_error(fmt::format("{}: cannot open the row journal", path));
  char magic[kMagicBytes];
  if (!c.take(magic, kMagicBytes) || std::memcmp(magic, kMagic, kMagicBytes) != 0)
    throw std::runtime_error(fmt::format("{}: not a vibrotriax row journal", path));
  // The header, checked against the bytes it would be written as.
  std::uint32_t tables = 0;
  std::uint64_t config_bytes = 0, stored_sum = 0;
  bool ok = c.take(&tables, 4) && tables == widths.size();
  for (std::uint32_t k = 0; ok && k < tables; ++k) {
    std::uint32_t width = 0;
    ok = c.take(&width, 4) && width == widths[k];
  }
  Contents contents;
  ok = ok && c.take(&config_bytes, 8) && config_bytes <= c.left() &&
       c.left() - config_bytes >= 8;
  if (ok) {
    contents.config_toml.resize(config_bytes);
    ok = c.take(contents.config_toml.data(), config_bytes) && c.take(&stored_sum, 8);
  }
  const std::string header = header_bytes(widths, contents.config_toml);
  if (!ok || std::memcmp(header.data() + header.size() - 8, &stored_sum, 8) != 0)
    throw std::runtime_error(fmt::format(
        "{}: the row journal's header is damaged, or it belongs to tables of other widths", path));
  if (part == Part::header) return contents;

  contents.rows.resize(widths.size());
  while (c.left() > 0) {
    const std::uint64_t start = c.at();
    std::uint32_t table = 0;
    std::uint64_t rows = 0, record_sum = 0;
    if (!c.take(&table, 4) || !c.take(&rows, 8) || table >= widths.size() || rows == 0 ||
        rows > kMaxRecordRows || rows * widths[table] * 8 + 8 > c.left()) {
      contents.damage = fmt::format("a torn or damaged record at byte {}", start);
      break;
    }
    std::vector<double> values(rows * widths[table]);
    c.take(values.data(), values.size() * 8);
    c.take(&record_sum, 8);
    const std::string record = record_bytes(table, values, widths[table]);
    if (std::memcmp(record.data() + record.size() - 8, &record_sum, 8) != 0) {
      contents.damage = fmt::format("a record with a wrong checksum at byte {}", start);
      break;
    }
    contents.rows[table].insert(contents.rows[table].end(), values.begin(), values.end());
  }
  return contents;
}

}  // namespace vt
