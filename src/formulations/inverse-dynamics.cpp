#include "hqp/formulations/inverse-dynamics.hpp"

#include "../multiversion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hqp {

namespace {
// Hard rows: the unactuated base's six (floating base), the actuated
// joints' torque limits, the acceleration limits.
int baseRowsOf(const RobotModel& robot) { return robot.floatingBase() ? 6 : 0; }
int torqueRowsOf(const RobotModel& robot, const IdSettings& s) { return s.torqueLimits ? robot.actuatedDofs() : 0; }

int hardRowsOf(const RobotModel& robot, const IdSettings& s, const Contacts& c) {
  if (s.accelerationLimit.size() != 0 && s.accelerationLimit.size() != robot.nv())
    throw std::invalid_argument("IdSettings.accelerationLimit has size " + std::to_string(s.accelerationLimit.size()) +
                                ", expected nv = " + std::to_string(robot.nv()));
  return baseRowsOf(robot) + torqueRowsOf(robot, s) + static_cast<int>(s.accelerationLimit.size()) + c.coneRows();
}

// One name per hard row, in fillHard's order.
std::vector<std::string> hardRowNamesOf(const RobotModel& robot, const IdSettings& s, const Contacts& c) {
  std::vector<std::string> dof(robot.nv());
  for (const JointInfo& j : robot.joints())
    for (int k = 0; k < j.nv; ++k) dof[j.idxV + k] = j.nv == 1 ? j.name : j.name + "[" + std::to_string(k) + "]";
  for (std::size_t k = 0; k < dof.size(); ++k)
    if (dof[k].empty()) dof[k] = "v[" + std::to_string(k) + "]";
  std::vector<std::string> names;
  if (baseRowsOf(robot) > 0)
    for (const char* axis : {"force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z"})
      names.push_back(std::string("base_dynamics.") + axis);
  for (int k = baseRowsOf(robot); k < baseRowsOf(robot) + torqueRowsOf(robot, s); ++k)
    names.push_back("torque_limit." + dof[k]);
  for (int k = 0; k < s.accelerationLimit.size(); ++k) names.push_back("acceleration_limit." + dof[k]);
  c.coneRowNames(names);
  return names;
}

const char* hardNameOf(const RobotModel& robot, const IdSettings& s) {
  return !s.torqueLimits && robot.floatingBase() ? "base_dynamics" : "torque_limits";
}
}  // namespace

InverseDynamics::InverseDynamics(RobotModel robot, const std::vector<StackLevel>& levels,
                                 TransitionStack::SolverFactory solver, IdSettings settings)
    : InverseDynamics(robot, levels, std::move(solver), settings, Contacts(robot, settings.contacts)) {}

InverseDynamics::InverseDynamics(const RobotModel& robot, const std::vector<StackLevel>& levels,
                                 TransitionStack::SolverFactory solver, IdSettings settings, Contacts contacts)
    : Formulation(robot, levels, std::move(solver), Derivative::Acceleration, hardRowsOf(robot, settings, contacts),
                  hardNameOf(robot, settings), settings.jointBounds, settings.period, contacts.variables(),
                  hardRowNamesOf(robot, settings, contacts)),
      settings_(std::move(settings)),
      contacts_(std::move(contacts)),
      Jc_(Eigen::MatrixXd::Zero(contacts_.variables(), robot_.nv())),
      tau_(Eigen::VectorXd::Zero(robot_.nv())),
      qdd_(Eigen::VectorXd::Zero(robot_.nv())),
      forces_(Eigen::VectorXd::Zero(contacts_.variables())),
      ramps_(contacts_.count()),
      changes_(contacts_.count()),
      pending_(contacts_.count()) {
  const int nv = robot_.nv();
  if (settings_.accelerationLimit.size()) {
    const int r0 = baseRowsOf(robot_) + torqueRowsOf(robot_, settings_);
    Level& hard = stack_.hardRows();
    hard.A.block(r0, 0, nv, nv).setIdentity();
    hard.lower.segment(r0, nv) = -settings_.accelerationLimit;
    hard.upper.segment(r0, nv) = settings_.accelerationLimit;
  }
  const int nf = contacts_.variables();
  if (settings_.eliminateForces && baseRowsOf(robot_) == 6 && nf > 0) {
    elim_.on = true;
    elim_.dep.assign(6, 0);
    elim_.active.assign(contacts_.count(), 0);
    elim_.visited.assign(contacts_.count(), 0);
    elim_.B = Eigen::MatrixXd::Zero(6, nf);
    elim_.pick = Eigen::ColPivHouseholderQR<Eigen::MatrixXd>(6, nf);
    elim_.Bd.resize(6, 6);
    elim_.qr = decltype(elim_.qr)(6, 6);
    elim_.G = Eigen::MatrixXd::Zero(6, nv + nf);
    elim_.D.setZero(6, nv + nf);
    const int most = std::max(stack_.hardRows().rows(), nf);
    elim_.C = Eigen::MatrixXd::Zero(most, 6);
    elim_.u = Eigen::VectorXd::Zero(nv + nf);
    elim_.touched.assign(most, 0);
    elim_.mark.assign(most, 0);
  }
  if (nf > 0 && settings_.forceRegularization) {
    stack_.setBottomRows(nf, "contact_forces");
    Level& bottom = stack_.bottomRows();
    contacts_.fillRegularization(bottom, robot_.nv());
    bottom.lower.setZero();
    bottom.upper.setZero();
  }
}

