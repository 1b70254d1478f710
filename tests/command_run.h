#pragma once
// The one way the tests run a command line (the `interrap` executable, mostly): its standard output,
// its standard error and its exit code, with stderr through a file of gtest's temporary directory named
// after the process and the running test, since ctest runs the tests of one program in parallel.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace interrap::tests {

struct CliRun {
  int exit_code = -1;  ///< -1 when the command could not run or was killed by a signal
  std::string out;
  std::string err;
};

/// A file name in gtest's temporary directory, unique per process and test.
inline std::string test_temp_path(const std::string& name) {
  return ::testing::TempDir() + std::to_string(getpid()) + "_" +
         ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" + name;
}

/// The whole file, or "" when it cannot be read.
inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// Runs `command` (already shell-quoted) with `sh -c`, capturing stdout and stderr separately; with
/// `merge_stderr`, stderr goes to `out` too, in the order written.
inline CliRun run_command(const std::string& command, bool merge_stderr = false) {
  const std::string err_file = test_temp_path("stderr.txt");
  const std::string line = command + (merge_stderr ? " 2>&1" : " 2>'" + err_file + "'");
  CliRun r;
  FILE* pipe = popen(line.c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buffer{};
  std::size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    r.out.append(buffer.data(), n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (!merge_stderr) r.err = read_file(err_file);
  return r;
}

}  // namespace interrap::tests
