// A resumed run keeps the columns it began with (run/detail/run_outputs.hpp):
// journals and results files written with the layout of a version before
// the field's variables, for each config's layout (rolling resistance, a
// periodic cell), continue without them; this version's continue with
// them; and the config is read back from either.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "files.hpp"
#include "io/row_journal.hpp"
#include "io/series_file.hpp"
#include "run/detail/observation.hpp"
#include "run/detail/run_outputs.hpp"

namespace {

namespace fs = std::filesystem;

std::vector<std::size_t> widths(const vt::TableLayout& layout) {
  return {vt::series_columns(layout).size(), vt::period_columns(layout).size()};
}

}  // namespace

TEST(TableLayout, AJournalOfAnOlderVersionContinuesWithItsOwnColumns) {
  for (const bool rolling : {false, true})
    for (const bool periodic : {false, true})
      for (const bool field : {false, true}) {
        SCOPED_TRACE(testing::Message() << "rolling " << rolling << ", periodic " << periodic
                                        << ", field " << field);
        const vt_test::ScratchDir dir;
        const vt::TableLayout written{rolling, periodic, field};
        { vt::RowJournal journal((dir.path() / "results.journal").string(), widths(written), "x = 1\n"); }
        const vt::TableLayout now{rolling, periodic, true};
        const vt::TableLayout continued = vt::continued_layout(dir.path().string(), now);
        EXPECT_EQ(continued.field, field);
        EXPECT_EQ(continued.rolling, rolling);
        EXPECT_EQ(continued.periodic, periodic);
        EXPECT_EQ(vt::stored_run_config(dir.path().string()), "x = 1\n");
      }
}

TEST(TableLayout, AResultsFileFromBeforeTheJournalContinuesWithItsOwnColumns) {
  for (const bool field : {false, true}) {
    SCOPED_TRACE(field);
    const vt_test::ScratchDir dir;
    const vt::TableLayout written{false, false, field};
    {
      vt::SeriesFile file((dir.path() / "results.h5").string(),
                          {{"series", vt::series_columns(written)},
                           {"periods", vt::period_columns(written)}},
                          {{"config", "x = 1\n"}});
      file.flush();
    }
    EXPECT_EQ(vt::continued_layout(dir.path().string(), {false, false, true}).field, field);
  }
}
