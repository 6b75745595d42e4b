#pragma once
// Problem files, format "hqp-problem/1" (DESIGN.md §6):
//
//   {"format": "hqp-problem/1", "n": 7,
//    "levels": [{"name": "limits", "hard": true,
//                "A": [[...], ...], "lower": [...], "upper": [...]}, ...]}
//
// null in lower/upper means unbounded; lower == upper is an equality row;
// "hard" defaults to false and only the first level may be hard.

#include <stdexcept>
#include <string>
#include <string_view>

#include "hqp/problem/hierarchy.hpp"

namespace hqp::io {

/// A malformed or inconsistent problem file; what() names the field.
class ProblemFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr const char* kProblemFormat = "hqp-problem/1";

/// Parses and validates a problem. Throws ProblemFileError.
Hierarchy parseProblem(std::string_view text);
/// Reads, parses and validates a file. Throws ProblemFileError (also when
/// the file cannot be read).
Hierarchy readProblemFile(const std::string& path);
/// The problem as "hqp-problem/1" JSON (infinite bounds as null).
std::string writeProblem(const Hierarchy& h);
void writeProblemFile(const Hierarchy& h, const std::string& path);

}  // namespace hqp::io
