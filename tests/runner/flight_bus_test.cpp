// What a node accepts. One flight per bus: two lockstep stacks whose buses carry each other's
// messages both fly exactly as each flies alone (oracle: the CONTROL stream of the same flight on
// a bus of its own, bit for bit), and every participant counts the other's messages as foreign.
// Clocks no input can hijack: each node under the LCM process runner, fed first only messages
// stamped 0, 1 us, -1 and INT64_MAX and then valid ones, keeps running, keeps its clock and
// serves the valid ones (before the vote, such stamps moved its clock to 1970 and the runner
// exited).
#include <gtest/gtest.h>

#include <condition_variable>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "pcvpc/controller/controller_node.hpp"
#include "pcvpc/estimator/estimator_node.hpp"
#include "pcvpc/perception/perception_node.hpp"
#include "pcvpc/runner/fault_injection.hpp"
#include "pcvpc/runner/trial.hpp"
#include "pcvpc/sim/scenario.hpp"
#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/lcm_binding.hpp"

namespace pcvpc::runner {
namespace {

using Bytes = std::vector<std::uint8_t>;

TrialConfig gateReach(std::uint64_t seed) {
  TrialConfig c;
  c.mission = loadMission("gate_reach_3");
  c.mission.scenario.duration_s = sim::Scenario::kArmingS + 6.0;
  c.seed = seed;
  c.controller_log = false;
  return c;
}

// Two trials stepping side by side, each step's messages handed to the other's bus.
class SharedBus {
 public:
  void connect(TrialConfig* c, int side) {
    c->observer = [this, side](const std::string& ch, std::int64_t t, const void* d, int n) {
      const auto* p = static_cast<const std::uint8_t*>(d);
      std::lock_guard<std::mutex> lock(m_);
      box_[1 - side].push_back({ch, t, Bytes(p, p + n)});
    };
    c->after_step = [this, side](LockstepRunner& runner) {
      barrier(side);  // both published step k
      std::deque<Msg> in;
      {
        std::lock_guard<std::mutex> lock(m_);
        in.swap(box_[side]);
      }
      for (const Msg& m : in) {
        runner.injectFromBus(m.channel, m.t, m.data.data(), static_cast<int>(m.data.size()));
      }
      barrier(side);  // both took theirs before step k + 1 publishes more
    };
  }
  void finished(int side) {
    std::lock_guard<std::mutex> lock(m_);
    done_[side] = true;
    cv_.notify_all();
  }

 private:
  struct Msg {
    std::string channel;
    std::int64_t t;
    Bytes data;
  };
  void barrier(int side) {
    std::unique_lock<std::mutex> lock(m_);
    const long gen = gen_;
    if (++waiting_ == 2) {
      waiting_ = 0;
      ++gen_;
      cv_.notify_all();
      return;
    }
    cv_.wait(lock, [&] { return gen_ != gen || done_[1 - side]; });
    if (gen_ == gen) waiting_ = 0;  // the other side ended
  }
  std::mutex m_;
  std::condition_variable cv_;
  int waiting_ = 0;
  long gen_ = 0;
  bool done_[2] = {false, false};
  std::deque<Msg> box_[2];
};

struct Flown {
  TrialOutcome outcome;
  std::vector<Bytes> controls;
};

void recordControls(TrialConfig* c, Flown* f) {
  MessageObserver inner = c->observer;
  c->observer = [inner, f](const std::string& ch, std::int64_t t, const void* d, int n) {
    if (ch == transport::kControl) {
      const auto* p = static_cast<const std::uint8_t*>(d);
      f->controls.emplace_back(p, p + n);
    }
    if (inner) inner(ch, t, d, n);
  };
}

TEST(OneFlightPerBus, TwoStacksOnOneBusEachFlyTheirOwnFlightAndCountTheOther) {
  Flown alone[2], shared[2];
  for (int s = 0; s < 2; ++s) {
    TrialConfig c = gateReach(4 + s);
    recordControls(&c, &alone[s]);
    alone[s].outcome = runTrial(c);
  }
  SharedBus bus;
  TrialConfig cfg[2] = {gateReach(4), gateReach(5)};
  for (int s = 0; s < 2; ++s) {
    bus.connect(&cfg[s], s);
    recordControls(&cfg[s], &shared[s]);
  }
  std::thread other([&] {
    shared[1].outcome = runTrial(cfg[1]);
    bus.finished(1);
  });
  shared[0].outcome = runTrial(cfg[0]);
  bus.finished(0);
  other.join();

  ASSERT_NE(shared[0].outcome.flight_id, shared[1].outcome.flight_id);
  for (int s = 0; s < 2; ++s) {
    const TrialOutcome& o = shared[s].outcome;
    EXPECT_TRUE(alone[s].outcome.summary.success) << alone[s].outcome.summary.reason;
    EXPECT_TRUE(o.summary.success) << s << ": " << o.summary.reason;
    for (const char* who : {"sim", "perception", "estimator", "controller"}) {
      ASSERT_EQ(o.dropped_foreign.count(who), 1u) << who;
      EXPECT_GT(o.dropped_foreign.at(who), 0) << s << " " << who;
      EXPECT_EQ(alone[s].outcome.dropped_foreign.at(who), 0) << s << " " << who;
    }
    // Nothing of the other stack was fused or flown: the same commands, bit for bit.
    ASSERT_GT(alone[s].controls.size(), 100u);
    ASSERT_EQ(shared[s].controls.size(), alone[s].controls.size()) << s;
    for (std::size_t i = 0; i < alone[s].controls.size(); ++i) {
      ASSERT_EQ(shared[s].controls[i], alone[s].controls[i]) << s << " CONTROL #" << i;
    }
  }
}

// ---- Clocks no input can hijack, through the LCM process runner -------------------------------


// Wraps a real node; at each of its runner's ticks it first publishes onto the node's own bus
// (memq://: what the runner publishes comes back to its subscriptions): for the first 60 ticks
// one well-formed message per input channel stamped 0, 1 us, -1 or INT64_MAX in turn, then valid
// ones on its first input channel (IMU, CAMERA, STATE_ESTIMATE) stamped with the node's clock.
// Stops after 200 ticks.
class Fed : public transport::Node {
 public:
  Fed(std::unique_ptr<transport::Node> inner, const transport::NodeClock* clock,
      volatile bool* stop)
      : inner_(std::move(inner)), clock_(clock), stop_(stop), messages_(1, 0) {}
  std::string name() const override { return inner_->name(); }
  std::vector<std::string> inputChannels() const override { return inner_->inputChannels(); }
  void receive(const std::string& ch, const void* d, int n, std::int64_t now,
               transport::Publisher& out) override {
    ++handed[ch];
    inner_->receive(ch, d, n, now, out);
  }
  std::int64_t tickPeriodUs() const override { return 10000; }
  void tick(std::int64_t now, transport::Publisher& out) override {
    ++ticks_;
    for (const std::string& ch : inner_->inputChannels()) {
      if (ticks_ <= 60) {
        static constexpr std::int64_t kStamps[] = {0, 1, -1, INT64_MAX};
        const Bytes b = messages_.wellFormed(ch, kStamps[ticks_ % 4]);
        out.publishRaw(ch, b.data(), static_cast<int>(b.size()));
        ++bad_sent;
      } else if (ch == inner_->inputChannels().front()) {  // its main stream (IMU, CAMERA, ...)
        const Bytes b = messages_.wellFormed(ch, clock_->now() - 2000);
        out.publishRaw(ch, b.data(), static_cast<int>(b.size()));
        ++valid_sent;
      }
    }
    if (inner_->tickPeriodUs() > 0) inner_->tick(now, out);
    tick_times.push_back(now);
    if (ticks_ == 200) *stop_ = true;
  }
  const transport::InputCounters& counters() const override { return inner_->counters(); }
  int bad_sent = 0, valid_sent = 0;
  std::map<std::string, int> handed;  // inputs the runner handed to the node, per channel
  std::vector<std::int64_t> tick_times;

