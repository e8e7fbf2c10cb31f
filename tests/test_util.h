// What several test suites need: a scratch folder per test, and running the hanimcap binary.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

namespace hanimcap::test_util {

// A fresh folder per test (dir_), removed afterwards.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("hanimcap_" + std::to_string(::getpid()) + "_" + info->test_suite_name() + "_" + info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout, and stderr unless left out
};

// Runs `hanimcap ARGS` (the binary the tests were built with) through the shell.
inline CommandResult Hanimcap(const std::string& args, bool with_stderr = true) {
  const std::string cmd = std::string(HANIMCAP_BINARY) + " " + args + (with_stderr ? " 2>&1" : " 2>/dev/null");
  CommandResult r;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace hanimcap::test_util
