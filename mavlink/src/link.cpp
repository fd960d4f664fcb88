#include "pcvpc/mavlink/link.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace pcvpc::mavlink {
namespace {

const char* kForms =
    "udp://HOST:PORT, udpin://:PORT, udpin://HOST:PORT or serial:DEVICE:BAUD "
    "(e.g. serial:/dev/ttyACM0:921600)";

int parsePort(const std::string& s, const std::string& url) {
  if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 5) {
    throw std::invalid_argument("--mavlink " + url + ": port '" + s + "' is not 1..65535; use " +
                                kForms);
  }
  const int port = std::stoi(s);
  if (port < 1 || port > 65535) {
    throw std::invalid_argument("--mavlink " + url + ": port " + s + " is not 1..65535");
  }
  return port;
}

std::string sysError(const std::string& what) { return what + ": " + std::strerror(errno); }

sockaddr_in resolve(const std::string& host, int port, const std::string& url) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (host.empty()) {
    a.sin_addr.s_addr = htonl(INADDR_ANY);
    return a;
  }
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) == 1) return a;
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  addrinfo* res = nullptr;
  if (getaddrinfo(host.c_str(), nullptr, &hints, &res) != 0 || res == nullptr) {
    throw std::runtime_error("--mavlink " + url + ": cannot resolve host '" + host + "'");
  }
  a.sin_addr = reinterpret_cast<const sockaddr_in*>(res->ai_addr)->sin_addr;
  freeaddrinfo(res);
  return a;
}

/// Writes all `n` bytes to a non-blocking fd, waiting up to `budget_ms` for room.
bool writeAll(int fd, const std::uint8_t* data, std::size_t n, int budget_ms) {
  while (n > 0) {
    const ssize_t w = ::write(fd, data, n);
    if (w > 0) {
      data += w;
      n -= static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK) && budget_ms > 0) {
      pollfd p{fd, POLLOUT, 0};
      if (::poll(&p, 1, 1) < 0 && errno != EINTR) return false;
      --budget_ms;
      continue;
    }
    return false;
  }
  return true;
}

class UdpLink : public Link {
 public:
  UdpLink(const LinkAddress& a) : text_(a.text), listen_(a.kind == LinkAddress::Kind::kUdpIn) {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error(sysError("--mavlink " + text_ + ": socket"));
    const sockaddr_in addr = resolve(a.host, a.port, a.text);
    if (listen_) {
      const int one = 1;
      ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
      if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
        const std::string e = sysError("--mavlink " + text_ + ": bind");
        ::close(fd_);
        throw std::runtime_error(e);
      }
    } else if (::connect(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
      // connect() on UDP fixes the peer: datagrams from any other address are not delivered.
      const std::string e = sysError("--mavlink " + text_ + ": connect");
      ::close(fd_);
      throw std::runtime_error(e);
    }
  }
  ~UdpLink() override { ::close(fd_); }

  Result send(const std::uint8_t* data, std::size_t n) override {
    ssize_t w;
    if (listen_) {
      if (!has_peer_) return Result::kNoPeer;
      w = ::sendto(fd_, data, n, 0, reinterpret_cast<const sockaddr*>(&peer_), sizeof peer_);
    } else {
      w = ::send(fd_, data, n, 0);
    }
    // ECONNREFUSED: an ICMP port-unreachable for an earlier datagram (nobody listens yet).
    return w == static_cast<ssize_t>(n) ? Result::kSent : Result::kError;
  }

  std::size_t receive(std::uint8_t* buf, std::size_t capacity) override {
    sockaddr_in from{};
    socklen_t len = sizeof from;
    const ssize_t r = ::recvfrom(fd_, buf, capacity, 0, reinterpret_cast<sockaddr*>(&from), &len);
    if (r <= 0) return 0;
    if (listen_) {
      peer_ = from;  // reply to the last sender
      has_peer_ = true;
    }
    return static_cast<std::size_t>(r);
  }
  bool datagrams() const override { return true; }
  int fd() const override { return fd_; }
  std::string describe() const override { return text_; }

 private:
  std::string text_;
  bool listen_;
  int fd_ = -1;
  sockaddr_in peer_{};
  bool has_peer_ = false;
};

