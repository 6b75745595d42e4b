#pragma once
// A structure-aware mutation of a scenario file for libFuzzer: the bytes are
// parsed as YAML and one edit is made to the tree (a scalar replaced by an
// edge value or by another name the file uses, a mapping entry or list
// element removed or duplicated, two scalars swapped), then written back.
// Inputs that do not parse, and one mutation in four, are left to
// libFuzzer's byte mutations. So most inputs stay well-formed scenarios that
// reach the run set-up and the request plan, not only the parser.
#include <cstddef>
#include <cstdint>

namespace hqp::fuzz {

/// Rewrites data[0, size) in place (at most maxSize bytes); returns the new
/// size, or 0 when it made no structural edit (the caller mutates bytes).
std::size_t mutateScenario(std::uint8_t* data, std::size_t size, std::size_t maxSize, unsigned seed);

}  // namespace hqp::fuzz
