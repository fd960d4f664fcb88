#include "pcvpc/camera/exposure.hpp"

#include <cmath>

namespace pcvpc::camera {

const char* stampSourceName(StampSource source) {
  switch (source) {
    case StampSource::kSchedule:
      return "playback start + index / rate";
    case StampSource::kBufferTime:
      return "the driver's CLOCK_MONOTONIC buffer time";
    case StampSource::kReceiveTime:
      return "receive time minus the exposure offset";
  }
  return "?";
}

std::int64_t scheduledUtime(std::int64_t start_utime, std::int64_t index, double rate_hz) {
  return start_utime + std::llround(static_cast<double>(index) * 1e6 / rate_hz);
}

LiveStamp liveExposureUtime(const Frame& frame, std::int64_t exposure_offset_us) {
  if (frame.buffer_monotonic_us) {
    const std::int64_t age_us = frame.receive_monotonic_us - *frame.buffer_monotonic_us;
    if (age_us >= 0 && age_us <= kMaxBufferAgeUs) {
      return {frame.receive_utime - age_us, StampSource::kBufferTime};
    }
  }
  return {frame.receive_utime - exposure_offset_us, StampSource::kReceiveTime};
}

}  // namespace pcvpc::camera