int InverseDynamics::contactIndex(const std::string& name) const {
  const int i = contacts_.find(name);
  if (i < 0) throw std::invalid_argument("no contact named '" + name + "'");
  return i;
}

Eigen::Vector3d InverseDynamics::contactForce(const std::string& contact) const {
  return contacts_.force(contactIndex(contact), forces_);
}

void InverseDynamics::setContactActivation(const std::string& contact, double gamma) {
  const int i = contactIndex(contact);
  contacts_.setActivation(i, gamma);
  contacts_.uncap(i);
  ramps_[i].reset();
}

void InverseDynamics::rampContact(const std::string& contact, double t, double duration, Profile p, double to) {
  const int i = contactIndex(contact);
  if (!std::isfinite(t) || !std::isfinite(duration) || duration < 0.0)
    throw std::invalid_argument("contact '" + contact + "': t must be finite and duration finite and >= 0");
  ramps_[i] = TimedActivation{t, duration, contacts_.activation(i), to, p};
}

void InverseDynamics::engageContact(const std::string& contact, double t, double duration, Profile p) {
  rampContact(contact, t, duration, p, 1.0);
  contacts_.uncap(contactIndex(contact));
}

void InverseDynamics::releaseContact(const std::string& contact, double t, double duration, Profile p) {
  rampContact(contact, t, duration, p, 0.0);
  contacts_.capAtForces(contactIndex(contact), forces_);
}

bool InverseDynamics::contactChanging(const std::string& contact) const {
  return ramps_[contactIndex(contact)].has_value();
}

double InverseDynamics::contactActivation(const std::string& contact) const {
  return contacts_.activation(contactIndex(contact));
}

SolveStatus InverseDynamics::step(const Eigen::Ref<const Eigen::VectorXd>& q,
                                  const Eigen::Ref<const Eigen::VectorXd>& v, double t) {
  if (!std::isfinite(t)) throw std::invalid_argument("step: t is not finite");
  advanceChanges(t);
  for (int i = 0; i < contacts_.count(); ++i)
    if (ramps_[i]) {
      contacts_.setActivation(i, std::clamp(ramps_[i]->at(t), 0.0, 1.0));
      if (ramps_[i]->finished(t)) ramps_[i].reset();
    }
  // A cold start (the first step, or after one that was not optimal) keeps
  // the base rows: from rest the eliminated problem's active set takes
  // several times the iterations, a warm one as few.
  elim_.now = elim_.on && lastOptimal_;
  const SolveStatus s = assembleAndSolve(q, v, t);
  stepped_ = true;
  lastOptimal_ = s == SolveStatus::Optimal;
  const int nv = robot_.nv();
  qdd_ = stack_.x().head(nv);
  forces_ = stack_.x().tail(contacts_.variables());
  if (elim_.now)
    for (int j = 0; j < elim_.rank; ++j) forces_[elim_.dep[j]] = elim_.D.row(j).dot(stack_.x()) + elim_.d[j];
  tau_.noalias() = data_.M * qdd_;
  tau_ += data_.h;
  tau_.noalias() -= Jc_.transpose() * forces_;
  tau_.head(baseRowsOf(robot_)).setZero();  // held by the hard rows; the base has no actuator
  return s;
}

