#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>

#include "core/core.h"

namespace holefill {
namespace {

std::filesystem::path temp_dir() {
  auto dir = std::filesystem::temp_directory_path() / ("holefill_core_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(WriteFileAtomically, WritesContentAndLeavesNoTemporary) {
  const auto dir = temp_dir();
  const auto path = dir / "out.txt";
  write_file_atomically(path, [](std::ostream& out) { out << "hello"; });
  const auto bytes = read_file_bytes(path);
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "hello");
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1u);
  std::filesystem::remove_all(dir);
}

TEST(WriteFileAtomically, FailureKeepsTheOldFileAndRemovesTheTemporary) {
  const auto dir = temp_dir();
  const auto path = dir / "out.txt";
  write_file_atomically(path, [](std::ostream& out) { out << "old"; });
  EXPECT_THROW(write_file_atomically(path,
                                     [](std::ostream& out) {
                                       out << "partial";
                                       throw InputError("stop");
                                     }),
               InputError);
  const auto bytes = read_file_bytes(path);
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "old");
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1u);
  std::filesystem::remove_all(dir);
}

TEST(WriteFileAtomically, UnwritableFolderThrowsIoErrorNamingThePath) {
  try {
    write_file_atomically("/nonexistent_dir_holefill/x.ply", [](std::ostream& out) { out << "x"; });
    FAIL() << "no exception";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir_holefill/x.ply"), std::string::npos);
  }
}

TEST(ReadFileBytes, MissingFileThrowsIoError) {
  EXPECT_THROW(read_file_bytes("/nonexistent_dir_holefill/missing.ply"), IoError);
}

TEST(BoxTest, IntersectAndContains) {
  const Box a{0, 9, 0, 9, 0, 9};
  const Box b{5, 20, -3, 4, 9, 9};
  const Box c = intersect(a, b);
  EXPECT_EQ(c, (Box{5, 9, 0, 4, 9, 9}));
  EXPECT_TRUE(c.contains(5, 0, 9));
  EXPECT_FALSE(c.contains(4, 0, 9));
  EXPECT_TRUE(intersect(a, Box{10, 12, 0, 1, 0, 1}).is_empty());
}

}  // namespace
}  // namespace holefill
