// The initial packing: the random cloud and the CSV reader.
#include "base/limits.hpp"
#include "setup/packing.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

// A fresh directory per test, removed afterwards.
class PackingDir {
 public:
  PackingDir() {
    const auto* test = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::path(::testing::TempDir()) /
            ("vt_packing_" + std::string(test->name()) + "_" + std::to_string(getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~PackingDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  PackingDir(const PackingDir&) = delete;
  PackingDir& operator=(const PackingDir&) = delete;
  // Writes `text` to a file in the directory and returns its path.
  std::string write(const std::string& name, const std::string& text) const {
    const std::string path = (path_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

 private:
  fs::path path_;
};

// The message of the std::runtime_error `f` throws ("" and a test failure
// when it throws nothing).
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  } catch (...) {
    ADD_FAILURE() << "threw something other than std::runtime_error";
    return "";
  }
  ADD_FAILURE() << "did not throw";
  return "";
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// ---------------------------------------------------------------------------
// random_cloud

TEST(Packing, RandomCloudPlacesNonOverlappingSpheresInsideTheCube) {
  const std::int64_t count = 300;
  const double radius = 0.01, size = 0.2;  // solid fraction 0.157
  const std::vector<vt::Sphere> cloud = vt::random_cloud(count, radius, size, 7);
  ASSERT_EQ(static_cast<std::int64_t>(cloud.size()), count);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    SCOPED_TRACE("sphere " + std::to_string(i));
    EXPECT_EQ(cloud[i].radius, radius);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(cloud[i].position[k] - radius, 0.0);
      EXPECT_LE(cloud[i].position[k] + radius, size);
    }
    for (std::size_t j = 0; j < i; ++j)
      ASSERT_GE((cloud[i].position - cloud[j].position).norm(), 2.0 * radius)
          << "spheres " << j << " and " << i << " overlap";
  }
}

TEST(Packing, RandomCloudIsReproducibleFromTheSeed) {
  const auto a = vt::random_cloud(200, 0.01, 0.17, 1);
  const auto b = vt::random_cloud(200, 0.01, 0.17, 1);
  const auto c = vt::random_cloud(200, 0.01, 0.17, 2);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), c.size());
  std::size_t different = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(a[i].position[k], b[i].position[k]) << i;
    if (a[i].position != c[i].position) ++different;
  }
  EXPECT_GT(different, a.size() / 2) << "another seed should give another cloud";
}

TEST(Packing, RandomCloudFillsASmallRequestExactly) {
  const auto one = vt::random_cloud(1, 0.05, 0.1, 3);  // the sphere just fits
  ASSERT_EQ(one.size(), 1u);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(one[0].position[k], 0.05, 1e-15);
}

TEST(Packing, RandomCloudTooDenseThrowsAClearMessage) {
  // 400 spheres would fill 0.34 of the cube, beyond what random insertion reaches.
  const std::string dense = error_of([] { vt::random_cloud(400, 0.01, 0.17, 1); });
  EXPECT_TRUE(contains(dense, "400")) << dense;
  EXPECT_TRUE(contains(dense, "particles.count") || contains(dense, "cell.size")) << dense;
  // More volume than the cube holds.
  const std::string impossible = error_of([] { vt::random_cloud(50, 0.01, 0.05, 1); });
  EXPECT_TRUE(contains(impossible, "50")) << impossible;
}

TEST(Packing, RandomCloudSphereLargerThanTheCubeThrows) {
  // A sphere wider than the cube cannot be placed: random_cloud says so
  // itself (validate() guards only the config path), rather than return a
  // centre r + (size - 2 r) u that leaves the sphere sticking out.
  const std::string too_big = error_of([] { vt::random_cloud(1, 0.1, 0.1, 1); });
  EXPECT_FALSE(too_big.empty());
}

// Counts past the memory limit are refused before anything is allocated
// (1000 * count attempts overflowed int64 for the largest ones).
TEST(Packing, RandomCloudRefusesCountsAboveTheLimit) {
  for (const std::int64_t count : {vt::kMaxParticles + 1, std::numeric_limits<std::int64_t>::max()}) {
    const std::string message = error_of([count] { vt::random_cloud(count, 1e-6, 1.0, 1); });
    EXPECT_TRUE(contains(message, std::to_string(count))) << message;
    EXPECT_TRUE(contains(message, "particles.count")) << message;
  }
}

