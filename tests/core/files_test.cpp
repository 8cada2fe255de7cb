#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <stdexcept>
#include <utility>
#include <vector>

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

// A symbolic link is followed: its target is replaced, the link stays (a
// chain too; a dangling link creates its target). A FIFO or a directory is
// never replaced, and a loop of links is refused.
TEST(WriteFileAtomically, FollowsLinksAndNeverReplacesWhatIsNotAFile) {
  namespace fs = std::filesystem;
  const auto dir = temp_dir() / "links";
  fs::remove_all(dir);
  fs::create_directories(dir / "sub");
  fs::create_symlink("sub/real.txt", dir / "link.txt");  // dangling, relative
  fs::create_symlink(dir / "link.txt", dir / "chain.txt");
  write_file_atomically(dir / "chain.txt", [](std::ostream& out) { out << "one"; });
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir / "link.txt")));
  EXPECT_TRUE(fs::is_symlink(fs::symlink_status(dir / "chain.txt")));
  auto bytes = read_file_bytes(dir / "sub/real.txt");
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "one");
  write_file_atomically(dir / "link.txt", [](std::ostream& out) { out << "two"; });
  bytes = read_file_bytes(dir / "link.txt");
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "two");
  EXPECT_EQ(output_target(dir / "chain.txt"), dir / "sub/real.txt");

  ASSERT_EQ(::mkfifo((dir / "pipe").c_str(), 0600), 0);
  EXPECT_THROW(write_file_atomically(dir / "pipe", [](std::ostream& out) { out << "x"; }), InputError);
  EXPECT_TRUE(fs::is_fifo(fs::status(dir / "pipe")));
  EXPECT_THROW(write_file_atomically(dir / "sub", [](std::ostream& out) { out << "x"; }), InputError);
  EXPECT_TRUE(fs::is_directory(dir / "sub"));
  fs::create_symlink("loop_b", dir / "loop_a");
  fs::create_symlink("loop_a", dir / "loop_b");
  EXPECT_THROW(output_target(dir / "loop_a"), InputError);
  try {
    read_file_bytes(dir / "pipe");
    ADD_FAILURE() << "a FIFO was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is a FIFO"), std::string::npos) << e.what();
  }
  std::size_t temporaries = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    temporaries += entry.path().filename().string().find(".tmp") != std::string::npos;
  EXPECT_EQ(temporaries, 0u);
  fs::remove_all(dir);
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

