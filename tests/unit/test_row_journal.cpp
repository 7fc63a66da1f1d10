// The row journal (row_journal.hpp) on its own: what it writes reads back
// bit for bit, a torn or damaged record ends the rows there and says where,
// a damaged header or other widths are refused, and the config alone is
// read without the rows.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "files.hpp"
#include "io/row_journal.hpp"

namespace {

using vt_test::write_file;

namespace fs = std::filesystem;

using vt_test::ScratchDir;

const std::vector<std::size_t> kWidths{3, 2};
const std::string kConfig = "[particles]\ncount = 200\n";

// 2500 rows of table 0 (three records: 1024, 1024, 452) and 5 of table 1.
std::string write_journal(const fs::path& path) {
  vt::RowJournal journal(path.string(), kWidths, kConfig);
  for (int r = 0; r < 2500; ++r) {
    const double row[] = {r + 0.1, -r * 1e-300, 1.0 / (r + 1)};
    journal.append(0, row);
    if (r % 500 == 0) {
      const double other[] = {static_cast<double>(r), 0.5};
      journal.append(1, other);
    }
  }
  journal.sync();
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(RowJournal, ReadsBackEveryRowBitForBit) {
  const ScratchDir s;
  write_journal(s.path() / "j");
  const vt::RowJournal::Contents c = vt::RowJournal::read((s.path() / "j").string(), kWidths);
  EXPECT_EQ(c.config_toml, kConfig);
  EXPECT_TRUE(c.damage.empty()) << c.damage;
  ASSERT_EQ(c.rows[0].size(), 2500u * 3);
  ASSERT_EQ(c.rows[1].size(), 5u * 2);
  for (int r = 0; r < 2500; ++r) {
    EXPECT_EQ(c.rows[0][3 * r], r + 0.1);
    EXPECT_EQ(c.rows[0][3 * r + 1], -r * 1e-300);
    EXPECT_EQ(c.rows[0][3 * r + 2], 1.0 / (r + 1));
  }
  EXPECT_EQ(c.rows[1][8], 2000.0);
  // The header alone: the config, no rows.
  const vt::RowJournal::Contents header =
      vt::RowJournal::read((s.path() / "j").string(), kWidths, vt::RowJournal::Part::header);
  EXPECT_EQ(header.config_toml, kConfig);
  EXPECT_TRUE(header.rows.empty());
}

TEST(RowJournal, ADamagedOrTornRecordEndsTheRowsThere) {
  const ScratchDir s;
  const std::string bytes = write_journal(s.path() / "j");
  const std::size_t header = 25 + 4 + 8 + 8 + 8 + kConfig.size();  // magic, widths, config, sum
  const std::size_t record = 4 + 8 + 1024 * 3 * 8 + 8;
  // One bit of the second record's payload flipped: the first record stays.
  std::string flipped = bytes;
  flipped[header + record + 100] ^= 0x10;
  write_file(s.path() / "flipped", flipped);
  const auto a = vt::RowJournal::read((s.path() / "flipped").string(), kWidths);
  EXPECT_EQ(a.rows[0].size(), 1024u * 3);
  EXPECT_NE(a.damage.find("wrong checksum at byte " + std::to_string(header + record)),
            std::string::npos) << a.damage;
  // Cut in the middle of the second record (a torn write).
  write_file(s.path() / "torn", bytes.substr(0, header + record + record / 2));
  const auto b = vt::RowJournal::read((s.path() / "torn").string(), kWidths);
  EXPECT_EQ(b.rows[0].size(), 1024u * 3);
  EXPECT_NE(b.damage.find("torn or damaged record"), std::string::npos) << b.damage;
}

TEST(RowJournal, ADamagedHeaderOrOtherWidthsAreRefused) {
  const ScratchDir s;
  const std::string bytes = write_journal(s.path() / "j");
  std::string damaged = bytes;
  damaged[25 + 4 + 8 + 8 + 3] ^= 0x01;  // a byte of the config
  write_file(s.path() / "header", damaged);
  EXPECT_THROW(vt::RowJournal::read((s.path() / "header").string(), kWidths), std::runtime_error);
  EXPECT_THROW(vt::RowJournal::read((s.path() / "j").string(), {3, 3}), std::runtime_error);
  write_file(s.path() / "other", "not a journal at all");
  EXPECT_THROW(vt::RowJournal::read((s.path() / "other").string(), kWidths), std::runtime_error);
  write_file(s.path() / "short", bytes.substr(0, 40));
  EXPECT_THROW(vt::RowJournal::read((s.path() / "short").string(), kWidths), std::runtime_error);
}

}  // namespace
