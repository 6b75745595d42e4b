#pragma once
#include <string>

namespace hqp::apps {

struct DemoOptions {
  std::string outDir = "out/demo";
  int ticks = 11000;  // 5.5 s at 2 kHz
  std::string solver = "native";
};

/// The Panda reaching: a 3-level inverse-dynamics stack (joint bounds ≺
/// end-effector 6-D ≺ posture) under hard torque limits, simulated with
/// Pinocchio's ABA at 2 kHz; at 2.5 s the posture is swapped above the EE
/// over 1 s, at 4 s swapped back. Prints progress, writes DIR/log.csv.
int runDemo(const DemoOptions& opt);

}  // namespace hqp::apps
