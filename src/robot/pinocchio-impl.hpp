#pragma once
// Internal: what RobotModel and RobotData hide (Pinocchio's model and data),
// shared by the translation units of src/robot only.

#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <string>

#include "hqp/robot/robot-model.hpp"

namespace hqp {

namespace pin = pinocchio;

struct RobotModel::Impl {
  pin::Model model;
  Eigen::VectorXd neutral;  ///< pin::neutral(model)
  std::string name;
  std::string urdf;           ///< the file the model came from
  std::string collisionUrdf;  ///< where its collision geometry is (may differ: the Panda's primitives)
  bool floatingBase = false;
  Eigen::VectorXd defaultQ;  ///< defaultConfiguration()
};

struct RobotData::Impl {
  explicit Impl(const pin::Model& m) : data(m), centroidal(m) {}
  pin::Data data;
  pin::Data centroidal;  ///< RobotModel::centroidalMomentum's own passes
};

}  // namespace hqp
