#pragma once
/// @file
/// Binds node logic to a real LCM instance: the only place (with *_main.cpp) that uses lcm::LCM.

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "pcvpc/transport/node.hpp"
#include "pcvpc/transport/publisher.hpp"

namespace pcvpc::transport {

/// Publisher over a non-owning lcm::LCM.
class LcmPublisher : public Publisher {
 public:
  explicit LcmPublisher(lcm::LCM* lcm) : lcm_(lcm) {}
  void publishRaw(const std::string& channel, const void* data, int size) override {
    lcm_->publish(channel, data, static_cast<unsigned int>(size));
  }

 private:
  lcm::LCM* lcm_;
};

/// Raw-payload subscriptions: handler(data, size, recv_utime).
class LcmSubscriptions {
 public:
  using Handler = std::function<void(const void* data, int size, std::int64_t recv_utime)>;
  explicit LcmSubscriptions(lcm::LCM* lcm) : lcm_(lcm) {}
  ~LcmSubscriptions();
  void subscribe(const std::string& channel, Handler handler);

 private:
  struct Entry {
    Handler handler;
    void onMessage(const lcm::ReceiveBuffer* rbuf, const std::string& channel);
  };
  lcm::LCM* lcm_;
  std::map<std::string, std::unique_ptr<Entry>> entries_;
  std::map<std::string, lcm::Subscription*> subs_;
};

/// Installs SIGINT/SIGTERM handlers that set a flag; returns that flag.
const volatile bool& installStopFlag();

/// Runs the calling process under SCHED_FIFO at `priority` (1..99; 0 leaves it alone). Call it
/// before creating lcm::LCM so that LCM's receive thread inherits the policy. Where real-time
/// scheduling is not permitted it prints one line naming `who` and carries on with normal
/// scheduling (returns false); a priority outside 0..99 throws std::invalid_argument.
bool setRealtimePriority(int priority, const std::string& who);

/// Wall clock in microseconds (CLOCK_REALTIME), for process runners only.
std::int64_t wallUtime();

/// Runs `lcm.handleTimeout` until stop; calls `tick(now_utime)` every `period_us` of wall time and
/// `after_handle()` (if set) after every handleTimeout. Returns 0 on a clean stop.
int spinLcm(lcm::LCM& lcm, std::int64_t period_us, const std::function<void(std::int64_t)>& tick,
            const std::function<void()>& after_handle = nullptr);

/// Where a process runner's "now" comes from.
enum class NodeClock {
  kWall,     ///< the wall clock (CLOCK_REALTIME, as message timestamps): flights
  kMessage,  ///< the newest accepted input's utime: lcm-logplayer replays into live nodes
};
/// "wall" or "message"; anything else throws std::invalid_argument naming the choices.
NodeClock parseNodeClock(const std::string& name);

/// The LCM process runner of a Node: opens `lcm_url`, subscribes the node's input channels,
/// hands each payload over with the runner's clock as now, calls tick() at the node's period,
/// publishes NODE_HEALTH at 1 Hz, and returns on SIGINT/SIGTERM (0) or an LCM failure (1).
/// With NodeClock::kMessage, now is the utime of the newest input the node accepted (so a log's
/// old timestamps pass the receiver-clock check and staleness follows the log) and ticks run when
/// that clock passes them; a node whose inputs stop then never times out, so flights do not use
/// it.
int runNodeOverLcm(Node& node, const std::string& lcm_url, NodeClock clock = NodeClock::kWall);

}  // namespace pcvpc::transport
