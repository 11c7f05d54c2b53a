#include "apps/eddy/cli.h"

#include <cstdlib>
#include <string>
#include <thread>

#include <unistd.h>

#include "engine/error.h"
#include "engine/parallel.h"

namespace eddy::cli {

std::string Args::value(const std::string& name) {
  if (done()) throw InputError(describe("", name, "needs a value"));
  return next();
}

long long Args::integer(const std::string& name, long long min, long long max) {
  const std::string v = value(name);
  std::size_t used = 0;
  long long x = 0;
  try {
    x = std::stoll(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || x < min || x > max) {
    throw InputError(describe(
        "", name,
        "'" + v + "' is not an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]"));
  }
  return x;
}

double Args::number(const std::string& name, double min, double max) {
  const std::string v = value(name);
  std::size_t used = 0;
  double x = 0;
  try {
    x = std::stod(v, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != v.size() || !(x >= min && x <= max)) {
    throw InputError(describe(
        "", name,
        "'" + v + "' is not a number in [" + std::to_string(min) + ", " + std::to_string(max) + "]"));
  }
  return x;
}

bool isTerminal(int fd) {
  return ::isatty(fd) != 0;
}

void applyThreads(int threads) {
  parallel::setThreadCount(threads);
  const int budget = threads > 0 ? threads : int(std::thread::hardware_concurrency());
  ::setenv("LP_NUM_THREADS", std::to_string(std::max(1, budget)).c_str(), 0);
}

}  // namespace eddy::cli