void InverseDynamics::fillHard(Level& hard) {
  const int base = baseRowsOf(robot_), joints = torqueRowsOf(robot_, settings_);
  const int nv = robot_.nv(), nf = contacts_.variables();
  if (nf > 0) {
    contacts_.jacobian(robot_, data_, Jc_);
    // M q̈ − J_cᵀ f: the rows of the dynamics with the contact forces.
    hard.A.block(0, nv, base, nf) = -Jc_.leftCols(base).transpose();
    hard.A.block(base, nv, joints, nf) = -Jc_.rightCols(joints).transpose();
    const int cones = contacts_.coneRows();
    if (elim_.on) hard.A.bottomRows(cones).setZero();  // the last step's rewriting
    contacts_.fillCones(hard, hard.rows() - cones, nv);
    if (settings_.forceRegularization && (elim_.on || contacts_.hasWrench())) {
      Level& bottom = stack_.bottomRows();
      if (elim_.on) {
        bottom.A.setZero();
        bottom.lower.setZero();
        bottom.upper.setZero();
      }
      contacts_.fillRegularization(bottom, nv);
    }
  }
  if (base > 0) {
    hard.A.block(0, 0, base, nv) = data_.M.topRows(base);
    hard.lower.head(base) = -data_.h.head(base);
    hard.upper.head(base) = -data_.h.head(base);
  }
  if (joints > 0) {
    hard.A.block(base, 0, joints, nv) = data_.M.bottomRows(joints);
    hard.lower.segment(base, joints) = -robot_.effortLimit().tail(joints) - data_.h.tail(joints);
    hard.upper.segment(base, joints) = robot_.effortLimit().tail(joints) - data_.h.tail(joints);
  }
  if (elim_.now) eliminateForces(hard);
}

void InverseDynamics::eliminateForces(Level& hard) {
  Elimination& e = elim_;
  const int nv = robot_.nv();
  // The base rows are M_b q̈ − B f = −h_b: B is minus their force columns.
  auto factorDep = [&] {
    e.Bd.resize(6, e.rank);
    for (int j = 0; j < e.rank; ++j) e.Bd.col(j) = -hard.A.col(nv + e.dep[j]).head<6>();
    e.qr.compute(e.Bd);
    const auto R = e.qr.matrixQR().diagonal().cwiseAbs();
    return e.rank == 0 || R.minCoeff() > 1e-6 * R.maxCoeff();
  };
  bool repick = e.rank < 0;
  for (int i = 0; i < contacts_.count(); ++i) {
    const char on = contacts_.activation(i) > 0.0;
    repick |= on != e.active[i];
    e.active[i] = on;
  }
  if (repick || !factorDep()) {
    for (int i = 0; i < contacts_.count(); ++i) {
      const int c = contacts_.offset(i), m = contacts_.variablesOf(i);
      e.B.middleCols(c, m) = -contacts_.activation(i) * hard.A.block(0, nv + c, 6, m);
    }
    e.pick.compute(e.B);
    e.rank = static_cast<int>(e.pick.rank());
    // Few contact points, few rows to rewrite: the variables of the most
    // active contacts' points in order, each taken where it adds a direction
    // of at least a tenth of its norm; the QR's pivots if that falls short.
    int picked = 0;
    Eigen::Matrix<double, 6, 6> basis;
    for (int pass = 0; pass < contacts_.count() && picked < e.rank; ++pass) {
      int best = -1;  // the contact not yet visited of the largest γ
      for (int i = 0; i < contacts_.count(); ++i)
        if (e.active[i] && !e.visited[i] && (best < 0 || contacts_.activation(i) > contacts_.activation(best)))
          best = i;
      if (best < 0) break;
      e.visited[best] = 1;
      for (int v = contacts_.offset(best); v < contacts_.offset(best) + contacts_.variablesOf(best) && picked < e.rank;
           ++v) {
        Eigen::Matrix<double, 6, 1> b = e.B.col(v), w = b;
        for (int k = 0; k < picked; ++k) w -= basis.col(k).dot(w) * basis.col(k);
        if (!(w.norm() > 0.1 * b.norm())) continue;
        basis.col(picked) = w.normalized();
        e.dep[picked++] = v;
      }
    }
    std::fill(e.visited.begin(), e.visited.end(), 0);
    if (picked < e.rank)
      for (int j = 0; j < e.rank; ++j) e.dep[j] = e.pick.colsPermutation().indices()[j];
    factorDep();
  }
  if (e.rank == 0) return;
  const Eigen::Matrix<double, 6, 6> Q = e.qr.householderQ(), Qt = Q.transpose();
  // Rows < ρ: R11 f_d = G' x − g, G' the rows without f_d's columns:
  // D = W A_b with W = R11⁻¹ Q1ᵀ (6 x 6, rows past ρ 0), f_d's columns 0.
  const auto& QR = e.qr.matrixQR();
  Eigen::Matrix<double, 6, 6> W = Eigen::Matrix<double, 6, 6>::Zero();
  for (int i = e.rank - 1; i >= 0; --i) {  // back substitution, row by row
    W.row(i) = Qt.row(i);
    for (int j = i + 1; j < e.rank; ++j) W.row(i) -= QR(i, j) * W.row(j);
    W.row(i) /= QR(i, i);
  }
  for (int c = 0; c < e.D.cols(); ++c) e.D.col(c) = W * hard.A.col(c).head<6>();  // fixed 6 x 6: unrolled
  for (int j = 0; j < e.rank; ++j) e.D.col(nv + e.dep[j]).setZero();
  e.d = -(W * hard.lower.head<6>());
  // Rows >= ρ: Qᵀ's rows past ρ times the base rows; no force of a contact
  // on moves them (their force part on those columns is rounding), the
  // forces of contacts off stay.
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  if (e.rank < 6) {
    for (int c = 0; c < e.G.cols(); ++c) e.G.col(c) = Qt * hard.A.col(c).head<6>();
    g = Qt * hard.lower.head<6>();
    for (int i = 0; i < contacts_.count(); ++i)
      if (e.active[i]) e.G.block(e.rank, nv + contacts_.offset(i), 6 - e.rank, contacts_.variablesOf(i)).setZero();
  }
  for (int i = 0; i < 6; ++i) {
    if (i < e.rank) {
      hard.A.row(i).setZero();
      hard.lower[i] = -std::numeric_limits<double>::infinity();
      hard.upper[i] = std::numeric_limits<double>::infinity();
    } else {
      hard.A.row(i) = e.G.row(i);
      hard.lower[i] = hard.upper[i] = g[i];
    }
  }
  substituteForces(hard, 6);
  if (settings_.forceRegularization) substituteForces(stack_.bottomRows(), 0);
}

