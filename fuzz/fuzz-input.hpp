#pragma once
// Shared by the fuzz targets: reading values out of the fuzzer's bytes
// (past the end every read gives 0, so any input is a valid one), and a
// small temporary file for the targets whose code under test reads files.
#include <unistd.h>
#include <cstddef>
#include <cstdint>
#include <string>

namespace hqp::fuzz {

class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : p_(data), n_(size) {}
  std::uint8_t byte() {
    if (n_ == 0) return 0;
    --n_;
    return *p_++;
  }
  int below(int m) { return m <= 1 ? 0 : byte() % m; }  ///< 0..m-1
  /// In [-1, 1] with 16 bits of resolution.
  double unit() {
    const unsigned v = byte() | (static_cast<unsigned>(byte()) << 8);
    return v / 32767.5 - 1.0;
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
};

/// A per-process scratch path under /tmp (removed by the caller if wanted).
inline std::string scratchPath(const char* what) {
  return "/tmp/hqp-fuzz-" + std::to_string(static_cast<long>(getpid())) + "-" + what;
}

}  // namespace hqp::fuzz
