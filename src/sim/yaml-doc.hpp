#pragma once
// A scenario's YAML read with the file and line of every field: each
// accessor checks a type, a finite number, a length or the known keys, and
// throws ScenarioError "file:line: field: what".
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <string>
#include <type_traits>
#include <vector>

#include "hqp/sim/scenario.hpp"
#include "hqp/transitions/activation.hpp"

namespace hqp::scenario {

struct Doc {
  std::string file;

  [[noreturn]] void fail(const YAML::Node& n, const std::string& field, const std::string& what) const {
    const auto mark = n.Mark();
    throw ScenarioError(file + ":" + std::to_string(mark.line + 1) + ": " + field + ": " + what);
  }
  YAML::Node req(const YAML::Node& parent, const std::string& key, const std::string& where) const {
    if (!parent.IsMap()) fail(parent, where, "expected a mapping");
    const YAML::Node n = parent[key];
    if (!n) fail(parent, where.empty() ? key : where + "." + key, "missing");
    return n;
  }
  template <class T>
  T as(const YAML::Node& n, const std::string& field) const {
    try {
      T v = n.as<T>();
      if constexpr (std::is_same_v<T, std::string>)  // names go into log.csv and summary.json
        if (!validUtf8(v)) fail(n, field, "is not valid UTF-8");
      return v;
    } catch (const YAML::Exception&) {
      fail(n, field, "has the wrong type");
    }
  }
  static bool validUtf8(const std::string& s) {
    for (std::size_t i = 0; i < s.size();) {
      const auto c = static_cast<unsigned char>(s[i]);
      const int len = c < 0x80 ? 1 : c >= 0xC2 && c <= 0xDF ? 2 : (c >> 4) == 0xE ? 3 : c >= 0xF0 && c <= 0xF4 ? 4 : 0;
      if (len == 0 || i + len > s.size()) return false;
      for (int k = 1; k < len; ++k)
        if ((static_cast<unsigned char>(s[i + k]) >> 6) != 0x2) return false;
      const auto c1 = static_cast<unsigned char>(len > 1 ? s[i + 1] : 0);  // no overlong form, surrogate, > U+10FFFF
      if ((c == 0xE0 && c1 < 0xA0) || (c == 0xED && c1 >= 0xA0) || (c == 0xF0 && c1 < 0x90) ||
          (c == 0xF4 && c1 >= 0x90))
        return false;
      i += len;
    }
    return true;
  }
  template <class T>
  T get(const YAML::Node& parent, const std::string& key, const T& def, const std::string& where) const {
    if (!parent.IsMap()) fail(parent, where.empty() ? key : where, "expected a mapping");
    const YAML::Node n = parent[key];
    return n ? as<T>(n, where.empty() ? key : where + "." + key) : def;
  }
  double number(const YAML::Node& n, const std::string& field) const {
    const double v = as<double>(n, field);
    if (!std::isfinite(v)) fail(n, field, "is not finite");
    return v;
  }
  /// An optional finite number.
  double num(const YAML::Node& parent, const std::string& key, double def, const std::string& where) const {
    if (!parent.IsMap()) fail(parent, where.empty() ? key : where, "expected a mapping");
    const YAML::Node n = parent[key];
    return n ? number(n, where.empty() ? key : where + "." + key) : def;
  }
  /// Refuses a key of `node` (a mapping) that is not in `known`, naming the
  /// closest known one.
  void only(const YAML::Node& node, const std::string& where, std::initializer_list<const char*> known) const {
    if (!node.IsMap()) fail(node, where.empty() ? "the scenario" : where, "expected a mapping");
    for (const auto& kv : node) {
      const std::string key = as<std::string>(kv.first, where.empty() ? "key" : where);
      if (std::any_of(known.begin(), known.end(), [&](const char* k) { return key == k; })) continue;
      std::string best, all;
      std::size_t bestD = std::string::npos;
      for (const char* k : known) {
        all += (all.empty() ? "" : ", ") + std::string(k);
        const std::size_t d = editDistance(key, k);
        if (d < bestD) {
          bestD = d;
          best = k;
        }
      }
      const std::string field = where.empty() ? key : where + "." + key;
      fail(kv.first, field,
           "unknown key" +
               (bestD <= std::max<std::size_t>(2, key.size() / 3) ? " (did you mean '" + best + "'?)" : "") +
               "; known here: " + all);
    }
  }
  static std::size_t editDistance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
      std::size_t diag = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= b.size(); ++j) {
        const std::size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
        diag = up;
      }
    }
    return row[b.size()];
  }
  Eigen::VectorXd vector(const YAML::Node& n, const std::string& field, int size) const {
    if (!n.IsSequence()) fail(n, field, "expected a list of numbers");
    if (size >= 0 && static_cast<int>(n.size()) != size)
      fail(n, field, "expected " + std::to_string(size) + " numbers, got " + std::to_string(n.size()));
    Eigen::VectorXd v(n.size());
    for (std::size_t i = 0; i < n.size(); ++i) v[i] = number(n[i], field + "[" + std::to_string(i) + "]");
    return v;
  }
  Profile profile(const YAML::Node& parent, const std::string& where) const {
    const YAML::Node n = parent["profile"];
    if (!n) return Profile::Cubic;
    try {
      return profileFromName(as<std::string>(n, where + ".profile"));
    } catch (const std::invalid_argument& e) {
      fail(n, where + ".profile", e.what());
    }
  }
};

}  // namespace hqp::scenario
