#include "hqp/transitions/activation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace hqp {

namespace {
constexpr double kSigmoidGain = 3.0;  // tanh(3 (2s − 1)): steep but smooth
double clamp01(double s) { return std::clamp(s, 0.0, 1.0); }
}  // namespace

double shape(Profile p, double s) {
  s = clamp01(s);
  switch (p) {
    case Profile::Linear: return s;
    case Profile::Cubic: return s * s * (3.0 - 2.0 * s);
    case Profile::Quintic: return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
    case Profile::Sigmoid: return 0.5 * (1.0 + std::tanh(kSigmoidGain * (2.0 * s - 1.0)) / std::tanh(kSigmoidGain));
  }
  return s;
}

double shapeSlope(Profile p, double s) {
  s = clamp01(s);
  switch (p) {
    case Profile::Linear: return 1.0;
    case Profile::Cubic: return 6.0 * s * (1.0 - s);
    case Profile::Quintic: return 30.0 * s * s * (1.0 - s) * (1.0 - s);
    case Profile::Sigmoid: {
      const double c = std::cosh(kSigmoidGain * (2.0 * s - 1.0));
      return kSigmoidGain / (c * c * std::tanh(kSigmoidGain));
    }
  }
  return 1.0;
}

double shapeCurvature(Profile p, double s) {
  s = clamp01(s);
  switch (p) {
    case Profile::Linear: return 0.0;
    case Profile::Cubic: return 6.0 - 12.0 * s;
    case Profile::Quintic: return s * (60.0 + s * (-180.0 + 120.0 * s));
    case Profile::Sigmoid: {
      const double x = kSigmoidGain * (2.0 * s - 1.0), c = std::cosh(x);
      return -4.0 * kSigmoidGain * kSigmoidGain * std::tanh(x) / (c * c * std::tanh(kSigmoidGain));
    }
  }
  return 0.0;
}

const char* toString(Profile p) {
  switch (p) {
    case Profile::Linear: return "linear";
    case Profile::Cubic: return "cubic";
    case Profile::Quintic: return "quintic";
    case Profile::Sigmoid: return "sigmoid";
  }
  return "unknown";
}

Profile profileFromName(std::string_view name) {
  for (Profile p : {Profile::Linear, Profile::Cubic, Profile::Quintic, Profile::Sigmoid})
    if (name == toString(p)) return p;
  throw std::invalid_argument("unknown activation profile '" + std::string(name) +
                              "' (expected linear, cubic, quintic or sigmoid)");
}

double TimedActivation::at(double t) const {
  if (t >= start + duration) return to;
  if (t <= start) return from;
  return from + (to - from) * shape(profile, (t - start) / duration);
}

double TimedActivation::remaining(double t) const { return std::max(0.0, start + duration - t); }

double BufferActivation::at(double signal) const {
  if (switchAt) {
    const double past = (signal - *switchAt) * (on >= off ? 1.0 : -1.0);
    return past > 0.0 || (past == 0.0 && *switchAt == on) ? 1.0 : 0.0;
  }
  if (on == off) return signal >= on ? 1.0 : 0.0;  // zero width: a switch
  return shape(profile, (signal - off) / (on - off));
}

}  // namespace hqp
