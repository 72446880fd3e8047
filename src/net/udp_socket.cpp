// net/udp_socket.cpp: the RAII IPv4 UDP socket over the POSIX socket API.
#include "prescient/net/udp_socket.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <string>
#include <system_error>
#include <utility>

#include <fmt/format.h>

namespace prescient::net {

namespace {

// the sockaddr of an endpoint (network byte order)
sockaddr_in to_sockaddr(const Endpoint& endpoint) {
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(endpoint.port);
  address.sin_addr.s_addr = htonl(endpoint.address);
  return address;
}

Endpoint from_sockaddr(const sockaddr_in& address) {
  return Endpoint{ntohl(address.sin_addr.s_addr), ntohs(address.sin_port)};
}

// a system_error for errno naming the operation and the address
[[noreturn]] void throw_errno(int error, const char* operation, const Endpoint& endpoint) {
  throw std::system_error(error, std::generic_category(), fmt::format("udp {} {}", operation, endpoint.to_string()));
}

// the value of one integer socket option
int get_int_option(int fd, int option, const Endpoint& local) {
  int value = 0;
  socklen_t length = sizeof(value);
  if (::getsockopt(fd, SOL_SOCKET, option, &value, &length) != 0) throw_errno(errno, "getsockopt", local);
  return value;
}

// sets an integer socket option and reads back what the kernel granted
int set_int_option(int fd, int option, int value, const Endpoint& local) {
  if (::setsockopt(fd, SOL_SOCKET, option, &value, sizeof(value)) != 0) throw_errno(errno, "setsockopt", local);
  return get_int_option(fd, option, local);
}

// a receive outcome without a datagram
Received status_only(ReceiveStatus status) {
  Received received;
  received.status = status;
  return received;
}

}  // namespace

std::string Endpoint::to_string() const {
  return fmt::format("{}.{}.{}.{}:{}", (address >> 24) & 0xffu, (address >> 16) & 0xffu, (address >> 8) & 0xffu,
                     address & 0xffu, port);
}

std::optional<std::uint32_t> parse_ipv4(std::string_view text) {
  if (text == "localhost") return kLoopbackAddress;
  std::uint32_t address = 0;
  const char* cursor = text.data();
  const char* const end = text.data() + text.size();
  for (int octet = 0; octet < 4; ++octet) {
    if (octet > 0) {
      if (cursor == end || *cursor != '.') return std::nullopt;
      ++cursor;
    }
    // 1 to 3 decimal digits, no sign, no leading '+'
    if (cursor == end || *cursor < '0' || *cursor > '9') return std::nullopt;
    unsigned value = 0;
    const auto [next, error] = std::from_chars(cursor, end, value);
    if (error != std::errc() || next - cursor > 3 || value > 255) return std::nullopt;
    cursor = next;
    address = (address << 8) | value;
  }
  if (cursor != end) return std::nullopt;
  return address;
}

std::optional<Endpoint> parse_endpoint(std::string_view text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string_view::npos) return std::nullopt;
  const std::optional<std::uint32_t> address = parse_ipv4(text.substr(0, colon));
  const std::string_view port_text = text.substr(colon + 1);
  if (!address || port_text.empty() || port_text.size() > 5 || port_text.front() < '0' || port_text.front() > '9') {
    return std::nullopt;
  }
  unsigned port = 0;
  const auto [next, error] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (error != std::errc() || next != port_text.data() + port_text.size() || port > 65535) return std::nullopt;
  return Endpoint{*address, static_cast<std::uint16_t>(port)};
}

UdpSocket::UdpSocket(const Endpoint& local) : local_(local) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw_errno(errno, "socket", local);
  const sockaddr_in address = to_sockaddr(local);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    throw_errno(error, "bind", local);
  }
  sockaddr_in bound{};
  socklen_t length = sizeof(bound);
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &length) != 0) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    throw_errno(error, "getsockname", local);
  }
  local_ = from_sockaddr(bound);
}

UdpSocket::~UdpSocket() {
  if (fd_ >= 0) ::close(fd_);
}

UdpSocket::UdpSocket(UdpSocket&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), local_(other.local_) {}

UdpSocket& UdpSocket::operator=(UdpSocket&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    local_ = other.local_;
  }
  return *this;
}

std::size_t UdpSocket::send_to(std::span<const std::uint8_t> datagram, const Endpoint& to) {
  if (datagram.size() > kMaxUdpPayloadBytes) throw_errno(EMSGSIZE, "send to", to);
  const sockaddr_in address = to_sockaddr(to);
  while (true) {
    const ssize_t sent = ::sendto(fd_, datagram.data(), datagram.size(), MSG_NOSIGNAL,
                                  reinterpret_cast<const sockaddr*>(&address), sizeof(address));
    if (sent >= 0) return static_cast<std::size_t>(sent);
    if (errno != EINTR) throw_errno(errno, "send to", to);
  }
}

Received UdpSocket::try_receive(std::span<std::uint8_t> buffer) {
  sockaddr_in from{};
  while (true) {
    socklen_t length = sizeof(from);
    // MSG_TRUNC: the return value is the datagram's real length even when the buffer is shorter
    const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT | MSG_TRUNC,
                                 reinterpret_cast<sockaddr*>(&from), &length);
    if (n >= 0) {
      Received received;
      received.status = ReceiveStatus::kReceived;
      received.datagram_bytes = static_cast<std::size_t>(n);
      received.size_bytes = std::min(received.datagram_bytes, buffer.size());
      received.from = from_sockaddr(from);
      return received;
    }
    if (errno == EAGAIN || errno == EWOULDBLOCK) return Received{};
    // an ICMP error queued for this socket (e.g. port unreachable) concerns an earlier send, not this datagram
    if (errno == ECONNREFUSED || errno == EINTR) continue;
    throw_errno(errno, "receive on", local_);
  }
}

Received UdpSocket::receive(std::span<std::uint8_t> buffer, std::chrono::milliseconds timeout) {
  using Steady = std::chrono::steady_clock;  // (net::Clock is the synchronised clock)
  const Steady::time_point deadline = Steady::now() + timeout;
  while (true) {
    Received received = try_receive(buffer);
    if (received.ok()) return received;
    const auto remaining = std::chrono::ceil<std::chrono::milliseconds>(deadline - Steady::now());
    if (remaining.count() <= 0) return status_only(ReceiveStatus::kTimeout);
    pollfd waiting{fd_, POLLIN, 0};
    const int ready = ::poll(&waiting, 1, static_cast<int>(std::min<std::int64_t>(remaining.count(), 1 << 30)));
    if (ready < 0) {
      if (errno == EINTR) return status_only(ReceiveStatus::kInterrupted);
      throw_errno(errno, "poll on", local_);
    }
    if (ready == 0) return status_only(ReceiveStatus::kTimeout);
    // readable (or an error condition, which try_receive reports): read again
  }
}

int UdpSocket::set_receive_buffer_bytes(int bytes) { return set_int_option(fd_, SO_RCVBUF, bytes, local_); }

int UdpSocket::set_send_buffer_bytes(int bytes) { return set_int_option(fd_, SO_SNDBUF, bytes, local_); }

}  // namespace prescient::net
