// Runs the eddy executable under test with a shell command line and collects its exit code and output.
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace eddy_test {

struct Result {
  int code = -1;
  std::string output;  // stdout and stderr together
};

inline Result eddy(const std::string& args) {
  const std::string cmd = std::string(EDDY_EXECUTABLE) + " " + args + " 2>&1";
  Result r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p)) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace eddy_test
