#pragma once
/// @file
/// LCM channel names (DESIGN §3) and the default LCM URL.

#include <string>

namespace pcvpc::transport {

inline constexpr const char* kImu = "IMU";
inline constexpr const char* kVelocity = "VELOCITY";
inline constexpr const char* kHeading = "HEADING";
inline constexpr const char* kCamera = "CAMERA";
inline constexpr const char* kTag = "TAG";
inline constexpr const char* kStateEstimate = "STATE_ESTIMATE";
inline constexpr const char* kControl = "CONTROL";
inline constexpr const char* kMpcPlan = "MPC_PLAN";
inline constexpr const char* kReference = "REFERENCE";
inline constexpr const char* kSimStatus = "SIM_STATUS";
inline constexpr const char* kNodeHealth = "NODE_HEALTH";
// The ground-truth channel name lives only in sim/ and evaluation tools (sim/truth_channel.hpp).

/// Multicast on the host only (ttl=0): traffic never leaves the machine.
inline constexpr const char* kDefaultLcmUrl = "udpm://239.255.76.67:7667?ttl=0";

/// `--lcm-url` if given, else $LCM_DEFAULT_URL, else kDefaultLcmUrl.
std::string resolveLcmUrl(const std::string& flag_value);

}  // namespace pcvpc::transport
