#pragma once
// Activation profiles and the two ways β moves: with time (a request with a
// start and a duration) or with the state (a signal crossing a buffer).

#include <optional>
#include <string_view>

namespace hqp {

/// s ∈ [0, 1] ↦ [0, 1], monotone, 0 ↦ 0, 1 ↦ 1.
enum class Profile {
  Linear,   ///< s
  Cubic,    ///< 3s² − 2s³ (the paper's); zero slope at both ends
  Quintic,  ///< 10s³ − 15s⁴ + 6s⁵; zero slope and curvature at both ends
  Sigmoid,  ///< tanh sigmoid, normalised to hit 0 and 1 exactly
};

/// The profile's value at s (clamped to [0, 1]).
double shape(Profile p, double s);
/// d shape / ds at s (clamped); for tests and rate bounds.
double shapeSlope(Profile p, double s);
/// d² shape / ds² at s (clamped): for accelerations of trajectories along a profile.
double shapeCurvature(Profile p, double s);
const char* toString(Profile p);
/// "linear" | "cubic" | "quintic" | "sigmoid"; throws std::invalid_argument.
Profile profileFromName(std::string_view name);

/// β moving from `from` to `to` over [start, start + duration] (s).
/// duration 0 is a switch at `start`.
struct TimedActivation {
  double start = 0.0;
  double duration = 1.0;
  double from = 0.0;
  double to = 1.0;
  Profile profile = Profile::Cubic;

  double at(double t) const;
  bool finished(double t) const { return t >= start + duration; }
  /// Time left at t (s), 0 once finished.
  double remaining(double t) const;
};

/// State-driven β, the one activation of every avoidance task (joint limits,
/// obstacles, a split task's singular part): 0 while the signal is at or
/// beyond `off`, 1 at or beyond `on`, the profile in between. Either
/// direction: off < on (β rises as the signal grows) or off > on (β rises as
/// it falls). off == on is a switch: β = 1 once signal >= on.
struct BufferActivation {
  BufferActivation() = default;
  BufferActivation(double off_, double on_, Profile profile_ = Profile::Cubic)
      : off(off_), on(on_), profile(profile_) {}

  double off = 0.0;
  double on = 1.0;
  Profile profile = Profile::Cubic;
  /// No buffer (for comparisons with the continuous activation): β switches
  /// between 0 and 1 where the signal passes `switchAt` (off or on: where
  /// the avoidance is to engage); at `switchAt` itself β is the profile's
  /// value there.
  std::optional<double> switchAt;

  double at(double signal) const;
  /// The same buffer switched at `edge`, or left continuous.
  BufferActivation switchedAt(bool abrupt, double edge) const {
    BufferActivation a = *this;
    if (abrupt) a.switchAt = edge;
    return a;
  }
};

}  // namespace hqp
