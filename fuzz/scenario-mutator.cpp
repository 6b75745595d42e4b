#include "scenario-mutator.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <random>
#include <string>
#include <vector>

namespace hqp::fuzz {
namespace {

struct Walk {
  std::vector<YAML::Node> scalars;     // every scalar value (and key text, for names)
  std::vector<YAML::Node> containers;  // every mapping and sequence
  std::vector<std::string> words;      // the file's non-numeric scalars: names, frames, types
};

void walk(const YAML::Node& n, Walk& w, int depth) {
  if (depth > 32) return;
  if (n.IsScalar()) {
    w.scalars.push_back(n);
    const std::string& s = n.Scalar();
    if (!s.empty() && (std::isalpha(static_cast<unsigned char>(s[0])) || s[0] == '_')) w.words.push_back(s);
    return;
  }
  if (n.IsSequence()) {
    w.containers.push_back(n);
    for (std::size_t i = 0; i < n.size(); ++i) walk(n[i], w, depth + 1);
  } else if (n.IsMap()) {
    w.containers.push_back(n);
    for (auto it = n.begin(); it != n.end(); ++it) {
      if (it->first.IsScalar()) w.words.push_back(it->first.Scalar());
      walk(it->second, w, depth + 1);
    }
  }
}

const char* const kEdges[] = {"0",    "-1",   "1",     "2",    "7",     "-0.5", "1e-9", "1e9", "1e12",
                              ".nan", ".inf", "-.inf", "true", "false", "",     "[]",   "{}",  "null"};

}  // namespace

std::size_t mutateScenario(std::uint8_t* data, std::size_t size, std::size_t maxSize, unsigned seed) {
  std::mt19937 rng(seed);
  if (rng() % 4 == 0 || size > (1u << 16)) return 0;
  // Deep bracket nesting would take yaml-cpp's recursive parser down: bytes.
  int depth = 0, deepest = 0;
  for (std::size_t i = 0; i < size; ++i) {
    if (data[i] == '[' || data[i] == '{')
      deepest = std::max(deepest, ++depth);
    else if ((data[i] == ']' || data[i] == '}') && depth > 0)
      --depth;
  }
  if (deepest > 16) return 0;
  YAML::Node root;
  try {
    root = YAML::Load(std::string(reinterpret_cast<const char*>(data), size));
  } catch (const std::exception&) {
    return 0;
  }
  Walk w;
  walk(root, w, 0);
  if (w.scalars.empty() && w.containers.empty()) return 0;
  auto pick = [&](std::size_t n) { return static_cast<std::size_t>(rng() % n); };
  try {
    switch (rng() % 5) {
      case 0:
      case 1: {  // a scalar: an edge value, a nearby number or another of the file's words
        if (w.scalars.empty()) return 0;
        YAML::Node s = w.scalars[pick(w.scalars.size())];
        const int how = static_cast<int>(rng() % 3);
        if (how == 0) {
          const std::string e = kEdges[pick(sizeof(kEdges) / sizeof(*kEdges))];
          if (e == "[]")
            s = YAML::Node(YAML::NodeType::Sequence);
          else if (e == "{}")
            s = YAML::Node(YAML::NodeType::Map);
          else
            s = e;
        } else if (how == 1) {
          double v = 0.0;
          try {
            v = s.as<double>();
          } catch (const std::exception&) {
          }
          const double f[] = {-1.0, 0.5, 2.0, 10.0, 1.0001, 0.0};
          s = v * f[pick(6)] + static_cast<double>(static_cast<int>(rng() % 5) - 2);
        } else {
          if (w.words.empty()) return 0;
          s = w.words[pick(w.words.size())];
        }
        break;
      }
      case 2: {  // remove a mapping entry or a list element
        if (w.containers.empty()) return 0;
        YAML::Node c = w.containers[pick(w.containers.size())];
        if (c.size() == 0) return 0;
        const std::size_t k = pick(c.size());
        if (c.IsMap()) {
          std::size_t i = 0;
          for (auto it = c.begin(); it != c.end(); ++it, ++i)
            if (i == k) {
              const YAML::Node key = it->first;
              c.remove(key);
              break;
            }
        } else {
          YAML::Node rest(YAML::NodeType::Sequence);
          for (std::size_t i = 0; i < c.size(); ++i)
            if (i != k) rest.push_back(c[i]);
          c = rest;
        }
        break;
      }
      case 3: {  // duplicate a list element (a task, a request, a level), or repeat a key's value under another key
        if (w.containers.empty()) return 0;
        YAML::Node c = w.containers[pick(w.containers.size())];
        if (c.size() == 0) return 0;
        if (c.IsSequence()) {
          c.push_back(YAML::Clone(c[pick(c.size())]));
        } else if (!w.words.empty()) {
          auto it = c.begin();
          std::advance(it, static_cast<long>(pick(c.size())));
          c[w.words[pick(w.words.size())]] = YAML::Clone(it->second);
        }
        break;
      }
      default: {  // swap two scalars
        if (w.scalars.size() < 2) return 0;
        YAML::Node a = w.scalars[pick(w.scalars.size())], b = w.scalars[pick(w.scalars.size())];
        const std::string sa = a.Scalar(), sb = b.Scalar();
        a = sb;
        b = sa;
        break;
      }
    }
    YAML::Emitter out;
    out << root;
    if (!out.good() || out.size() > maxSize || out.size() == 0) return 0;
    std::memcpy(data, out.c_str(), out.size());
    return out.size();
  } catch (const std::exception&) {
    return 0;
  }
}

}  // namespace hqp::fuzz
