// Runs a fuzz target's entry point over files and directories of inputs
// (the seed corpus and the regression inputs of fuzz/): `make test` replays
// them with the ordinary compiler, so what the fuzzer once found stays fixed.
// `--mutations N` (a target with a custom mutator): also N mutants of each
// input, 1-3 mutations each, from fixed seeds; the same every run.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size, std::size_t maxSize, unsigned seed)
    __attribute__((weak));

// libFuzzer's byte mutation, for a custom mutator's fallback: one byte changed.
extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t maxSize) {
  static std::uint32_t state = 12345u;
  state = state * 1664525u + 1013904223u;
  if (size == 0) {
    if (maxSize == 0) return 0;
    data[0] = static_cast<std::uint8_t>(state >> 24);
    return 1;
  }
  data[(state >> 8) % size] ^= static_cast<std::uint8_t>(1u << ((state >> 4) % 8));
  return size;
}

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::vector<fs::path> files;
  int mutations = 0;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--mutations" && i + 1 < argc) {
      mutations = std::atoi(argv[++i]);
      if (!LLVMFuzzerCustomMutator) {
        std::fprintf(stderr, "replay: --mutations: this target has no custom mutator\n");
        return 2;
      }
      continue;
    }
    const fs::path p(argv[i]);
    if (fs::is_directory(p)) {
      for (const auto& e : fs::recursive_directory_iterator(p))
        if (e.is_regular_file()) files.push_back(e.path());
    } else if (fs::is_regular_file(p)) {
      files.push_back(p);
    } else {
      std::fprintf(stderr, "replay: no such file or directory: %s\n", argv[i]);
      return 2;
    }
  }
  long mutants = 0;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    for (int k = 0; k < mutations; ++k) {
      std::vector<std::uint8_t> buf(bytes.begin(), bytes.end());
      buf.resize(2 * bytes.size() + 4096);
      std::size_t size = bytes.size();
      for (int m = 0; m < 1 + k % 3; ++m)
        size = LLVMFuzzerCustomMutator(buf.data(), size, buf.size(), static_cast<unsigned>(1000 * k + m + 1));
      LLVMFuzzerTestOneInput(buf.data(), size);
      ++mutants;
    }
  }
  std::printf("replayed %zu inputs and %ld mutants\n", files.size(), mutants);
  return files.empty() ? 1 : 0;
}