// A cube 5 x 10^11 diameters wide: the hash grid's cell count (once an
// overflowing float-to-int conversion) is capped, and the spheres are still
// placed inside the cube without overlaps.
TEST(Packing, RandomCloudOfTinySpheresInAHugeCube) {
  const double radius = 1e-12, size = 1.0;
  const auto cloud = vt::random_cloud(50, radius, size, 5);
  ASSERT_EQ(cloud.size(), 50u);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(cloud[i].position[k] - radius, 0.0);
      EXPECT_LE(cloud[i].position[k] + radius, size);
    }
    for (std::size_t j = 0; j < i; ++j)
      EXPECT_GE((cloud[i].position - cloud[j].position).norm(), 2.0 * radius);
  }
}

// ---------------------------------------------------------------------------
// read_packing_csv

TEST(Packing, CsvReadsRowsWithHeaderCommentsAndBlankLines) {
  const PackingDir dir;
  const std::string path = dir.write("pack.csv",
                                     "x,y,z,r\n"
                                     "# generated for the test\n"
                                     "0.05,0.06,0.07,0.01\n"
                                     "\n"
                                     "   # an indented comment\n"
                                     " 0.1 , 0.11 ,0.12, 0.02 \n"
                                     "1.5e-2,2.5e-2,3.5e-2,1e-2\r\n");
  const std::vector<vt::Sphere> spheres = vt::read_packing_csv(path, 0.2);
  ASSERT_EQ(spheres.size(), 3u);
  EXPECT_EQ(spheres[0].position, Eigen::Vector3d(0.05, 0.06, 0.07));
  EXPECT_EQ(spheres[0].radius, 0.01);
  EXPECT_EQ(spheres[1].position, Eigen::Vector3d(0.1, 0.11, 0.12));
  EXPECT_EQ(spheres[1].radius, 0.02);
  EXPECT_EQ(spheres[2].position, Eigen::Vector3d(0.015, 0.025, 0.035));
  EXPECT_EQ(spheres[2].radius, 0.01);
}

TEST(Packing, CsvWithoutHeaderReadsEveryRow) {
  const PackingDir dir;
  const std::string path = dir.write("pack.csv", "0.05,0.05,0.05,0.01\n0.1,0.1,0.1,0.01\n");
  EXPECT_EQ(vt::read_packing_csv(path, 0.2).size(), 2u);
}

TEST(Packing, CsvAcceptsSpheresTouchingTheCellFaces) {
  const PackingDir dir;
  const std::string path = dir.write("pack.csv", "0.01,0.01,0.01,0.01\n0.19,0.19,0.19,0.01\n");
  EXPECT_EQ(vt::read_packing_csv(path, 0.2).size(), 2u);
}

TEST(Packing, CsvRejectsAMalformedRowNamingFileAndLine) {
  const PackingDir dir;
  for (const std::string row :
       {"0.1,0.1,abc,0.01", "0.1,0.1,0.01", "0.1,0.1,0.1,0.01,0.5", "0.1,0.1,0.1,0.01x",
        "0.1;0.1;0.1;0.01", "0.1,,0.1,0.01"}) {
    SCOPED_TRACE(row);
    const std::string path = dir.write("bad.csv", "x,y,z,r\n0.05,0.05,0.05,0.01\n" + row + "\n");
    const std::string message = error_of([&] { vt::read_packing_csv(path, 0.2); });
    EXPECT_TRUE(contains(message, path + ":3:")) << message;
  }
}

TEST(Packing, CsvRejectsANonPositiveRadius) {
  const PackingDir dir;
  for (const std::string radius : {"0", "-0.01", "0.0"}) {
    SCOPED_TRACE(radius);
    const std::string path =
        dir.write("neg.csv", "# comment\n0.05,0.05,0.05,0.01\n0.1,0.1,0.1," + radius + "\n");
    const std::string message = error_of([&] { vt::read_packing_csv(path, 0.2); });
    EXPECT_TRUE(contains(message, path + ":3:")) << message;
    EXPECT_TRUE(contains(message, "radius")) << message;
  }
}

