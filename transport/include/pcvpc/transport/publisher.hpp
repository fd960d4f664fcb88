#pragma once
/// @file
/// The publisher interface injected into node logic (STYLE habit 2): nodes emit encoded messages
/// through it and never include LCM's transport.

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace pcvpc::transport {

class Publisher {
 public:
  virtual ~Publisher() = default;
  /// Publishes an encoded payload on `channel`.
  virtual void publishRaw(const std::string& channel, const void* data, int size) = 0;

  /// Encodes an lcm-gen message and publishes it.
  template <class Msg>
  void publish(const std::string& channel, const Msg& msg) {
    const int n = msg.getEncodedSize();
    buffer_.resize(static_cast<std::size_t>(n));
    msg.encode(buffer_.data(), 0, n);
    publishRaw(channel, buffer_.data(), n);
  }

 private:
  std::vector<std::uint8_t> buffer_;
};

/// Keeps everything published, in order (tests, lockstep runner).
class RecordingPublisher : public Publisher {
 public:
  struct Record {
    std::string channel;
    std::vector<std::uint8_t> data;
  };
  void publishRaw(const std::string& channel, const void* data, int size) override {
    const auto* p = static_cast<const std::uint8_t*>(data);
    records.push_back({channel, std::vector<std::uint8_t>(p, p + size)});
  }
  std::vector<Record> records;
};

/// Forwards to a callback (in-process wiring).
class CallbackPublisher : public Publisher {
 public:
  using Fn = std::function<void(const std::string&, const void*, int)>;
  explicit CallbackPublisher(Fn fn) : fn_(std::move(fn)) {}
  void publishRaw(const std::string& channel, const void* data, int size) override {
    fn_(channel, data, size);
  }

 private:
  Fn fn_;
};

}  // namespace pcvpc::transport
