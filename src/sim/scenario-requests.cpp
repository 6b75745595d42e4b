#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "scenario-setup.hpp"
#include "yaml-doc.hpp"

namespace hqp::scenario {

namespace {

// A lift or place request's own fields (r at `where`) into q: the contact,
// its hold and free tasks (q.task, q.other), the centre-of-mass task that
// shifts (named, or the file's only one; null: none) and the durations.
void loadContactChange(const Doc& doc, const YAML::Node& r, const std::string& where, Scenario& sc, Request& q,
                       const RunOptions& opt) {
  q.contact = doc.as<std::string>(doc.req(r, "contact", where), where + ".contact");
  if (sc.controller->contacts().find(q.contact) < 0) {
    std::string known;
    for (const ContactSettings& c : sc.settings.contacts) known += (known.empty() ? "" : ", ") + c.name;
    doc.fail(r["contact"], where + ".contact", "unknown contact '" + q.contact + "' (contacts: " + known + ")");
  }
  q.task = doc.as<std::string>(doc.req(r, "hold", where), where + ".hold");
  q.other = doc.as<std::string>(doc.req(r, "free", where), where + ".free");
  for (const auto& [key, name] : {std::pair<const char*, const std::string&>{"hold", q.task}, {"free", q.other}}) {
    const TaskEntry* e = sc.find(name);
    if (!e) doc.fail(r[key], where + "." + key, "unknown task '" + name + "'");
    if (e->singular) doc.fail(r[key], where + "." + key, "a split task (singularity) cannot be a contact's task");
  }
  if (q.task == q.other) doc.fail(r["free"], where + ".free", "the same task as hold");
  if (const YAML::Node c = r["com"]) {
    if (!c.IsNull()) {
      q.com = doc.as<std::string>(c, where + ".com");
      const TaskEntry* e = sc.find(q.com);
      if (!e || !e->com) doc.fail(c, where + ".com", "'" + q.com + "' is not a centre-of-mass task of the file");
    }
  } else {
    for (const TaskEntry& e : sc.tasks)
      if (e.com) {
        if (!q.com.empty())
          doc.fail(r, where + ".com", "several centre-of-mass tasks: name the one that shifts (or com: null)");
        q.com = e.name;
      }
  }
  if (!q.com.empty() && sc.task(q.com).motionEnd() + sc.dt > q.at) {
    if (sc.task(q.com).motion.empty())
      doc.fail(r["at"], where + ".at", "a contact change that shifts the centre of mass starts after the first tick");
    doc.fail(r["at"], where + ".at",
             "the centre-of-mass task '" + q.com + "' follows its motion until " +
                 std::to_string(sc.task(q.com).motionEnd()) + " s; a contact change that shifts it starts after");
  }
  auto seconds = [&](const char* key, double def) {
    const double v = doc.num(r, key, def, where);
    if (v < 0.0) doc.fail(r[key], where + "." + key, "must be >= 0");
    return v;
  };
  const ContactChange how;
  q.duration = opt.noTransition ? 0.0 : seconds("duration", how.duration);
  q.taskDuration = opt.noTransition ? 0.0 : seconds("task_duration", how.taskDuration);
  q.shiftDuration = seconds("shift_duration", how.shiftDuration);  // a reference's motion: kept without transitions
}

}  // namespace

std::vector<Request> loadRequests(const Doc& doc, const YAML::Node& root, Scenario& sc,
                                  std::vector<std::vector<std::string>> planStack, const RunOptions& opt) {
  const double duration = sc.duration, rate = sc.rate;
  auto findTask = [&](const std::string& name, const YAML::Node& where, const std::string& field) -> TaskEntry& {
    if (TaskEntry* e = sc.find(name)) return *e;
    doc.fail(where, field, "unknown task '" + name + "'");
  };
  // Each request checked where it stands, then the plan replayed in order
  // (queued requests start in order): the stack each one will see.
  std::vector<Request> requests;
  std::vector<YAML::Node> requestNodes;
  if (const YAML::Node rn = root["transitions"]) {
    if (!rn.IsSequence()) doc.fail(rn, "transitions", "expected a list of requests");
    for (std::size_t i = 0; i < rn.size(); ++i) {
      const YAML::Node r = rn[i];
      const std::string where = "transitions[" + std::to_string(i) + "]";
      Request q;
      q.line = r.Mark().line + 1;
      q.where = where;
      q.type = doc.as<std::string>(doc.req(r, "type", where), where + ".type");
      if (q.type == "reorder")
        doc.only(r, where, {"at", "type", "duration", "profile", "order"});
      else if (q.type == "insert")
        doc.only(r, where, {"at", "type", "duration", "profile", "task", "level", "new_level"});
      else if (q.type == "remove")
        doc.only(r, where, {"at", "type", "duration", "profile", "task"});
      else if (q.type == "replace")
        doc.only(r, where, {"at", "type", "duration", "profile", "task", "with"});
      else if (q.type == "lift" || q.type == "place")
        doc.only(
            r, where,
            {"at", "type", "duration", "profile", "contact", "hold", "free", "com", "shift_duration", "task_duration"});
      else
        doc.fail(r["type"], where + ".type",
                 "unknown request '" + q.type + "' (insert, remove, replace, reorder, lift, place)");
      q.at = doc.number(doc.req(r, "at", where), where + ".at");
      if (q.at < 0.0 || q.at >= duration)
        doc.fail(r["at"], where + ".at", "must be within [0, " + std::to_string(duration) + ") s, the run's duration");
      const double d = doc.num(r, "duration", 1.0, where);
      if (d < 0.0) doc.fail(r["duration"], where + ".duration", "must be >= 0");
      q.duration = opt.noTransition ? 0.0 : d;
      q.profile = doc.profile(r, where);
      q.tick = std::lround(q.at * rate);
      if (q.type == "lift" || q.type == "place") {
        loadContactChange(doc, r, where, sc, q, opt);
      } else if (q.type == "reorder") {
        const YAML::Node o = doc.req(r, "order", where);
        if (!o.IsSequence()) doc.fail(o, where + ".order", "expected a list of levels (lists of task names)");
        for (std::size_t k = 0; k < o.size(); ++k) {
          if (!o[k].IsSequence() || o[k].size() == 0)
            doc.fail(o[k], where + ".order[" + std::to_string(k) + "]", "expected a non-empty list of task names");
          std::vector<std::string> lv;
          for (std::size_t j = 0; j < o[k].size(); ++j) {
            const std::string name = doc.as<std::string>(o[k][j], where + ".order");
            findTask(name, o[k][j], where + ".order");
            lv.push_back(name);
          }
          q.order.push_back(lv);
        }
      } else {
        q.task = doc.as<std::string>(doc.req(r, "task", where), where + ".task");
        if (findTask(q.task, r["task"], where + ".task").singular)
          doc.fail(r["task"], where + ".task", "a split task (singularity) can be reordered, not " + q.type + "d");
        q.level = doc.get<int>(r, "level", 0, where);
        q.newLevel = doc.get<bool>(r, "new_level", true, where);
        if (q.type == "replace") {
          q.other = doc.as<std::string>(doc.req(r, "with", where), where + ".with");
          if (findTask(q.other, r["with"], where + ".with").singular)
            doc.fail(r["with"], where + ".with", "a split task (singularity) cannot replace another");
        }
      }
      requests.push_back(q);
      requestNodes.push_back(r);
    }
  }
  std::vector<std::size_t> planOrder(requests.size());
  for (std::size_t i = 0; i < planOrder.size(); ++i) planOrder[i] = i;
  std::stable_sort(planOrder.begin(), planOrder.end(),
                   [&](std::size_t a, std::size_t b) { return requests[a].tick < requests[b].tick; });
  {
    auto holds = [&](const std::string& name) { return levelOfName(planStack, name) >= 0; };
    auto shown = [&] {
      std::string out = "[";
      for (std::size_t k = 0; k < planStack.size(); ++k) {
        out += k ? ", [" : "[";
        for (std::size_t j = 0; j < planStack[k].size(); ++j) out += (j ? ", " : "") + planStack[k][j];
        out += "]";
      }
      return out + "]";
    };
    std::vector<bool> on(sc.settings.contacts.size(), true);  // the contacts' plan: on (γ > 0) or off
    for (std::size_t i : planOrder) {
      const Request& q = requests[i];
      const YAML::Node& r = requestNodes[i];
      const std::string where = "transitions[" + std::to_string(i) + "]";
      const std::string then = "; the stack then holds " + shown();
      if (q.type == "lift" || q.type == "place") {
        // The task swap of a contact change: hold -> free (lift) or back (place).
        const bool lift = q.type == "lift";
        const std::size_t c = sc.controller->contacts().find(q.contact);
        if (on[c] != lift)
          doc.fail(r["contact"], where + ".contact",
                   "contact '" + q.contact + "' is " +
                       (lift ? "off by then (lifted before)" : "on by then (not lifted before)"));
        if (lift && std::count(on.begin(), on.end(), true) < 2)
          doc.fail(r["contact"], where + ".contact",
                   "lifting '" + q.contact + "' would leave no contact on to stand on");
        const std::string& leaving = lift ? q.task : q.other;
        const std::string& coming = lift ? q.other : q.task;
        const char* leavingKey = lift ? "hold" : "free";
        if (!holds(leaving))
          doc.fail(r[leavingKey], where + "." + leavingKey, "task '" + leaving + "' is not in the stack" + then);
        if (holds(coming))
          doc.fail(r[lift ? "free" : "hold"], where + "." + (lift ? "free" : "hold"),
                   "task '" + coming + "' is already in the stack" + then);
        if (!q.com.empty() && !holds(q.com))
          doc.fail(r["com"] ? r["com"] : r, where + ".com",
                   "the centre-of-mass task '" + q.com + "' is not in the stack" + then);
        for (auto& lv : planStack) std::replace(lv.begin(), lv.end(), leaving, coming);
        on[c] = !lift;
      } else if (q.type == "insert") {
        if (holds(q.task)) doc.fail(r["task"], where + ".task", "task '" + q.task + "' is already in the stack" + then);
        const int top = static_cast<int>(planStack.size()) - (q.newLevel ? 0 : 1);
        if (q.level < 0 || q.level > top)
          doc.fail(r["level"] ? r["level"] : r, where + ".level",
                   "level " + std::to_string(q.level) + " out of range [0, " + std::to_string(top) + "]" + then);
        if (q.newLevel)
          planStack.insert(planStack.begin() + q.level, std::vector<std::string>{q.task});
        else
          planStack[q.level].push_back(q.task);
      } else if (q.type == "remove" || q.type == "replace") {
        if (!holds(q.task)) doc.fail(r["task"], where + ".task", "task '" + q.task + "' is not in the stack" + then);
        if (q.type == "replace" && holds(q.other))
          doc.fail(r["with"], where + ".with", "task '" + q.other + "' is already in the stack" + then);
        for (auto it = planStack.begin(); it != planStack.end(); ++it) {
          auto pos = std::find(it->begin(), it->end(), q.task);
          if (pos == it->end()) continue;
          if (q.type == "replace") {
            *pos = q.other;
          } else {
            it->erase(pos);
            if (it->empty()) planStack.erase(it);
          }
          break;
        }
        if (planStack.empty()) doc.fail(r, where, "removes the last task of the stack");
      } else {
        std::vector<std::string> have, want;
        for (const auto& lv : planStack) have.insert(have.end(), lv.begin(), lv.end());
        for (const auto& lv : q.order) want.insert(want.end(), lv.begin(), lv.end());
        std::sort(have.begin(), have.end());
        std::sort(want.begin(), want.end());
        if (have != want)
          doc.fail(r["order"], where + ".order", "must hold exactly the tasks of the stack, once each" + then);
        // A split task's singular part is state-driven: it cannot rise with
        // the reorder, so a split task keeps its rank.
        for (const std::string& a : have) {
          if (!findTask(a, r, where).singular) continue;
          for (const std::string& b : have) {
            if (a == b) continue;
            const int before = levelOfName(planStack, a) - levelOfName(planStack, b),
                      after = levelOfName(q.order, a) - levelOfName(q.order, b);
            if ((before > 0) != (after > 0) || (before == 0) != (after == 0))
              doc.fail(r["order"], where + ".order",
                       "task '" + a +
                           "' is split against singularities and keeps its rank in a reorder; here it "
                           "would move against '" +
                           b + "'" + then);
          }
        }
        planStack = q.order;
      }
    }
  }
  std::vector<Request> sorted;
  for (std::size_t i : planOrder) sorted.push_back(requests[i]);
  requests = sorted;
  return requests;
}

}  // namespace hqp::scenario