TEST(Packing, CsvRejectsASphereOutsideTheCell) {
  const PackingDir dir;
  for (const std::string row : {"0.005,0.1,0.1,0.01", "0.1,0.195,0.1,0.01", "0.1,0.1,0.3,0.01",
                                 "-0.1,0.1,0.1,0.01", "nan,0.1,0.1,0.01"}) {
    SCOPED_TRACE(row);
    const std::string path = dir.write("out.csv", "x,y,z,r\n0.05,0.05,0.05,0.01\n" + row + "\n");
    const std::string message = error_of([&] { vt::read_packing_csv(path, 0.2); });
    EXPECT_TRUE(contains(message, path + ":3:")) << message;
    EXPECT_TRUE(contains(message, "cell")) << message;
  }
}

TEST(Packing, CsvMissingOrEmptyFileNamesThePath) {
  const PackingDir dir;
  const std::string missing = (fs::path(::testing::TempDir()) / "vt_no_such_packing.csv").string();
  EXPECT_TRUE(contains(error_of([&] { vt::read_packing_csv(missing, 0.2); }), missing));
  const std::string empty = dir.write("empty.csv", "x,y,z,r\n# nothing here\n");
  EXPECT_TRUE(contains(error_of([&] { vt::read_packing_csv(empty, 0.2); }), empty));
}

}  // namespace

// Spheres overlapping by more than half the smaller radius are refused with
// both lines named (coincident rows once blew the run up at step 0); the
// overlaps of a compacted packing, and one just below the limit, are not.
TEST(Packing, CsvRefusesDeeplyOverlappingSpheresNamingBothLines) {
  const PackingDir dir;
  const std::string twice = dir.write(
      "twice.csv", "x,y,z,r\n0.05,0.05,0.05,0.01\n0.1,0.1,0.1,0.01\n# the first again\n0.05,0.05,0.05,0.01\n");
  const std::string message = error_of([&] { vt::read_packing_csv(twice, 0.2); });
  EXPECT_TRUE(contains(message, twice + ":2 and " + twice + ":5")) << message;
  // Unequal spheres: the limit is half the smaller radius (0.005 m here).
  const auto with_overlap = [&](double u) {
    return dir.write("pair.csv", fmt::format("0.05,0.1,0.1,0.01\n{:.17g},0.1,0.1,0.02\n",
                                             0.05 + 0.03 - u));
  };
  EXPECT_EQ(vt::read_packing_csv(with_overlap(0.0049), 0.2).size(), 2u);
  EXPECT_TRUE(contains(error_of([&] { vt::read_packing_csv(with_overlap(0.0051), 0.2); }),
                       "pair.csv:1 and"));
  // A compacted packing's overlaps (1e-3 of a radius) are kept.
  EXPECT_EQ(vt::read_packing_csv(with_overlap(1e-5), 0.2).size(), 2u);
}

// A periodic cell takes a packing in any image of its box (another code's,
// unwrapped): each centre is wrapped into [0, size)^3.
TEST(Packing, APeriodicCellWrapsCentresOutsideItsBox) {
  const PackingDir dir;
  const std::string path = dir.write("pack.csv", "x,y,z,r\n0.25,-0.05,0.1,0.01\n0.1,0.1,0.399,0.01\n");
  const std::vector<vt::Sphere> spheres = vt::read_packing_csv(path, 0.2, true);
  ASSERT_EQ(spheres.size(), 2u);
  EXPECT_NEAR(spheres[0].position.x(), 0.05, 1e-15);
  EXPECT_NEAR(spheres[0].position.y(), 0.15, 1e-15);
  EXPECT_NEAR(spheres[1].position.z(), 0.199, 1e-15);
  // The walls' cell refuses the same file, naming the row.
  EXPECT_TRUE(contains(error_of([&] { vt::read_packing_csv(path, 0.2); }), path + ":2:"));
}

// Two spheres that overlap deeply only through a face, a row written twice
// in another image: refused with both rows named.
TEST(Packing, DeepOverlapsAcrossAPeriodicFaceNameBothRows) {
  const PackingDir dir;
  const std::string path =
      dir.write("pack.csv", "x,y,z,r\n0.1,0.1,0.1,0.01\n0.003,0.1,0.1,0.01\n0.196,0.1,0.1,0.01\n");
  const std::string message = error_of([&] { vt::read_packing_csv(path, 0.2, true); });
  EXPECT_TRUE(contains(message, path + ":3 and " + path + ":4")) << message;
  EXPECT_TRUE(contains(message, "across a periodic face")) << message;
}