namespace holefill {
namespace {

std::size_t entries_in(const std::filesystem::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

std::string content_of(const std::filesystem::path& path) {
  const auto bytes = read_file_bytes(path);
  return std::string(bytes.begin(), bytes.end());
}

TEST(OutputBatch, OutputsAppearOnlyWhenTheBatchCommits) {
  const auto dir = temp_dir() / "batch_commit";
  std::filesystem::create_directories(dir);
  {
    OutputBatch batch;
    write_file_atomically(dir / "a.txt", [](std::ostream& out) { out << "a"; });
    write_file_atomically(dir / "b.txt", [](std::ostream& out) { out << "b"; });
    EXPECT_FALSE(std::filesystem::exists(dir / "a.txt"));  // staged, not yet renamed
    EXPECT_EQ(entries_in(dir), 2u);                        // the two temporaries
    batch.commit();
  }
  EXPECT_EQ(content_of(dir / "a.txt"), "a");
  EXPECT_EQ(content_of(dir / "b.txt"), "b");
  EXPECT_EQ(entries_in(dir), 2u);
  std::filesystem::remove_all(dir);
}

TEST(OutputBatch, AFailureOnALaterOutputLeavesNoneOfThem) {
  const auto dir = temp_dir() / "batch_fail";
  std::filesystem::create_directories(dir);
  write_file_atomically(dir / "a.txt", [](std::ostream& out) { out << "old"; });
  try {
    OutputBatch batch;
    write_file_atomically(dir / "a.txt", [](std::ostream& out) { out << "new"; });
    write_file_atomically(dir / "missing" / "b.txt", [](std::ostream& out) { out << "b"; });
    batch.commit();
    ADD_FAILURE() << "the second output cannot be written";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("b.txt"), std::string::npos) << e.what();
  }
  EXPECT_EQ(content_of(dir / "a.txt"), "old");  // the first output was not replaced
  EXPECT_EQ(entries_in(dir), 1u);               // and its temporary is gone
  std::filesystem::remove_all(dir);
}

TEST(OutputBatch, AnInnerBatchJoinsTheOuterOne) {
  const auto dir = temp_dir() / "batch_nested";
  std::filesystem::create_directories(dir);
  {
    OutputBatch outer;
    {
      OutputBatch inner;
      write_file_atomically(dir / "a.txt", [](std::ostream& out) { out << "a"; });
      inner.commit();  // joins: the outer batch decides
    }
    EXPECT_FALSE(std::filesystem::exists(dir / "a.txt"));
    // The outer batch is destroyed without commit: nothing appears.
  }
  EXPECT_EQ(entries_in(dir), 0u);
  std::filesystem::remove_all(dir);
}

// Two outputs of one batch on one file, by the same path spelt another way,
// a symbolic link or a hard link: the later would replace the earlier at
// commit, so it is refused before it is written and nothing appears.
TEST(OutputBatch, RefusesTwoOutputsThatAreOneFile) {
  const auto dir = temp_dir() / "batch_same";
  std::filesystem::create_directories(dir);
  write_file_atomically(dir / "old.txt", [](std::ostream& out) { out << "old"; });
  std::filesystem::create_symlink("a.txt", dir / "link.txt");
  std::filesystem::create_hard_link(dir / "old.txt", dir / "hard.txt");
  const std::vector<std::pair<std::filesystem::path, std::filesystem::path>> pairs = {
      {dir / "a.txt", dir / "a.txt"},
      {dir / "a.txt", dir / "." / "sub" / ".." / "a.txt"},
      {dir / "a.txt", dir / "link.txt"},
      {dir / "old.txt", dir / "hard.txt"},
      {std::filesystem::relative(dir / "a.txt"), dir / "a.txt"}};
  std::filesystem::create_directories(dir / "sub");
  for (const auto& [first, second] : pairs) {
    try {
      OutputBatch batch;
      write_file_atomically(first, [](std::ostream& out) { out << "first"; });
      write_file_atomically(second, [](std::ostream& out) { out << "second"; });
      batch.commit();
      ADD_FAILURE() << first << " and " << second << " are one file";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(second.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("same file"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(std::filesystem::exists(dir / "a.txt")) << second;
    EXPECT_EQ(content_of(dir / "old.txt"), "old") << second;
    EXPECT_EQ(entries_in(dir), 4u) << second;  // old, link, hard, sub: no temporary left
  }
  std::filesystem::remove_all(dir);
}

TEST(RemoveTemporaryFiles, RemovesTheTemporaryOfAWriteInProgress) {
  // What the CLI's SIGINT handler does, called while a write is under way.
  const auto dir = temp_dir() / "interrupted";
  std::filesystem::create_directories(dir);
  EXPECT_THROW(write_file_atomically(dir / "out.txt",
                                     [&](std::ostream& out) {
                                       out << "partial";
                                       out.flush();
                                       EXPECT_EQ(entries_in(dir), 1u);  // the temporary
                                       remove_temporary_files();
                                       EXPECT_EQ(entries_in(dir), 0u);
                                     }),
               IoError);  // its temporary is gone, so the rename fails
  EXPECT_EQ(entries_in(dir), 0u);
  std::filesystem::remove_all(dir);
}

TEST(CheckMemory, RefusesPastTheLimitWithTheEstimateAndTheField) {
  EXPECT_NO_THROW(check_memory(1000, 0, "merge", "a grid"));     // 0 = no limit
  EXPECT_NO_THROW(check_memory(1000, 1000, "merge", "a grid"));  // at the limit
  try {
    check_memory(6'100'000'000, 4'000'000'000, "merge", "a 10 x 10 x 10 grid");
    ADD_FAILURE() << "over the limit";
  } catch (const ResourceError& e) {
    EXPECT_STREQ(e.what(),
                 "merge needs about 6.1 GB (a 10 x 10 x 10 grid), more than the limit of 4.0 GB (max_memory_bytes)");
  }
  EXPECT_EQ(format_bytes(999), "999 bytes");
  EXPECT_EQ(format_bytes(1500), "1.5 kB");
  EXPECT_EQ(format_bytes(320'000'000), "320 MB");
  EXPECT_GT(available_memory_bytes(), 0u);
}

}  // namespace
}  // namespace holefill
