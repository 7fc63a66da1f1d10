// The time-series output: DIR/results.h5 with one group per table (`series`:
// a row per sample; `periods`: a row per vibration period), each a set of
// equal-length 1-D datasets, one per quantity, with `unit` and
// `description` attributes, and the resolved config stored as the root
// attribute `config`.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace vt {

struct SeriesColumn {
  std::string name;
  std::string unit;          // "1" for dimensionless
  std::string description;
  bool integer = false;      // stored as int64 (step, stage), else float64
};

// A table: the group of the file and its columns.
struct SeriesTable {
  std::string group;
  std::vector<SeriesColumn> columns;
};

// Appends rows in memory and writes them out in chunks, so that a run that
// stops early (blow-up, signal) keeps every sample up to its last flush.
// The file is valid HDF5 after every flush().
class SeriesFile {
 public:
  // Creates (truncates) `path`. `root_attributes` are string attributes on
  // the file's root group (e.g. config, code version).
  SeriesFile(const std::string& path, std::vector<SeriesTable> tables,
             const std::vector<std::pair<std::string, std::string>>& root_attributes);
  // One table, `series`.
  SeriesFile(const std::string& path, std::vector<SeriesColumn> columns,
             const std::vector<std::pair<std::string, std::string>>& root_attributes);
  // Reopens an existing file for appending after a restart: every column
  // of table k is cut back to its first keep_rows[k] rows (rows written
  // after the checkpoint being resumed from), so the tables continue
  // seamlessly. Throws if the file, a column, or enough rows are missing.
  struct Reopen {};
  SeriesFile(Reopen, const std::string& path, std::vector<SeriesTable> tables,
             const std::vector<std::int64_t>& keep_rows);
  SeriesFile(Reopen, const std::string& path, std::vector<SeriesColumn> columns,
             std::int64_t keep_rows);
  ~SeriesFile();
  SeriesFile(const SeriesFile&) = delete;
  SeriesFile& operator=(const SeriesFile&) = delete;

  // One value per column of table `table` (default: the first), in column
  // order. Integer columns must hold exact integers; a wrong row length or
  // a non-integral value throws std::invalid_argument. Flushes by itself
  // every 1024 rows of a table.
  void append(std::span<const double> row) { append(0, row); }
  void append(std::size_t table, std::span<const double> row);
  // Writes buffered rows to disk and flushes the HDF5 file.
  void flush();
  std::int64_t rows_written(std::size_t table = 0) const;
  const std::vector<SeriesColumn>& columns(std::size_t table = 0) const {
    return tables_[table].spec.columns;
  }

  // True after a flush threw, until one succeeds.
  bool flush_failed() const { return flush_failed_; }

 private:
  struct Storage;                 // the open file and its datasets (HDF5, private)
  struct Table {
    SeriesTable spec;
    std::vector<double> pending;  // row-major buffer of unflushed rows
    std::int64_t rows_on_disk = 0;
    std::int64_t pending_rows() const;
  };
  void write_pending(std::size_t table);
  std::string path_;              // for error messages
  std::vector<Table> tables_;
  std::unique_ptr<Storage> storage_;
  // Set while a flush has failed (and thrown to the caller, who reports
  // it): the destructor then retries without printing the error again.
  bool flush_failed_ = false;
};

// Reads one dataset of `series` (or of `group`) back as doubles (for tests
// and tools).
std::vector<double> read_series_column(const std::string& path, const std::string& name,
                                       const std::string& group = "series");
// Reads a string attribute of the root group.
std::string read_root_attribute(const std::string& path, const std::string& name);

}  // namespace vt
