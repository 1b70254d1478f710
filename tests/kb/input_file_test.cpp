// The one bounded reader of user files (kb/input_file.h).
#include "kb/input_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <string>

namespace interrap::kb {
namespace {

std::string temp_file(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name + "_" + std::to_string(getpid());
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

TEST(InputFile, ReadsAWholeFile) {
  const std::string text(200000, 'x');
  const std::string path = temp_file("input_whole", text + "end");
  Diagnostics d;
  const auto read = read_input_file(path, d);
  ASSERT_TRUE(read.has_value()) << d.format();
  EXPECT_EQ(*read, text + "end");
  EXPECT_FALSE(d.has_errors());
}

TEST(InputFile, AFileAtTheLimitIsReadOneBeyondItIsRefused) {
  const std::string at = temp_file("input_at", std::string(100, 'a'));
  const std::string beyond = temp_file("input_beyond", std::string(101, 'a'));
  Diagnostics d;
  EXPECT_TRUE(read_input_file(at, d, 100, "a test file").has_value());
  EXPECT_FALSE(read_input_file(beyond, d, 100, "a test file").has_value());
  EXPECT_EQ(d.format(),
            beyond + ":1:1: error: the file is larger than 100 bytes, the most a test file may have\n");
}

TEST(InputFile, AnEndlessFileStopsAtTheLimit) {
  Diagnostics d;
  EXPECT_FALSE(read_input_file("/dev/zero", d, 1 << 20).has_value());
  EXPECT_EQ(d.format(),
            "/dev/zero:1:1: error: the file is larger than 1048576 bytes, the most an input file may have\n");
}

TEST(InputFile, AMissingFileOrADirectoryCannotBeRead) {
  Diagnostics d;
  EXPECT_FALSE(read_input_file("/nonexistent/x.pob", d).has_value());
  EXPECT_FALSE(read_input_file(::testing::TempDir(), d).has_value());
  EXPECT_EQ(d.format(), "/nonexistent/x.pob: error: cannot read the file\n" + ::testing::TempDir() +
                            ": error: cannot read the file\n");
}

}  // namespace
}  // namespace interrap::kb
