#include "pcvpc/procman/script_runner.hpp"

#include <stdexcept>

namespace pcvpc::procman {

ScriptRunner::ScriptRunner(ProcessManager& manager, const std::string& script_name)
    : manager_(manager) {
  const Script* s = manager_.config().findScript(script_name);
  if (s == nullptr) {
    std::string known;
    for (const auto& sc : manager_.config().scripts) known += (known.empty() ? "" : ", ") + sc.name;
    throw std::invalid_argument("no script \"" + script_name + "\" in " + manager_.config().file +
                                " (scripts: " + (known.empty() ? "none" : known) + ")");
  }
  stack_.push_back({s, 0});
}

std::string ScriptRunner::current() const {
  if (action_ == nullptr || action_script_ == nullptr) return "";
  return "script \"" + action_script_->name + "\": " + action_->describe();
}

ScriptRunner::Result ScriptRunner::fail(const std::string& why) {
  error_ = current() + " (line " + std::to_string(action_->where.line) + "): " + why;
  result_ = Result::kFailed;
  manager_.event("script failed: " + error_);
  return result_;
}

void ScriptRunner::begin(const ScriptAction& a) {
  action_ = &a;
  action_script_ = stack_.back().script;
  waiting_ = Waiting::kNone;
  targets_.clear();
  generations_.clear();
  manager_.event(current());
  using Type = ScriptAction::Type;
  switch (a.type) {
    case Type::kStart:
    case Type::kStop:
    case Type::kRestart:
    case Type::kWaitStatus:
      targets_ = manager_.config().commandsIn(a.target, a.name);
      for (std::size_t i : targets_) generations_.push_back(manager_.generation(i));
      if (a.type == Type::kStart) manager_.start(a.target, a.name);
      if (a.type == Type::kStop) manager_.stop(a.target, a.name);
      if (a.type == Type::kRestart) manager_.restart(a.target, a.name);
      if (a.wait == WaitFor::kRunning) waiting_ = Waiting::kRunning;
      if (a.wait == WaitFor::kStopped) waiting_ = Waiting::kStopped;
      break;
    case Type::kWaitMs:
      waiting_ = Waiting::kTime;
      wait_until_ = Clock::now() + std::chrono::milliseconds(a.ms);
      break;
    case Type::kRunScript:
      stack_.push_back({manager_.config().findScript(a.name), 0});
      break;
  }
}

ScriptRunner::Result ScriptRunner::checkWait() {
  switch (waiting_) {
    case Waiting::kNone:
      break;
    case Waiting::kTime:
      if (Clock::now() < wait_until_) return Result::kRunning;
      break;
    case Waiting::kStopped:
      for (std::size_t i : targets_) {
        if (!manager_.isStopped(i)) return Result::kRunning;
      }
      break;
    case Waiting::kRunning:
      for (std::size_t k = 0; k < targets_.size(); ++k) {
        const std::size_t i = targets_[k];
        const ProcState s = manager_.state(i);
        if (s == ProcState::kRunning || manager_.generation(i) > generations_[k]) continue;
        const std::string& name = manager_.config().commands[i].name;
        if (s == ProcState::kFailed) {
          return fail("command \"" + name +
                      "\" failed to start: " + manager_.status()[i].last_error);
        }
        if ((s == ProcState::kStopped || s == ProcState::kExited) && !manager_.wantsToRun(i)) {
          return fail("command \"" + name + "\" is " + stateName(s) + " and will not run");
        }
        return Result::kRunning;  // respawn-wait or stopping before a restart: keep waiting
      }
      break;
  }
  waiting_ = Waiting::kNone;
  return Result::kDone;
}

ScriptRunner::Result ScriptRunner::step() {
  if (result_ != Result::kRunning) return result_;
  for (;;) {
    const Result w = checkWait();
    if (w != Result::kDone) return w;
    while (!stack_.empty() && stack_.back().next >= stack_.back().script->actions.size()) {
      stack_.pop_back();
    }
    if (stack_.empty()) {
      manager_.event("script completed");
      action_ = nullptr;
      result_ = Result::kDone;
      return result_;
    }
    Frame& f = stack_.back();
    const ScriptAction& a = f.script->actions[f.next++];
    begin(a);
  }
}

}  // namespace pcvpc::procman