namespace {
// Rows rows[0..t) of A (column-major, lda; n columns) += C D: C (t x rho,
// column-major, ldC), D (rho x n, row-major). Per row the combination of
// D's rows (contiguous, vectorised), then added along the row; plain loops,
// where Eigen's products cost more in dispatch at these sizes. u: n entries.
HQP_MULTIVERSION void addCombinations(double* A, long lda, int n, const int* rows, int t, const double* C, long ldC,
                                      int rho, const double* D, double* __restrict u) {
  for (int i = 0; i < t; ++i) {
    const double c0 = C[i];
    for (int col = 0; col < n; ++col) u[col] = c0 * D[col];
    for (int j = 1; j < rho; ++j) {
      const double cj = C[i + j * ldC];
      const double* __restrict Dj = D + static_cast<long>(j) * n;
      for (int col = 0; col < n; ++col) u[col] += cj * Dj[col];
    }
    double* a = A + rows[i];
    for (int col = 0; col < n; ++col) a[col * lda] += u[col];
  }
}
}  // namespace

void InverseDynamics::substituteForces(Level& level, int firstRow) {
  Elimination& e = elim_;
  const int nv = robot_.nv(), rho = e.rank;
  // A row a x with f_d coefficients c: (a' + c D) x + c d, a' without them.
  // Only the rows on f_d change: a contact's cones and the torques of the
  // joints it moves.
  const int m = level.rows() - firstRow;
  std::fill(e.mark.begin(), e.mark.begin() + m, 0);
  for (int j = 0; j < rho; ++j) {  // the rows on f_d: f_d's columns are contiguous
    const double* col = level.A.col(nv + e.dep[j]).data() + firstRow;
    for (int r = 0; r < m; ++r) e.mark[r] |= col[r] != 0.0;
  }
  int t = 0;
  for (int r = 0; r < m; ++r)
    if (e.mark[r]) e.touched[t++] = firstRow + r;
  for (int j = 0; j < rho; ++j) {
    double* col = level.A.col(nv + e.dep[j]).data();
    for (int i = 0; i < t; ++i) {
      e.C(i, j) = col[e.touched[i]];
      col[e.touched[i]] = 0.0;
    }
  }
  for (int i = 0; i < t; ++i) {
    const int r = e.touched[i];
    const double shift = e.C.row(i).head(rho).dot(e.d.head(rho));
    level.lower[r] -= shift;  // ±∞ stays
    level.upper[r] -= shift;
  }
  addCombinations(level.A.data(), level.A.outerStride(), static_cast<int>(level.A.cols()), e.touched.data(), t,
                  e.C.data(), e.C.rows(), rho, e.D.data(), e.u.data());
}

}  // namespace hqp