class SerialLink : public Link {
 public:
  SerialLink(int fd, int baud, std::string name) : fd_(fd), text_(std::move(name)) {
    termios t{};
    if (::tcgetattr(fd_, &t) != 0) {
      const std::string e = sysError(text_ + ": tcgetattr");
      ::close(fd_);
      throw std::runtime_error(e);
    }
    ::cfmakeraw(&t);
    t.c_cflag |= CLOCAL | CREAD;
    t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | CRTSCTS | PARENB);
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    const speed_t speed = baudConstant(baud);
    if (::cfsetispeed(&t, speed) != 0 || ::cfsetospeed(&t, speed) != 0 ||
        ::tcsetattr(fd_, TCSANOW, &t) != 0) {
      const std::string e = sysError(text_ + ": setting raw mode at " + std::to_string(baud));
      ::close(fd_);
      throw std::runtime_error(e);
    }
    const int flags = ::fcntl(fd_, F_GETFL);
    ::fcntl(fd_, F_SETFL, flags | O_NONBLOCK);
  }
  ~SerialLink() override { ::close(fd_); }

  Result send(const std::uint8_t* data, std::size_t n) override {
    // A frame at 921600 bit/s takes ≤ 3 ms; a port that cannot take it within 5 ms is stuck.
    return writeAll(fd_, data, n, 5) ? Result::kSent : Result::kError;
  }
  std::size_t receive(std::uint8_t* buf, std::size_t capacity) override {
    const ssize_t r = ::read(fd_, buf, capacity);
    return r > 0 ? static_cast<std::size_t>(r) : 0;
  }
  bool datagrams() const override { return false; }
  int fd() const override { return fd_; }
  std::string describe() const override { return text_; }

 private:
  int fd_;
  std::string text_;
};

}  // namespace

unsigned baudConstant(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 500000:
      return B500000;
    case 576000:
      return B576000;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    case 1500000:
      return B1500000;
    case 2000000:
      return B2000000;
    case 3000000:
      return B3000000;
    default:
      throw std::invalid_argument("baud rate " + std::to_string(baud) +
                                  " is not one termios names (9600 … 3000000)");
  }
}

LinkAddress parseLinkAddress(const std::string& url) {
  LinkAddress a;
  a.text = url;
  auto hostPort = [&](const std::string& rest, bool host_optional) {
    const std::size_t colon = rest.rfind(':');
    if (colon == std::string::npos) {
      throw std::invalid_argument("--mavlink " + url + ": no port; use " + kForms);
    }
    a.host = rest.substr(0, colon);
    a.port = parsePort(rest.substr(colon + 1), url);
    if (a.host.empty() && !host_optional) {
      throw std::invalid_argument("--mavlink " + url + ": udp:// needs a host; use " + kForms);
    }
  };
  if (url.rfind("udp://", 0) == 0) {
    a.kind = LinkAddress::Kind::kUdpOut;
    hostPort(url.substr(6), false);
    return a;
  }
  if (url.rfind("udpin://", 0) == 0) {
    a.kind = LinkAddress::Kind::kUdpIn;
    hostPort(url.substr(8), true);
    return a;
  }
  if (url.rfind("serial:", 0) == 0) {
    a.kind = LinkAddress::Kind::kSerial;
    const std::string rest = url.substr(7);
    const std::size_t colon = rest.rfind(':');
    if (colon == std::string::npos || colon == 0) {
      throw std::invalid_argument("--mavlink " + url + ": use serial:DEVICE:BAUD");
    }
    a.device = rest.substr(0, colon);
    const std::string baud = rest.substr(colon + 1);
    if (baud.empty() || baud.size() > 8 ||
        baud.find_first_not_of("0123456789") != std::string::npos) {
      throw std::invalid_argument("--mavlink " + url + ": baud '" + baud + "' is not a number");
    }
    a.baud = std::stoi(baud);
    baudConstant(a.baud);  // throws for a rate termios does not name
    return a;
  }
  throw std::invalid_argument("--mavlink " + url + ": unknown address; use " + kForms);
}

std::unique_ptr<Link> openLink(const LinkAddress& a) {
  if (a.kind == LinkAddress::Kind::kSerial) {
    const int fd = ::open(a.device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) throw std::runtime_error(sysError("--mavlink " + a.text + ": open " + a.device));
    return std::make_unique<SerialLink>(fd, a.baud, a.text);
  }
  return std::make_unique<UdpLink>(a);
}

std::unique_ptr<Link> serialLinkOnFd(int fd, int baud, const std::string& name) {
  return std::make_unique<SerialLink>(fd, baud, name);
}

}  // namespace pcvpc::mavlink
