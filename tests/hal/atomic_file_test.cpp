// hal::AtomicFile: the file appears whole at commit and not before; a run that does not
// commit, or fails, leaves what the path held (nothing, or an earlier output) and no
// temporary beside it.
#include "flyshift/hal/atomic_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace flyshift::hal {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("flyshift-atomic-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  [[nodiscard]] std::string path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string contents(const std::string& file) {
    std::ifstream in(file, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
  }
  [[nodiscard]] std::size_t entries() const {
    return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir_), {}));
  }
  static void write_file(const std::string& file, const std::string& text) {
    std::ofstream(file, std::ios::binary) << text;
  }

  fs::path dir_;
};

TEST_F(AtomicFileTest, TheFileAppearsWholeAtCommitAndNotBefore) {
  const std::string out = path("out.csv");
  std::string error;
  AtomicFile file;
  ASSERT_TRUE(file.open(out, error)) << error;
  file.write("a,b\n");
  file.write("");
  file.write("1,2\n");
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(entries(), 1U);  // the temporary, beside the path
  ASSERT_TRUE(file.commit(error)) << error;
  EXPECT_FALSE(file.is_open());
  EXPECT_EQ(contents(out), "a,b\n1,2\n");
  EXPECT_EQ(entries(), 1U);  // the temporary became the file
}

TEST_F(AtomicFileTest, AnUncommittedFileLeavesTheEarlierOutputAndNoTemporary) {
  const std::string out = path("out.csv");
  write_file(out, "earlier\n");
  {
    std::string error;
    AtomicFile file;
    ASSERT_TRUE(file.open(out, error)) << error;
    file.write("half a run");
  }  // destroyed without commit (a run that failed)
  EXPECT_EQ(contents(out), "earlier\n");
  EXPECT_EQ(entries(), 1U);

  std::string error;
  AtomicFile file;
  ASSERT_TRUE(file.open(out, error)) << error;
  file.write("another half");
  file.discard();
  EXPECT_FALSE(file.is_open());
  EXPECT_EQ(contents(out), "earlier\n");
  EXPECT_EQ(entries(), 1U);
}

TEST_F(AtomicFileTest, ACommitReplacesTheEarlierOutput) {
  const std::string out = path("out.csv");
  write_file(out, "earlier\n");
  std::string error;
  AtomicFile file;
  ASSERT_TRUE(file.open(out, error)) << error;
  file.write("new\n");
  ASSERT_TRUE(file.commit(error)) << error;
  EXPECT_EQ(contents(out), "new\n");
}

TEST_F(AtomicFileTest, AMissingDirectoryIsNamedWithTheReason) {
  const std::string out = path("no-such-dir/out.csv");
  std::string error;
  AtomicFile file;
  EXPECT_FALSE(file.open(out, error));
  EXPECT_EQ(error, out + ": cannot create: No such file or directory");
  EXPECT_FALSE(file.is_open());
  file.write("ignored");  // harmless when not open
  EXPECT_FALSE(file.commit(error));
  EXPECT_EQ(error, out + ": not open");
}

TEST_F(AtomicFileTest, ARenameOntoADirectoryFailsAndRemovesTheTemporary) {
  const std::string out = path("taken");
  fs::create_directories(fs::path(out) / "inside");  // a non-empty directory: no rename onto it
  std::string error;
  AtomicFile file;
  ASSERT_TRUE(file.open(out, error)) << error;
  file.write("text");
  EXPECT_FALSE(file.commit(error));
  EXPECT_NE(error.find(out + ": cannot rename the finished file into place: "), std::string::npos)
      << error;
  EXPECT_TRUE(fs::is_directory(out));
  EXPECT_EQ(entries(), 1U);  // the directory only, no temporary left
}

}  // namespace
}  // namespace flyshift::hal
