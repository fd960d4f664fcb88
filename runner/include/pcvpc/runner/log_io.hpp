#pragma once
/// @file
/// LCM log files (lcm::LogFile): read every event in file order, write events.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace lcm {
class LogFile;
}

namespace pcvpc::runner {

/// Calls fn(channel, timestamp_us, data, size) for every event; returns the number of events.
/// Throws std::runtime_error when the file cannot be opened.
std::int64_t readLog(
    const std::string& path,
    const std::function<void(const std::string&, std::int64_t, const void*, int)>& fn);

class LogWriter {
 public:
  explicit LogWriter(const std::string& path);  ///< throws std::runtime_error on failure
  ~LogWriter();
  void write(const std::string& channel, std::int64_t utime, const void* data, int size);

 private:
  std::unique_ptr<lcm::LogFile> log_;
};

}  // namespace pcvpc::runner
