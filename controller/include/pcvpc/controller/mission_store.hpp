#pragma once
/// @file
/// Where a controller keeps its mission clock so that a respawned controller resumes the mission
/// instead of starting it again. LCM keeps no message: when a controller dies, the REFERENCE it
/// published last (which carries the mission time) is gone from the bus with it. So the
/// controller writes the same facts — the mission's identity, the mission clock's origin and the
/// mission time when written — to a store that outlives the process: a small file on tmpfs in a
/// flight (FileMissionStore), memory shared across restarts in the lockstep runner
/// (MemoryMissionStore). A checkpoint is only resumed for the same mission and when it is recent
/// (ControllerParams::resume_max_gap_s), so a later flight on the same bus starts afresh; a
/// controller that stops cleanly removes it.

#include <cstdint>
#include <optional>
#include <string>

namespace pcvpc::controller {

struct MissionCheckpoint {
  std::uint64_t mission_id = 0;  ///< missionId() of the mission flown
  std::int64_t t0_utime = 0;     ///< the mission clock's origin (mission time 0) [us]
  std::int64_t saved_utime = 0;  ///< when written, on the controller's clock [us]
  double mission_time_s = 0.0;   ///< mission time then [s]
};

class MissionStore {
 public:
  virtual ~MissionStore() = default;
  virtual std::optional<MissionCheckpoint> load() const = 0;
  virtual void save(const MissionCheckpoint& checkpoint) = 0;
  virtual void clear() = 0;
};

/// Shared by the controllers of one lockstep trial (a restart builds a new controller).
class MemoryMissionStore : public MissionStore {
 public:
  std::optional<MissionCheckpoint> load() const override { return checkpoint_; }
  void save(const MissionCheckpoint& checkpoint) override { checkpoint_ = checkpoint; }
  void clear() override { checkpoint_.reset(); }

 private:
  std::optional<MissionCheckpoint> checkpoint_;
};

/// One line of text in `path`, replaced atomically (written to path + ".tmp", then renamed), so
/// a controller killed while writing leaves the previous checkpoint. A missing or unreadable file
/// is no checkpoint; a failed write is reported once on stderr and otherwise ignored (the mission
/// then simply starts afresh after a respawn).
class FileMissionStore : public MissionStore {
 public:
  explicit FileMissionStore(std::string path);
  std::optional<MissionCheckpoint> load() const override;
  void save(const MissionCheckpoint& checkpoint) override;
  void clear() override;
  const std::string& path() const { return path_; }

  /// The default path of the flight `flight_id` on `lcm_url`: /dev/shm (tmpfs), named after the
  /// network namespace, the URL and the flight, so flights in separate namespaces, on separate
  /// buses or sharing one bus never share one (flight_id 0: an unconfigured node, keyed by the
  /// bus alone).
  static std::string defaultPath(const std::string& lcm_url, std::int64_t flight_id = 0);

 private:
  std::string path_;
  bool warned_ = false;
};

/// FNV-1a of the mission's YAML (every key of MissionSpec): the identity of a mission.
std::uint64_t missionId(const std::string& mission_yaml);

}  // namespace pcvpc::controller
