// InverseDynamics::liftContact / placeContact: a contact change as one
// request, its phases (centre-of-mass shift, γ ramp, hold/free task swap)
// moved by every step().
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "hqp/formulations/inverse-dynamics.hpp"

namespace hqp {

namespace {
bool inStack(const std::vector<std::vector<std::string>>& order, const std::string& name) {
  for (const auto& level : order)
    if (std::find(level.begin(), level.end(), name) != level.end()) return true;
  return false;
}
}  // namespace

namespace {
[[noreturn]] void refuse(bool lift, const std::string& contact, const std::string& what) {
  throw std::invalid_argument(std::string(lift ? "liftContact" : "placeContact") + " '" + contact + "': " + what);
}
}  // namespace

void InverseDynamics::checkRequest(int i, const Task& inStackTask, const std::shared_ptr<Task>& other,
                                   const ContactChange& how, double t, bool lift) const {
  const std::string& name = contacts_.settings(i).name;
  if (!std::isfinite(t)) refuse(lift, name, "t is not finite");
  for (const auto& [field, value] : {std::pair{"shiftDuration", how.shiftDuration}, std::pair{"duration", how.duration},
                                     std::pair{"taskDuration", how.taskDuration}})
    if (!std::isfinite(value) || value < 0.0) refuse(lift, name, std::string(field) + " must be finite and >= 0");
  if (!other) refuse(lift, name, lift ? "no free task" : "no hold task");
  if (other.get() == &inStackTask) refuse(lift, name, "the same task holds and frees the contact");
}

void InverseDynamics::checkStart(int i, const Task& inStackTask, const ContactChange& how, bool lift) const {
  const std::string& name = contacts_.settings(i).name;
  const double gamma = contacts_.activation(i);
  if (lift && gamma <= 0.0) refuse(lift, name, "the contact is off (activation 0)");
  if (!lift && gamma > 0.0) refuse(lift, name, "the contact is on (activation " + std::to_string(gamma) + ")");
  const auto stack = order();
  if (!inStack(stack, inStackTask.name())) refuse(lift, name, "task '" + inStackTask.name() + "' is not in the stack");
  if (!how.com) return;
  if (!inStack(stack, how.com->name()))
    refuse(lift, name, "centre-of-mass task '" + how.com->name() + "' is not in the stack");
  if (!stepped_) refuse(lift, name, "a centre-of-mass shift needs a step() first (the contacts' positions)");
  bool stays = false;
  for (int j = 0; j < contacts_.count(); ++j) stays |= j != i && contacts_.activation(j) > 0.0;
  if (lift && !stays) refuse(lift, name, "no other contact is on to carry the robot");
}

Eigen::Vector2d InverseDynamics::supportCentroid(int without) const {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int count = 0;
  for (int j = 0; j < contacts_.count(); ++j) {
    if (j == without || !(contacts_.activation(j) > 0.0)) continue;
    sum += robot_.framePose(data_, contacts_.frame(j)).translation.head<2>();
    ++count;
  }
  return count ? Eigen::Vector2d(sum / count) : sum;
}

void InverseDynamics::startShift(Change& c, int without, double t) {
  c.phase = ContactPhase::Shifting;
  c.phaseStart = t;
  c.from = c.how.com->reference().position.head<2>();
  c.to = supportCentroid(without);
}

void InverseDynamics::moveCom(Change& c, double t) {
  const double T = c.how.shiftDuration;
  const double s = T > 0.0 ? std::clamp((t - c.phaseStart) / T, 0.0, 1.0) : 1.0;
  const Eigen::Vector2d way = c.to - c.from;
  CenterOfMassReference ref = c.how.com->reference();
  ref.position.head<2>() = c.from + shape(Profile::Quintic, s) * way;
  const bool moving = T > 0.0 && s < 1.0;
  ref.velocity.head<2>() =
      moving ? Eigen::Vector2d(shapeSlope(Profile::Quintic, s) / T * way) : Eigen::Vector2d::Zero();
  ref.acceleration.head<2>() =
      moving ? Eigen::Vector2d(shapeCurvature(Profile::Quintic, s) / (T * T) * way) : Eigen::Vector2d::Zero();
  c.how.com->setReference(ref);
}

void InverseDynamics::liftContact(const std::string& contact, const Task& hold, std::shared_ptr<Task> free, double t,
                                  const ContactChange& how) {
  requestChange(contactIndex(contact), true, hold, std::move(free), t, how);
}

void InverseDynamics::placeContact(const std::string& contact, const Task& free, std::shared_ptr<Task> hold, double t,
                                   const ContactChange& how) {
  requestChange(contactIndex(contact), false, free, std::move(hold), t, how);
}

void InverseDynamics::requestChange(int i, bool lift, const Task& inStackTask, std::shared_ptr<Task> other, double t,
                                    const ContactChange& how) {
  checkRequest(i, inStackTask, other, how, t, lift);
  PendingChange p{lift, &inStackTask, std::move(other), how, t};
  if (changes_[i].phase != ContactPhase::Idle || ramps_[i] || !pending_[i].empty()) {
    pending_[i].push_back(std::move(p));
    return;
  }
  startChange(i, p, t);
}

// Starts a change whose request checked out (throws, changing nothing, when it is not valid now).
void InverseDynamics::startChange(int i, const PendingChange& p, double t) {
  checkStart(i, *p.inStack, p.how, p.lift);
  const std::string& contact = contacts_.settings(i).name;
  Change c;
  c.lift = p.lift;
  c.how = p.how;
  c.phaseStart = t;
  if (p.lift) {
    c.leaving = p.inStack;
    c.coming = p.other;
    if (p.how.com) {
      startShift(c, i, t);
    } else {
      releaseContact(contact, t, p.how.duration, p.how.profile);
      c.phase = ContactPhase::Releasing;
    }
  } else {
    replace(*p.inStack, p.other, t, p.how.taskDuration, p.how.profile);  // throws before anything changed
    engageContact(contact, t, p.how.duration, p.how.profile);
    c.phase = ContactPhase::Engaging;
  }
  changes_[i] = std::move(c);
}

int InverseDynamics::queuedContactChanges(const std::string& contact) const {
  return static_cast<int>(pending_[contactIndex(contact)].size());
}

ContactPhase InverseDynamics::contactPhase(const std::string& contact) const {
  return changes_[contactIndex(contact)].phase;
}

void InverseDynamics::advanceChanges(double t) {
  tookUpContactRequest_ = false;
  for (int i = 0; i < contacts_.count(); ++i) {
    // A queued change whose turn has come: the contact is free and its time reached.
    while (changes_[i].phase == ContactPhase::Idle && !ramps_[i] && !pending_[i].empty() &&
           t >= pending_[i].front().t) {
      const PendingChange p = pending_[i].front();
      pending_[i].erase(pending_[i].begin());
      tookUpContactRequest_ = true;
      try {
        startChange(i, p, t);
      } catch (const std::logic_error& e) {  // invalid_argument from the checks, logic_error from the stack
        droppedChanges_.push_back(std::string(e.what()) + " (at its turn, t = " + std::to_string(t) + " s)");
      }
    }
    Change& c = changes_[i];
    switch (c.phase) {
      case ContactPhase::Idle: break;
      case ContactPhase::Shifting:
        moveCom(c, t);
        if (t >= c.phaseStart + c.how.shiftDuration) {
          if (c.lift) {
            releaseContact(contacts_.settings(i).name, t, c.how.duration, c.how.profile);
            c.phase = ContactPhase::Releasing;
            c.phaseStart = t;
          } else {
            c = Change{};
          }
        }
        break;
      case ContactPhase::Releasing:
        if (!ramps_[i]) {  // γ reached 0 at the last step
          tookUpContactRequest_ = true;
          try {
            replace(*c.leaving, c.coming, t, c.how.taskDuration, c.how.profile);
            c.phase = ContactPhase::Freeing;
            c.phaseStart = t;
          } catch (const std::logic_error& e) {  // the hold task left the stack meanwhile: nothing to swap
            droppedChanges_.push_back(std::string(e.what()) + " (the task swap, t = " + std::to_string(t) + " s)");
            c = Change{};
          }
        }
        break;
      case ContactPhase::Freeing:
        if (t >= c.phaseStart + c.how.taskDuration) c = Change{};
        break;
      case ContactPhase::Engaging:
        if (!ramps_[i] && t >= c.phaseStart + c.how.taskDuration) {
          if (c.how.com)
            startShift(c, -1, t);
          else
            c = Change{};
        }
        break;
    }
  }
}

}  // namespace hqp
