#include "pcvpc/runner/fault_injection.hpp"

#include <functional>
#include <stdexcept>

#include "pcvpc/transport/channels.hpp"
#include "pcvpc/transport/hygiene.hpp"

namespace pcvpc::runner {

using Bytes = std::vector<std::uint8_t>;

/// One flight channel: a valid encoding stamped `utime`, and whether the channel's receive path
/// accepts a payload at the receiver clock `now`.
struct MalformedMessages::Channel {
  std::string name;
  std::function<Bytes(std::int64_t utime, std::int64_t flight_id)> valid;
  std::function<bool(const Bytes&, std::int64_t now)> accepted;
};

namespace {

template <class Msg>
Bytes encode(const Msg& m) {
  Bytes b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

template <class Msg>
MalformedMessages::Channel channel(const std::string& name, Msg sample) {
  return {name,
          [sample](std::int64_t utime, std::int64_t flight_id) {
            Msg m = sample;
            m.utime = utime;
            m.flight_id = flight_id;
            return encode(m);
          },
          [](const Bytes& b, std::int64_t now) {
            transport::InputCounters c;
            return transport::decodeChecked<Msg>(b.data(), static_cast<int>(b.size()), now, &c)
                .has_value();
          }};
}

void unitQuat(double (&q)[4]) { q[0] = 1.0, q[1] = q[2] = q[3] = 0.0; }

// Plausible instances of every flight type: finite, unit quaternions, variable-length fields
// non-empty (so they have length fields to lie about), each at most 2 kB encoded.

image_t sampleImage() {
  image_t m{};
  m.width = m.stride = m.height = 32;
  m.format = "mono8";
  m.fx = m.fy = 40.0;
  m.cx = m.cy = 15.5;
  m.size = 32 * 32;
  m.data.assign(static_cast<std::size_t>(m.size), 100);
  return m;
}

tag_detection_t sampleTag() {
  tag_detection_t m{};
  m.detected = true;
  m.reason = "";
  unitQuat(m.q_cl);
  unitQuat(m.q_ct);
  m.bearing[2] = 1.0;
  m.distance = 5.0;
  m.p_c[2] = 5.0;
  m.decision_margin = 80.0;
  return m;
}

state_estimate_t sampleEstimate() {
  state_estimate_t m{};
  unitQuat(m.q_wb);
  unitQuat(m.q_cl);
  unitQuat(m.q_ct);
  m.distance = 5.0;
  m.feature_valid = true;
  m.sigma_bearing = 0.01;
  m.sigma_distance = 0.1;
  return m;
}

mpc_plan_t samplePlan() {
  mpc_plan_t m{};
  m.horizon = 5;
  m.num_nodes = 6;
  m.dt = 0.05;
  m.x.assign(6, std::vector<double>(12, 0.0));
  for (auto& x : m.x) x[3] = 1.0;
  m.u.assign(5, std::vector<double>{9.81, 0.0, 0.0, 0.0});
  m.s_pred.assign(6, std::vector<double>(2, 0.0));
  m.status = mpc_plan_t::STATUS_OK;
  return m;
}

reference_t sampleReference() {
  reference_t m{};
  m.num_nodes = 6;
  m.dt = 0.05;
  m.mission_time_s = 1.0;
  m.s_star.assign(6, std::vector<double>(2, 0.0));
  m.d_star.assign(6, 2.0);
  m.v_star.assign(6, std::vector<double>(3, 0.0));
  m.q_star.assign(6, std::vector<double>{1.0, 0.0, 0.0, 0.0});
  return m;
}

std::vector<MalformedMessages::Channel> flightChannels() {
  imu_t imu{};
  imu.accel[2] = 9.81;
  velocity_t vel{};
  vel.sigma = 0.05;
  heading_t head{};
  head.sigma = 0.02;
  control_cmd_t ctl{};
  ctl.thrust = 9.81;
  ctl.mode = control_cmd_t::MODE_MPC;
  sim_status_t status{};
  status.scenario = "quarter_circle";
  status.state = sim_status_t::STATE_RUNNING;
  status.reason = "";
  node_health_t health{};
  health.node = "malformed_flood";  // never a real node's name
  return {channel(transport::kImu, imu),
          channel(transport::kVelocity, vel),
          channel(transport::kHeading, head),
          channel(transport::kCamera, sampleImage()),
          channel(transport::kTag, sampleTag()),
          channel(transport::kStateEstimate, sampleEstimate()),
          channel(transport::kControl, ctl),
          channel(transport::kMpcPlan, samplePlan()),
          channel(transport::kReference, sampleReference()),
          channel(transport::kSimStatus, status),
          channel(transport::kNodeHealth, health)};
}

std::int32_t readI32(const Bytes& b, std::size_t at) {
  return static_cast<std::int32_t>((std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) |
                                   (std::uint32_t{b[at + 2]} << 8) | std::uint32_t{b[at + 3]});
}

void putI32(Bytes* b, std::size_t at, std::int32_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  for (int i = 0; i < 4; ++i) (*b)[at + static_cast<std::size_t>(i)] = (u >> (24 - 8 * i)) & 0xff;
}

constexpr std::size_t kFingerprint = 8;  // bytes of LCM's type fingerprint

}  // namespace

MalformedMessages::MalformedMessages(std::uint64_t seed, std::int64_t flight_id)
    : channels_(flightChannels()), rng_(seed), flight_id_(flight_id) {}
MalformedMessages::~MalformedMessages() = default;
MalformedMessages::MalformedMessages(MalformedMessages&&) noexcept = default;
MalformedMessages& MalformedMessages::operator=(MalformedMessages&&) noexcept = default;

const std::vector<std::string>& MalformedMessages::channels() {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> n;
    for (const Channel& c : flightChannels()) n.push_back(c.name);
    return n;
  }();
  return kNames;
}

std::pair<std::string, Bytes> MalformedMessages::next(std::int64_t utime) {
  const std::string& name = channels_[next_].name;
  next_ = (next_ + 1) % channels_.size();
  return {name, make(name, utime)};
}

Bytes MalformedMessages::make(const std::string& name, std::int64_t utime) {
  const Channel* ch = nullptr;
  for (const Channel& c : channels_) {
    if (c.name == name) ch = &c;
  }
  if (ch == nullptr) throw std::invalid_argument("MalformedMessages: no flight channel " + name);
  for (int attempt = 0; attempt < 8; ++attempt) {
    Bytes b = ch->valid(utime, flight_id_);
    long* kind = nullptr;
    const unsigned way = static_cast<unsigned>(rng_() % 3);
    if (way == 0) {
      std::vector<std::size_t> at;  // int32s that could be length fields
      for (std::size_t i = kFingerprint; i + 4 <= b.size(); ++i) {
        const std::int64_t v = readI32(b, i);
        if (v >= 1 && v <= static_cast<std::int64_t>(b.size() - i - 4)) at.push_back(i);
      }
      if (!at.empty()) {
        const std::size_t i = at[rng_() % at.size()];
        const std::int32_t v = readI32(b, i);
        const std::int32_t lies[] = {-1, 0, v + 1, 0x7fffffff};
        putI32(&b, i, lies[rng_() % 4]);
        kind = &tally_.lying;
      }
    }
    if (kind == nullptr && way != 2) {  // also a type without length fields
      b.resize(kFingerprint + rng_() % (b.size() - kFingerprint));
      kind = &tally_.truncated;
    }
    if (kind == nullptr) {
      for (int f = 0, flips = 1 + static_cast<int>(rng_() % 8); f < flips; ++f) {
        b[kFingerprint + rng_() % (b.size() - kFingerprint)] ^=
            static_cast<std::uint8_t>(1u << (rng_() % 8));
      }
      kind = &tally_.flipped;
    }
    if (!ch->accepted(b, utime)) {
      ++*kind;
      return b;
    }
  }
  ++tally_.cut_to_fingerprint;
  Bytes b = ch->valid(utime, flight_id_);
  b.resize(kFingerprint);
  return b;
}

Bytes MalformedMessages::wellFormed(const std::string& name, std::int64_t utime) const {
  for (const Channel& c : channels_) {
    if (c.name == name) return c.valid(utime, flight_id_);
  }
  throw std::invalid_argument("MalformedMessages: no flight channel " + name);
}

FailureBurstSolver::FailureBurstSolver(const controller::ControllerParams& params,
                                       std::shared_ptr<const std::int64_t> clock_utime,
                                       std::int64_t from_utime, int count)
    : params_(params.solver),
      clock_utime_(std::move(clock_utime)),
      from_utime_(from_utime),
      count_(count) {}

std::string FailureBurstSolver::name() const {
  return "failure_burst(" + (inner_ ? inner_->name() : params_.algorithm) + ")";
}

controller::SolveResult FailureBurstSolver::solve(controller::OcpProblem& problem,
                                                  Eigen::VectorXd& U, bool warm_started) {
  if (!inner_) inner_ = controller::makeSolver(params_, problem);
  if (injected_ < count_ && *clock_utime_ >= from_utime_) {
    ++injected_;
    controller::SolveResult r;
    r.status = controller::SolveStatus::kFailedShifted;
    r.nlopt_code = -1;  // NLOPT_FAILURE
    r.message = "injected failure " + std::to_string(injected_) + " of " + std::to_string(count_);
    return r;
  }
  return inner_->solve(problem, U, warm_started);
}

}  // namespace pcvpc::runner
