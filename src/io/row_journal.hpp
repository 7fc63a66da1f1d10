// The rows of a run's tables (results.h5's `series` and `periods`) in an
// append-only file of checksummed records, DIR/results.journal, made
// durable (fdatasync) before each checkpoint is written. It is the copy a
// resumed run rebuilds results.h5 from, whatever a kill, a full disk or a
// torn write did to that file (HDF5 1.10 files are not crash-consistent,
// and keep no checksum of raw data): every row up to the checkpoint is in
// the journal, each record's checksum says whether it is intact, and a
// damaged tail is only rows after the checkpoint.
//
// The file: the line "vibrotriax row journal 1\n", a header (the tables'
// widths and the run's config as TOML, checksummed), then records of
// `u32 table, u64 rows, rows x width float64, u64 checksum`, little-endian.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vt {

class RowJournal {
 public:
  // Creates (replaces, through a temporary renamed into place) the journal
  // of a run with these tables' widths and config, holding `rows` already
  // (row-major per table; empty for a fresh run).
  RowJournal(const std::string& path, const std::vector<std::size_t>& widths,
             const std::string& config_toml, const std::vector<std::vector<double>>& rows = {});
  ~RowJournal();
  RowJournal(const RowJournal&) = delete;
  RowJournal& operator=(const RowJournal&) = delete;

  // One row of table k, buffered; written out as a record every 1024 rows.
  void append(std::size_t table, std::span<const double> row);
  // Writes the buffered rows and waits until the file is on the disk.
  // Throws std::runtime_error naming the file (a full disk, say).
  void sync();
  // True after a write threw, until one succeeds.
  bool failed() const { return failed_; }

  // What a journal holds: its config, and the rows of its intact records.
  struct Contents {
    std::string config_toml;
    std::vector<std::vector<double>> rows;  // row-major per table
    std::string damage;  // empty, or where and why reading stopped (a torn or damaged record)
  };
  // How much of the file `read` takes: all of it, or the header alone (the
  // config, without reading a single row).
  enum class Part { everything, header };
  // Throws std::runtime_error when the file is not a journal of tables of
  // these widths, or its header is damaged.
  static Contents read(const std::string& path, const std::vector<std::size_t>& widths,
                       Part part = Part::everything);

 private:
  void write_record(std::size_t table);
  std::string path_;
  int fd_ = -1;
  std::vector<std::size_t> widths_;
  std::vector<std::vector<double>> pending_;
  bool failed_ = false;
};

}  // namespace vt