 private:
  std::unique_ptr<transport::Node> inner_;
  const transport::NodeClock* clock_;
  volatile bool* stop_;
  MalformedMessages messages_;
  int ticks_ = 0;
};

TEST(ClocksNoInputCanHijack, EachNodeFedBadStampsFirstKeepsItsClockAndServesValidInputs) {
  std::vector<std::pair<std::string, std::function<std::unique_ptr<transport::Node>()>>> nodes = {
      {"perception",
       [] {
         const perception::PerceptionParams p;
         return std::make_unique<perception::PerceptionNode>(p);
       }},
      {"estimator",
       [] {
         const estimator::EstimatorParams p;
         return std::make_unique<estimator::EstimatorNode>(p);
       }},
      {"controller", [] {
         const controller::ControllerParams p;
         auto n = std::make_unique<controller::ControllerNode>(p);
         n->setLog(nullptr);
         return n;
       }}};
  for (const auto& [name, make] : nodes) {
    // A wall clock far from the stamps fed first, and the real monotonic clock: the runner's
    // waits are real, and valid inputs reach the node within a few milliseconds of their stamps
    // (a clock that jumped at every reading made inputs queue up behind the ticks, an artefact).
    const std::int64_t start = 1'700'000'000'000'000;
    transport::NodeClock clock([start] { return start; }, transport::monotonicUtime);
    volatile bool stop = false;
    Fed node(make(), &clock, &stop);
    transport::RunOptions options;
    options.node_clock = &clock;
    options.stop = &stop;
    options.flight_id = 7;
    std::thread watchdog([&stop] {  // a runner that stopped ticking is ended after 20 s
      for (int i = 0; i < 2000 && !stop; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
      stop = true;
    });
    const int rc = transport::runNodeOverLcm(node, "memq://", options);
    watchdog.join();
    EXPECT_EQ(rc, 0) << name;
    ASSERT_EQ(node.tick_times.size(), 200u) << name;
    EXPECT_GE(node.tick_times.front(), start) << name;
    for (std::size_t k = 1; k < node.tick_times.size(); ++k) {  // on its own clock throughout
      // Ticks advance on the node's own clock and never wait for a bogus time: a wait computed
      // from a stamp of 1970 or INT64_MAX would stop them for years (the watchdog ends the run).
      const std::int64_t d = node.tick_times[k] - node.tick_times[k - 1];
      EXPECT_GT(d, 0) << name << " tick " << k;
      EXPECT_LT(d, 1000000) << name << " tick " << k;
    }
    EXPECT_EQ(clock.shiftedUs(), 0) << name;
    // Every badly stamped message dropped, the valid ones (but the last tick's) accepted.
    EXPECT_EQ(node.counters().dropped_clock, node.bad_sent) << name;
    std::string handed;
    for (const auto& [ch, k] : node.handed) handed += " " + ch + ":" + std::to_string(k);
    EXPECT_GE(node.counters().received, node.valid_sent - 10) << name << "; handed" << handed;
    EXPECT_GT(node.valid_sent, 100) << name;
  }
}

}  // namespace
}  // namespace pcvpc::runner
