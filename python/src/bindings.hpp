#pragma once
// Shared by the translation units of the _hqp module: array types and the
// shape checks that turn a wrong numpy shape into a ValueError naming it.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>

#include <sstream>
#include <string>

namespace hqp::python {

namespace nb = nanobind;

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
// Read without a copy when numpy hands a contiguous float64 array.
using VecIn = nb::DRef<const Eigen::VectorXd>;

inline std::string shapeOf(Eigen::Index r, Eigen::Index c = -1) {
  std::ostringstream os;
  os << "(" << r << (c >= 0 ? ", " + std::to_string(c) : ",") << ")";
  return os.str();
}

template <class V>
void checkVec(const char* name, const V& v, Eigen::Index n) {
  if (v.size() != n)
    throw nb::value_error(
        (std::string(name) + ": expected shape " + shapeOf(n) + ", got " + shapeOf(v.size())).c_str());
}

inline void checkMat(const char* name, const Mat& m, Eigen::Index r, Eigen::Index c) {
  if (m.rows() != r || m.cols() != c)
    throw nb::value_error(
        (std::string(name) + ": expected shape " + shapeOf(r, c) + ", got " + shapeOf(m.rows(), m.cols())).c_str());
}

/// The problem, solver and problem-file names (enums first).
void bindProblem(nb::module_& m);
/// Activation profiles and the transition stack.
void bindTransitions(nb::module_& m);
/// Registered after the tasks: collision geometry, obstacles, the obstacle
/// task, the singularity split, and the scenario runner.
void bindAvoidance(nb::module_& m);

}  // namespace hqp::python
