// libFuzzer target: the problem-file parser (hqp-problem/1 JSON, DESIGN §6).
// Any bytes: either a valid Hierarchy (consistent sizes, only level 0 hard,
// no NaN, lower <= upper) that survives a write/parse round trip unchanged,
// or ProblemFileError. Anything else (another exception, a crash) is a bug.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "hqp/io/problem-file.hpp"

namespace {

[[noreturn]] void bug(const char* what) {
  std::fprintf(stderr, "fuzz-problem-file: %s\n", what);
  std::abort();
}

void checkValid(const hqp::Hierarchy& h) {
  if (h.n < 0) bug("negative n");
  for (std::size_t k = 0; k < h.levels.size(); ++k) {
    const hqp::Level& l = h.levels[k];
    if (l.hard && k != 0) bug("a hard level below the first");
    if (l.A.cols() != h.n || l.lower.size() != l.A.rows() || l.upper.size() != l.A.rows()) bug("inconsistent sizes");
    if (!l.A.allFinite()) bug("non-finite matrix entry accepted");
    for (int i = 0; i < l.rows(); ++i) {
      if (std::isnan(l.lower[i]) || std::isnan(l.upper[i])) bug("NaN bound accepted");
      if (l.lower[i] > l.upper[i]) bug("lower > upper accepted");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  hqp::Hierarchy h;
  try {
    h = hqp::io::parseProblem(text);
  } catch (const hqp::io::ProblemFileError&) {
    return 0;  // a clear error: what the parser should do with bad input
  }
  checkValid(h);
  hqp::Hierarchy again;
  try {
    again = hqp::io::parseProblem(hqp::io::writeProblem(h));
  } catch (const hqp::io::ProblemFileError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    bug("a problem it accepted does not survive writing and reading back");
  }
  if (again.n != h.n || again.levels.size() != h.levels.size()) bug("round trip changed the shape");
  for (std::size_t k = 0; k < h.levels.size(); ++k) {
    const hqp::Level &a = h.levels[k], &b = again.levels[k];
    if (a.name != b.name || a.hard != b.hard || a.A != b.A || a.lower != b.lower || a.upper != b.upper)
      bug("round trip changed a level");
  }
  return 0;
}
