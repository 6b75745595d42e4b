// libFuzzer target: the scenario-file parser, the request plan and the run
// set-up (`hqp run`). Any bytes, written to a file and run for one tick:
// either a run (finite torques, a summary) or ScenarioError naming the line
// and field. Another exception escaping (a YAML or Eigen error,
// std::invalid_argument from a task the parser did not wrap, a RunError at
// the first tick) or a crash is a bug. Mutations are mostly structural
// (scenario-mutator.hpp): edits of the YAML tree of a valid scenario.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>

#include "fuzz-input.hpp"
#include "hqp/sim/scenario.hpp"
#include "scenario-mutator.hpp"

extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t maxSize);

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size, std::size_t maxSize,
                                               unsigned seed) {
  const std::size_t n = hqp::fuzz::mutateScenario(data, size, maxSize, seed);
  return n > 0 ? n : LLVMFuzzerMutate(data, size, maxSize);
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string path = hqp::fuzz::scratchPath("scenario.yaml");
  static const std::string out = hqp::fuzz::scratchPath("run");
  {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  hqp::RunOptions opt;
  opt.outDir = out;
  opt.progress = false;
  opt.duration = 0.0005;  // one tick at 2 kHz: the parser and the setup, not the simulation
  try {
    const hqp::RunSummary s = hqp::runScenario(path, opt);
    if (!std::isfinite(s.maxAbsTorque)) {
      std::fprintf(stderr, "fuzz-scenario-file: a non-finite torque without an error\n");
      std::abort();
    }
  } catch (const hqp::ScenarioError& e) {
    if (std::getenv("HQP_FUZZ_VERBOSE")) std::fprintf(stderr, "%s\n", e.what());  // the documented answer
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz-scenario-file: escaped exception: %s\n", e.what());
    std::abort();
  }
  return 0;
}
