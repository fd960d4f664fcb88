#include "pcvpc/controller/mission_store.hpp"

#include <sys/stat.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <utility>

namespace pcvpc::controller {
namespace {
constexpr const char* kMagic = "pcvpc-mission-checkpoint-1";

std::uint64_t fnv1a(const std::string& text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const unsigned char ch : text) {
    h ^= ch;
    h *= 1099511628211ULL;
  }
  return h;
}
}  // namespace

FileMissionStore::FileMissionStore(std::string path) : path_(std::move(path)) {}

std::optional<MissionCheckpoint> FileMissionStore::load() const {
  std::ifstream in(path_);
  std::string magic;
  MissionCheckpoint c;
  if (!(in >> magic >> c.mission_id >> c.t0_utime >> c.saved_utime >> c.mission_time_s) ||
      magic != kMagic) {
    return std::nullopt;
  }
  return c;
}

void FileMissionStore::save(const MissionCheckpoint& c) {
  const std::string tmp = path_ + ".tmp";
  bool ok = false;
  {
    std::ofstream out(tmp, std::ios::trunc);
    out.precision(17);
    out << kMagic << ' ' << c.mission_id << ' ' << c.t0_utime << ' ' << c.saved_utime << ' '
        << c.mission_time_s << '\n';
    ok = static_cast<bool>(out);
  }
  ok = ok && std::rename(tmp.c_str(), path_.c_str()) == 0;
  if (!ok && !warned_) {
    warned_ = true;
    std::cerr << "controller: cannot write the mission checkpoint " << path_
              << "; a respawned controller would start the mission afresh" << std::endl;
  }
}

void FileMissionStore::clear() { std::remove(path_.c_str()); }

std::string FileMissionStore::defaultPath(const std::string& lcm_url, std::int64_t flight_id) {
  struct stat st {};
  const unsigned long long netns =
      stat("/proc/self/ns/net", &st) == 0 ? static_cast<unsigned long long>(st.st_ino) : 0ULL;
  std::ostringstream name;
  name << "/dev/shm/pcvpc-mission-" << netns << '-' << std::hex << fnv1a(lcm_url);
  if (flight_id != 0) name << '-' << std::dec << flight_id;
  return name.str();
}

std::uint64_t missionId(const std::string& mission_yaml) { return fnv1a(mission_yaml); }

}  // namespace pcvpc::controller
