// Running the natmo executable from a test: one helper for every test that
// checks the command line (NATMO_EXE is the built binary's path, set by
// tests/CMakeLists.txt).
#pragma once

#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace natmo_test {

struct NatmoRun {
  int status = -1;  // exit status; -1 if killed by a signal
  std::string out, err;
};

// `text` as one word for /bin/sh.
inline std::string shell_quote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text)
    quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Runs natmo with `args`; stdout through the pipe, stderr through a file.
inline NatmoRun run_natmo(const std::vector<std::string>& args) {
  static int counter = 0;
  const std::filesystem::path err_path =
      std::filesystem::temp_directory_path() /
      fmt::format("natmo_test_run_{}_{}.err", getpid(), counter++);
  std::string command = shell_quote(NATMO_EXE);
  for (const std::string& arg : args) command += ' ' + shell_quote(arg);
  command += " 2>" + shell_quote(err_path.string());
  NatmoRun result;
  std::FILE* pipe = popen(command.c_str(), "r");
  REQUIRE(pipe != nullptr);
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0)
    result.out.append(buffer, n);
  const int wait_status = pclose(pipe);
  result.status = WIFEXITED(wait_status) ? WEXITSTATUS(wait_status) : -1;
  result.err = read_text(err_path);
  std::filesystem::remove(err_path);
  return result;
}

}  // namespace natmo_test
