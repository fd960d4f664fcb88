#pragma once
/// @file
/// The wires a MAVLink bridge talks over (STYLE 17: a transport under the bridge, one class per
/// wire), non-blocking, POSIX:
///
///     udp://HOST:PORT          send to HOST:PORT, hear its replies (the socket is connected to it)
///     udpin://:PORT            listen on PORT (all interfaces), reply to the last sender
///     udpin://HOST:PORT        listen on HOST:PORT only (127.0.0.1: this machine only)
///     serial:DEVICE:BAUD       a serial port in raw mode (8N1, no flow control), e.g.
///                              serial:/dev/ttyACM0:921600
///
/// UDP carries whole frames per datagram (the parser's datagram mode); a serial port is a byte
/// stream.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace pcvpc::mavlink {

/// Where outgoing frames go: a Link, or a recorder in tests.
class FrameOut {
 public:
  enum class Result {
    kSent,
    kNoPeer,  ///< udpin before anyone has sent: nowhere to reply yet (not an error)
    kError,   ///< the wire refused the bytes or took only part of them
  };
  virtual ~FrameOut() = default;
  virtual Result send(const std::uint8_t* data, std::size_t n) = 0;
};

class Link : public FrameOut {
 public:
  /// Reads what has arrived without blocking: one datagram (datagrams()) or what the stream
  /// holds, at most `capacity` bytes. 0 when nothing is there.
  virtual std::size_t receive(std::uint8_t* buf, std::size_t capacity) = 0;
  /// True when receive() returns whole datagrams.
  virtual bool datagrams() const = 0;
  /// The file descriptor to poll for input.
  virtual int fd() const = 0;
  /// The address as given, for messages.
  virtual std::string describe() const = 0;
};

/// A parsed link address.
struct LinkAddress {
  enum class Kind { kUdpOut, kUdpIn, kSerial };
  Kind kind = Kind::kUdpOut;
  std::string host;    ///< UDP: a numeric IPv4 address or a name; empty for udpin: all interfaces
  int port = 0;        ///< UDP
  std::string device;  ///< serial
  int baud = 0;        ///< serial [bit/s]
  std::string text;    ///< as given
};

/// Parses one of the forms above; throws std::invalid_argument naming the forms on anything else.
LinkAddress parseLinkAddress(const std::string& url);

/// Opens the link; throws std::runtime_error naming the address and the system's reason.
std::unique_ptr<Link> openLink(const LinkAddress& address);

/// A serial link on an open file descriptor (a pty's slave end in tests); takes ownership and
/// sets raw mode at `baud`.
std::unique_ptr<Link> serialLinkOnFd(int fd, int baud, const std::string& name);

/// The termios speed constant of a baud rate; throws std::invalid_argument for a rate termios
/// does not name.
unsigned baudConstant(int baud);

}  // namespace pcvpc::mavlink
