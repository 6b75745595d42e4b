// Problem files: round trip, and every kind of broken input rejected with a
// message that names the field.
#include <gtest/gtest.h>

#include "hqp/io/problem-file.hpp"

using namespace hqp;
using hqp::io::parseProblem;
using hqp::io::ProblemFileError;

namespace {

std::string errorOf(const std::string& text) {
  try {
    parseProblem(text);
  } catch (const ProblemFileError& e) {
    return e.what();
  }
  return "";
}

const char* kGood = R"({"format": "hqp-problem/1", "n": 2,
  "levels": [{"name": "hard", "hard": true, "A": [[1, 0]], "lower": [-1], "upper": [null]},
             {"name": "task", "A": [[1, 1], [0, 1]], "lower": [0.5, null], "upper": [0.5, 2]}]})";

}  // namespace

TEST(ProblemFile, ParsesNullsHardAndEqualities) {
  const Hierarchy h = parseProblem(kGood);
  ASSERT_EQ(h.n, 2);
  ASSERT_EQ(h.levels.size(), 2u);
  EXPECT_TRUE(h.levels[0].hard);
  EXPECT_FALSE(h.levels[1].hard);
  EXPECT_EQ(h.levels[0].upper[0], kInf);
  EXPECT_EQ(h.levels[1].lower[1], -kInf);
  EXPECT_EQ(rowKind(h.levels[1].lower[0], h.levels[1].upper[0]), RowKind::Equality);
  EXPECT_EQ(h.levels[1].name, "task");
}

TEST(ProblemFile, RoundTrip) {
  const Hierarchy h = parseProblem(kGood);
  const Hierarchy g = parseProblem(io::writeProblem(h));
  ASSERT_EQ(g.levels.size(), h.levels.size());
  for (std::size_t k = 0; k < h.levels.size(); ++k) {
    EXPECT_EQ(g.levels[k].name, h.levels[k].name);
    EXPECT_EQ(g.levels[k].hard, h.levels[k].hard);
    EXPECT_EQ(g.levels[k].A, h.levels[k].A);
    EXPECT_EQ(g.levels[k].lower, h.levels[k].lower);
    EXPECT_EQ(g.levels[k].upper, h.levels[k].upper);
  }
}

TEST(ProblemFile, BrokenInputNamesTheField) {
  struct Case {
    std::string text, expect;
  };
  const std::vector<Case> cases = {
      {"", "malformed JSON"},
      {R"({"format": "hqp-problem/1", "n": 2, "levels": [{"A": [[1, 0)", "malformed JSON"},  // truncated
      {"[1, 2]", "expected an object"},
      {R"({"n": 2, "levels": []})", "format: missing"},
      {R"({"format": "hqp-problem/2", "n": 2, "levels": []})", "format"},
      {R"({"format": "hqp-problem/1", "levels": []})", "n: missing"},
      {R"({"format": "hqp-problem/1", "n": -3, "levels": []})", "n: expected a non-negative integer"},
      {R"({"format": "hqp-problem/1", "n": 2.5, "levels": []})", "n: expected a non-negative integer"},
      {R"({"format": "hqp-problem/1", "n": 2})", "levels: missing"},
      {R"({"format": "hqp-problem/1", "n": 2, "levels": {}})", "levels: expected an array"},
      {R"({"format": "hqp-problem/1", "n": 2, "levels": [3]})", "levels[0]: expected an object"},
      {R"({"format": "hqp-problem/1", "n": 2, "levels": [{"lower": [], "upper": []}]})", "levels[0].A: missing"},
      {R"({"format": "hqp-problem/1", "n": 2, "levels": [{"A": [[1, 0, 3]], "lower": [0], "upper": [0]}]})",
       "levels[0].A[0]: expected 2 numbers (n), got 3"},
      {R"({"format": "hqp-problem/1", "n": 2, "levels": [{"A": [[1, "x"]], "lower": [0], "upper": [0]}]})",
       "levels[0].A[0][1]: expected a number, got string"},
      {R"({"format": "hqp-problem/1", "n": 2, "levels": [{"A": [[1, null]], "lower": [0], "upper": [0]}]})",
       "levels[0].A[0][1]: expected a number, got null"},
      {R"({"format": "hqp-problem/1", "n": 2, "levels": [{"A": [[1, 1e999]], "lower": [0], "upper": [0]}]})",
       "number overflow"},
      {R"({"format": "hqp-problem/1", "n": 2, "levels": [{"A": [[1, 0]], "lower": [0, 1], "upper": [0]}]})",
       "levels[0].lower: expected 1 entries (rows of A), got 2"},
      {R"({"format": "hqp-problem/1", "n": 2, "levels": [{"A": [[1, 0]], "lower": [0]}]})", "levels[0].upper: missing"},
      {R"({"format": "hqp-problem/1", "n": 2, "levels": [{"A": [[1, 0]], "lower": [2], "upper": [1]}]})",
       "levels[0]: lower[0] = 2 > upper[0] = 1"},
      {R"({"format": "hqp-problem/1", "n": 1, "levels": [{"A": [[1]], "lower": [0], "upper": [0]},
                                                         {"hard": true, "A": [[1]], "lower": [0], "upper": [0]}]})",
       "levels[1].hard: only the first level may be hard"},
      {R"({"format": "hqp-problem/1", "n": 1, "levels": [{"hard": "yes", "A": [[1]], "lower": [0], "upper": [0]}]})",
       "levels[0].hard: expected true or false"},
      {R"({"format": "hqp-problem/1", "n": 1, "levels": [{"name": 3, "A": [[1]], "lower": [0], "upper": [0]}]})",
       "levels[0].name: expected a string"},
      {R"({"format": "hqp-problem/1", "n": 1, "levels": [{"A": [[1]], "lower": NaN, "upper": [0]}]})",
       "malformed JSON"},
  };
  for (const auto& c : cases) {
    const std::string msg = errorOf(c.text);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "input: " << c.text << "\nmessage: '" << msg << "'";
  }
}

TEST(ProblemFile, MissingFile) { EXPECT_THROW(io::readProblemFile("/no/such/problem.json"), ProblemFileError); }
