// RobotModel::exampleRobotDataDir() on its own: the one translation unit that
// gets example-robot-data's install path as a define. The path differs from
// checkout to checkout; kept off the Pinocchio units, ccache reuses those in
// a fresh clone (CI) instead of compiling them again.
#include <cstdlib>

#include "hqp/robot/robot-model.hpp"

#ifndef HQP_EXAMPLE_ROBOT_DATA_DIR
#define HQP_EXAMPLE_ROBOT_DATA_DIR ""
#endif

namespace hqp {

std::string RobotModel::exampleRobotDataDir() {
  if (const char* env = std::getenv("HQP_ROBOT_DATA_DIR")) return env;
  return HQP_EXAMPLE_ROBOT_DATA_DIR;
}

}  // namespace hqp
