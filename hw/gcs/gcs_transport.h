#pragma once
// Byte transports to a PI motion controller: TCP (the controllers' Ethernet port, 50000 by
// default) and a serial device (RS-232 or the USB virtual COM port: termios raw mode, 8N1).
// POSIX only. Each transport owns its file descriptor (closed by the destructor or close());
// every wait is a poll() bounded by the caller's timeout, so nothing blocks indefinitely.
//
// Errors throw TransportError; its what() names the link ("tcp 192.168.0.5:50000",
// "serial /dev/ttyUSB0") and the errno text, e.g.
//   "tcp 127.0.0.1:50000: connect: Connection refused".
// Exclusive use: each transport holds a DeviceLock (hw/device_lock.h) on its controller,
// taken before connecting or opening: "gcs-tcp-<numeric address>-<port>" for each address
// tried, "gcs-serial-<real path>" (symlinks such as /dev/serial/by-id/… resolved). A
// controller another ipamacs holds throws DeviceInUseError ("127.0.0.1:50000: the controller
// is in use by another ipamacs (pid 1234: ipamacs run …)") and nothing is sent. The lock is
// held until the transport is destroyed.
// A peer that closed (TCP FIN, a serial/pty hang-up) is an error too: the controller is gone.
//
//   std::unique_ptr<Transport> link = open_transport("192.168.0.5:50000");
//   link->write_all("POS? 1\n", 7, 1.0);
//   char buf[64];  std::size_t n = link->read_some(buf, sizeof buf, 1.0);   // 0: timed out

#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>

#include "hw/device_lock.h"

namespace ipamacs::hw {

/// A failed transfer, a timeout or a closed peer; what() names the link.
class TransportError : public std::runtime_error {
 public:
  explicit TransportError(const std::string& what, bool timed_out = false)
      : std::runtime_error(what), timed_out_(timed_out) {}
  /// True when the operation ran out of time (the link may still be usable).
  bool timed_out() const { return timed_out_; }

 private:
  bool timed_out_;
};

/// A bidirectional byte stream to one controller. Not thread-safe: one user at a time.
class Transport {
 public:
  virtual ~Transport() = default;
  Transport() = default;
  Transport(const Transport&) = delete;
  Transport& operator=(const Transport&) = delete;

  /// Writes all `n` bytes within `timeout_s` (> 0). Throws TransportError (timed_out() when
  /// the link did not accept them in time).
  virtual void write_all(const char* data, std::size_t n, double timeout_s) = 0;
  /// Waits up to `timeout_s` (≥ 0) for input and reads what is there (at most `max` ≥ 1
  /// bytes). Returns 0 if nothing arrived in time; throws TransportError on an error or when
  /// the peer has closed.
  virtual std::size_t read_some(char* out, std::size_t max, double timeout_s) = 0;
  /// Closes the link; later transfers throw. Idempotent.
  virtual void close() = 0;
  virtual bool is_open() const = 0;
  /// "tcp host:port" or "serial /dev/…", for messages.
  virtual const std::string& name() const = 0;
};

/// TCP client link, TCP_NODELAY set (a GCS exchange is a few bytes each way; Nagle's
/// algorithm would hold a command back for the previous answer's ACK).
class TcpTransport final : public Transport {
 public:
  static constexpr int kDefaultPort = 50000;  ///< PI controllers' GCS port

  /// Resolves `host` (name or numeric address) and connects within connect_timeout_s (> 0).
  /// Throws TransportError naming host:port and the reason (refused, timed out, no route),
  /// DeviceInUseError when another ipamacs holds the controller (nothing is connected then).
  TcpTransport(const std::string& host, int port = kDefaultPort, double connect_timeout_s = 2.0);
  ~TcpTransport() override;

  void write_all(const char* data, std::size_t n, double timeout_s) override;
  std::size_t read_some(char* out, std::size_t max, double timeout_s) override;
  void close() override;
  bool is_open() const override { return fd_ >= 0; }
  const std::string& name() const override { return name_; }

 private:
  std::unique_ptr<DeviceLock> lock_;
  int fd_ = -1;
  std::string name_;
};

struct SerialOptions {
  /// Line rate [bit/s]; one of 1200 … 921600 (the POSIX/Linux standard rates). PI's
  /// DC-servo controllers default to 115200 (check the controller's DIP switches / manual).
  int baud = 115200;
  /// RTS/CTS hardware handshake. Off by default; the controller's manual says which it uses.
  bool rtscts = false;
  /// Throws std::invalid_argument for a rate that is not a standard one.
  void validate() const;
};

/// Serial device link: raw mode (no echo, no line editing, no CR/LF translation), 8 data
/// bits, no parity, 1 stop bit, receiver on, modem-control lines ignored (CLOCAL). Works on
/// a pseudo-terminal slave too (the emulator's --pty), where the rate is ignored.
class SerialTransport final : public Transport {
 public:
  /// Opens `device`. Throws TransportError (device and errno text) if it cannot be opened or
  /// configured, std::invalid_argument for bad options, DeviceInUseError when another ipamacs
  /// holds the device (it is not opened then).
  explicit SerialTransport(const std::string& device, const SerialOptions& options = {});
  ~SerialTransport() override;

  void write_all(const char* data, std::size_t n, double timeout_s) override;
  std::size_t read_some(char* out, std::size_t max, double timeout_s) override;
  void close() override;
  bool is_open() const override { return fd_ >= 0; }
  const std::string& name() const override { return name_; }

 private:
  std::unique_ptr<DeviceLock> lock_;
  int fd_ = -1;
  std::string name_;
};

/// Where a controller is: `address` is a device path (starts with '/': serial at `baud`),
/// "host:port", "[v6-address]:port", or a bare host (port 50000).
struct GcsAddress {
  bool serial = false;
  std::string device_or_host;
  int port = TcpTransport::kDefaultPort;
};
/// Throws std::invalid_argument for an empty address or a bad port. `listening` also
/// allows port 0 (a server's "any free port").
GcsAddress parse_gcs_address(const std::string& address, bool listening = false);

/// Opens the transport for `address` (see GcsAddress). The rig-file factory's entry point.
std::unique_ptr<Transport> open_transport(const std::string& address, int baud = 115200,
                                          double connect_timeout_s = 2.0);

}  // namespace ipamacs::hw
