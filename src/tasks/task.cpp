#include "hqp/tasks/task.hpp"

namespace hqp {

void TaskRows::resize(int dim, int nv) {
  J.setZero(dim, nv);
  drift.setZero(dim);
  lower.setZero(dim);
  upper.setZero(dim);
}

Task::Task(std::string name, int dim, int nv) : name_(std::move(name)) {
  rows_.resize(dim, nv);
  error_.setZero(dim);
}

}  // namespace hqp
