#include "hqp/io/problem-file.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace hqp::io {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw ProblemFileError(where + ": " + what);
}

std::string typeName(const json& j) { return j.type_name(); }

double number(const json& j, const std::string& where) {
  if (!j.is_number()) fail(where, "expected a number, got " + typeName(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(where, "number is not finite");
  return v;
}

void bounds(const json& lv, const char* key, int m, double infValue, Eigen::VectorXd& out, const std::string& where) {
  const std::string w = where + "." + key;
  if (!lv.contains(key)) fail(w, "missing");
  const json& b = lv.at(key);
  if (!b.is_array()) fail(w, "expected an array of numbers or null, got " + typeName(b));
  if (static_cast<int>(b.size()) != m)
    fail(w, "expected " + std::to_string(m) + " entries (rows of A), got " + std::to_string(b.size()));
  out.resize(m);
  for (int i = 0; i < m; ++i) {
    const json& e = b[i];
    out[i] = e.is_null() ? infValue : number(e, w + "[" + std::to_string(i) + "]");
  }
}

}  // namespace

Hierarchy parseProblem(std::string_view text) {
  json doc;
  try {
    doc = json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {  // syntax errors, number overflow
    throw ProblemFileError(std::string("malformed JSON: ") + e.what());
  }
  if (!doc.is_object()) fail("(top level)", "expected an object, got " + typeName(doc));
  if (!doc.contains("format")) fail("format", "missing (expected \"" + std::string(kProblemFormat) + "\")");
  if (!doc["format"].is_string() || doc["format"].get<std::string>() != kProblemFormat)
    fail("format", "expected \"" + std::string(kProblemFormat) + "\", got " + doc["format"].dump());
  if (!doc.contains("n")) fail("n", "missing");
  const json& jn = doc["n"];
  if (!jn.is_number_integer() || jn.get<long long>() < 0 || jn.get<long long>() > 100000)
    fail("n", "expected a non-negative integer, got " + jn.dump());
  const int n = jn.get<int>();
  if (!doc.contains("levels")) fail("levels", "missing");
  const json& levels = doc["levels"];
  if (!levels.is_array()) fail("levels", "expected an array, got " + typeName(levels));

  Hierarchy h(n);
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const std::string where = "levels[" + std::to_string(k) + "]";
    const json& lv = levels[k];
    if (!lv.is_object()) fail(where, "expected an object, got " + typeName(lv));
    std::string name = "level" + std::to_string(k);
    if (lv.contains("name")) {
      if (!lv["name"].is_string()) fail(where + ".name", "expected a string");
      name = lv["name"].get<std::string>();
    }
    bool hard = false;
    if (lv.contains("hard")) {
      if (!lv["hard"].is_boolean()) fail(where + ".hard", "expected true or false, got " + lv["hard"].dump());
      hard = lv["hard"].get<bool>();
      if (hard && k != 0) fail(where + ".hard", "only the first level may be hard");
    }
    if (!lv.contains("A")) fail(where + ".A", "missing");
    const json& A = lv["A"];
    if (!A.is_array()) fail(where + ".A", "expected an array of rows, got " + typeName(A));
    const int m = static_cast<int>(A.size());
    Level& level = h.addLevel(name, m, hard);
    for (int i = 0; i < m; ++i) {
      const std::string wr = where + ".A[" + std::to_string(i) + "]";
      const json& row = A[i];
      if (!row.is_array()) fail(wr, "expected an array of numbers, got " + typeName(row));
      if (static_cast<int>(row.size()) != n)
        fail(wr, "expected " + std::to_string(n) + " numbers (n), got " + std::to_string(row.size()));
      for (int j = 0; j < n; ++j) level.A(i, j) = number(row[j], wr + "[" + std::to_string(j) + "]");
    }
    if (lv.contains("row_names")) {
      const json& rn = lv["row_names"];
      if (!rn.is_array() || static_cast<int>(rn.size()) != m)
        fail(where + ".row_names", "expected an array of " + std::to_string(m) + " strings (one per row), got " +
                                       typeName(rn) + (rn.is_array() ? " of " + std::to_string(rn.size()) : ""));
      for (int i = 0; i < m; ++i) {
        if (!rn[i].is_string())
          fail(where + ".row_names[" + std::to_string(i) + "]", "expected a string, got " + typeName(rn[i]));
        level.rowNames.push_back(rn[i].get<std::string>());
      }
    }
    bounds(lv, "lower", m, -kInf, level.lower, where);
    bounds(lv, "upper", m, kInf, level.upper, where);
    for (int i = 0; i < m; ++i)
      if (level.lower[i] > level.upper[i]) {
        std::ostringstream os;
        os << "lower[" << i << "] = " << level.lower[i] << " > upper[" << i << "] = " << level.upper[i];
        fail(where, os.str());
      }
  }
  try {
    h.validate();
  } catch (const std::invalid_argument& e) {
    throw ProblemFileError(e.what());
  }
  return h;
}

Hierarchy readProblemFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ProblemFileError(path + ": cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  try {
    return parseProblem(ss.str());
  } catch (const ProblemFileError& e) {
    throw ProblemFileError(path + ": " + e.what());
  }
}

std::string writeProblem(const Hierarchy& h) {
  json levels = json::array();
  for (const Level& l : h.levels) {
    json A = json::array(), lo = json::array(), up = json::array();
    for (int i = 0; i < l.rows(); ++i) {
      json row = json::array();
      for (int j = 0; j < h.n; ++j) row.push_back(l.A(i, j));
      A.push_back(row);
      lo.push_back(std::isinf(l.lower[i]) ? json(nullptr) : json(l.lower[i]));
      up.push_back(std::isinf(l.upper[i]) ? json(nullptr) : json(l.upper[i]));
    }
    json lv = {{"name", l.name}, {"A", A}, {"lower", lo}, {"upper", up}};
    if (l.hard) lv["hard"] = true;
    if (!l.rowNames.empty()) lv["row_names"] = l.rowNames;
    levels.push_back(lv);
  }
  json doc = {{"format", kProblemFormat}, {"n", h.n}, {"levels", levels}};
  return doc.dump(1);
}

void writeProblemFile(const Hierarchy& h, const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw ProblemFileError(path + ": cannot write file");
  out << writeProblem(h) << "\n";
}

}  // namespace hqp::io
