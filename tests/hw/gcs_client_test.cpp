// The GCS client against the emulator, over loopback TCP and over a pty: framing (single- and
// multi-line answers), per-axis values, ERR? checking and the error codes, timeouts of a
// stalled controller, and a dropped connection. The transports' own error reports too.
#include "hw/gcs/gcs_client.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "hw/gcs/gcs_emulator.h"
#include "hw/gcs/gcs_transport.h"
#include "tests/hw/gcs_test_link.h"

namespace ipamacs::hw {
namespace {

using testing::Link;

class GcsClientOverLink : public ::testing::TestWithParam<Link> {
 protected:
  void SetUp() override { gcs = testing::connect(emulator, GetParam()); }
  // Servo on and axis 1 referenced (the emulator's reference switch at 0 = power-on place).
  void make_ready() {
    gcs->command("SVO 1 1");
    gcs->command("FRF 1");
    ASSERT_TRUE(testing::wait_until([&] { return gcs->query_bool("FRF? 1", "1"); }, 2.0));
  }
  // Expects `line` to be refused with `code`; returns the message.
  std::string refused(const std::string& line, int code) {
    try {
      gcs->command(line);
    } catch (const GcsError& e) {
      EXPECT_EQ(e.code(), code) << e.what();
      return e.what();
    }
    ADD_FAILURE() << line << " was accepted";
    return {};
  }

  GcsEmulator emulator;
  std::shared_ptr<GcsClient> gcs;
};

TEST_P(GcsClientOverLink, IdentifiesAndListsAxes) {
  EXPECT_EQ(gcs->identify(), GcsEmulatorOptions().idn);  // a single-line answer
  const std::vector<std::string> axes = gcs->axes();     // multi-line: "1 \n2 \n3\n"
  ASSERT_EQ(axes.size(), 3u);
  EXPECT_EQ(axes[0], "1");
  EXPECT_EQ(axes[2], "3");
  EXPECT_NE(gcs->device().find(GetParam() == Link::kTcp ? "tcp 127.0.0.1:" : "serial /dev/"),
            std::string::npos);
}

TEST_P(GcsClientOverLink, MultiLineAnswersKeepTheirContinuationMarks) {
  // All axes: each non-final line ends in space + LF, the last in LF alone (removed).
  EXPECT_EQ(std::string(gcs->query("TMN?")), "1=-12.500000 \n2=-12.500000 \n3=-12.500000");
  const std::string tmx(gcs->query("TMX? 3 1"));
  EXPECT_EQ(find_axis_value(tmx, "3").value_or(""), "12.500000");
  EXPECT_EQ(find_axis_value(tmx, "1").value_or(""), "12.500000");
  EXPECT_FALSE(find_axis_value(tmx, "2"));
  // A long answer (HLP?, 15 lines) arrives complete, whatever the link's chunking.
  const std::vector<std::string> help = answer_lines(gcs->query("HLP?"));
  ASSERT_EQ(help.size(), 15u);
  EXPECT_EQ(help.front(), "ipamacs GCS emulator, commands:");
  EXPECT_EQ(help.back(), "TMN? [ax] / TMX? [ax] travel limits");
}

TEST_P(GcsClientOverLink, QueriesReturnPerAxisValues) {
  // Power-on state of the reference rig: counter 0, servo off, unreferenced, VEL 1 mm/s,
  // ACC = DEC = the rig's 200 mm/s².
  EXPECT_EQ(gcs->query_double("POS? 1", "1"), 0.0);
  EXPECT_FALSE(gcs->query_bool("SVO? 1", "1"));
  EXPECT_FALSE(gcs->query_bool("FRF? 2", "2"));
  EXPECT_FALSE(gcs->query_bool("ONT? 1", "1"));  // servo off: not on target
  EXPECT_EQ(gcs->query_double("VEL? 1", "1"), 1.0);
  EXPECT_EQ(gcs->query_double("ACC? 3", "3"), 200.0);
  EXPECT_EQ(gcs->query_double("TMN? 2", "2"), -12.5);
  EXPECT_EQ(gcs->query_double("TMX? 1", "1"), 12.5);
  EXPECT_EQ(find_axis_value(gcs->query("CST? 2"), "2").value_or(""), "IPAMACS-REF-Y");
  make_ready();
  EXPECT_TRUE(gcs->query_bool("SVO? 1", "1"));
  EXPECT_TRUE(gcs->query_bool("FRF? 1", "1"));
  EXPECT_TRUE(testing::wait_until([&] { return gcs->query_bool("ONT? 1", "1"); }, 1.0));
  // A batch of commands, one ERR? after them.
  const long before = gcs->round_trips().count;
  gcs->command("VEL 1 2.5\nACC 1 300\nDEC 1 250");
  EXPECT_EQ(gcs->query_double("VEL? 1", "1"), 2.5);
  EXPECT_EQ(gcs->query_double("ACC? 1", "1"), 300.0);
  EXPECT_EQ(gcs->query_double("DEC? 1", "1"), 250.0);
  EXPECT_EQ(gcs->round_trips().count - before, 4);  // every query() and command() exchange
  EXPECT_GT(gcs->round_trips().max_s, 0.0);
  // The wrong shape is reported, not misread.
  EXPECT_THROW(gcs->query_double("POS? 1", "2"), GcsProtocolError);
  EXPECT_THROW(gcs->query_double("CST? 1", "1"), GcsProtocolError);
}

TEST_P(GcsClientOverLink, TranslatesControllerErrorCodes) {
  EXPECT_NE(refused("XYZ 1", kGcsUnknownCommand).find("unknown command (PI_CNTR_UNKNOWN_COMMAND)"),
            std::string::npos);
  const std::string no_servo = refused("MOV 1 1", kGcsMoveWithoutRefOrNoServo);
  EXPECT_NE(no_servo.find("'MOV 1 1' failed: controller error 5"), std::string::npos) << no_servo;
  EXPECT_NE(no_servo.find("not referenced or its servo is off"), std::string::npos);
  gcs->command("SVO 1 1");
  refused("MOV 1 1", kGcsMoveWithoutRefOrNoServo);  // servo on, not referenced
  refused("FRF 2", kGcsMoveWithoutRefOrNoServo);    // referencing needs the servo
  make_ready();
  EXPECT_NE(refused("MOV 1 20", kGcsPosOutOfLimits).find("position out of limits"),
            std::string::npos);
  EXPECT_NE(refused("MOV 9 1", kGcsInvalidAxisIdentifier).find("invalid axis identifier"),
            std::string::npos);
  refused("VEL 1 100", kGcsVelOutOfLimits);
  refused("ACC 1 -1", kGcsParamOutOfRange);
  refused("SVO 1 2", kGcsParamSyntax);
  refused("MOV 1 abc", kGcsParamSyntax);
  refused("MOV 1", kGcsParamSyntax);
  // HLT always sets 10 (PI_CNTR_STOP): an error for command(), accepted where expected.
  EXPECT_EQ(gcs->command_accepting("HLT 1", kGcsStop), kGcsStop);
  refused("HLT 1", kGcsStop);
  gcs->command("MOV 1 0.001");  // and the axis still moves afterwards
  EXPECT_EQ(gcs_error_text(1234),
            "controller error 1234 (not in ipamacs' table; see the "
            "controller's manual)");
}

TEST_P(GcsClientOverLink, ErrQueryReadsAndClearsTheCode) {
  gcs->send("NOPE");
  EXPECT_EQ(gcs->error_code(), kGcsUnknownCommand);
  EXPECT_EQ(gcs->error_code(), kGcsNoError);
  gcs->send("MOV 1 1");  // servo off
  gcs->send("XYZ");      // a later error replaces the earlier one
  EXPECT_EQ(gcs->error_code(), kGcsUnknownCommand);
}

TEST_P(GcsClientOverLink, ARefusedQueryIsNotAnsweredAndEndsInATimeout) {
  gcs->set_answer_timeout_s(0.1);
  for (const char* query : {"POS? 9", "FOO?"}) {
    try {
      gcs->query(query);
      ADD_FAILURE() << query << " was answered";
    } catch (const TransportError& e) {
      EXPECT_TRUE(e.timed_out());
      EXPECT_NE(
          std::string(e.what()).find(std::string("no answer to '") + query + "' within 0.100 s"),
          std::string::npos)
          << e.what();
    }
    gcs->resync(0.02);  // the answer will never come: forget it
  }
  EXPECT_EQ(gcs->error_code(), kGcsUnknownCommand);  // the later refusal (FOO?) replaced 15
  EXPECT_EQ(gcs->query_double("TMX? 1", "1"), 12.5);
}

TEST_P(GcsClientOverLink, AStalledControllerTimesOutAndItsLateAnswerIsDiscarded) {
  gcs->set_answer_timeout_s(0.1);
  emulator.set_answer_delay(0.3);
  const double t0 = testing::wall_s();
  try {
    gcs->query("TMN? 1");
    ADD_FAILURE() << "answered despite the stall";
  } catch (const TransportError& e) {
    EXPECT_TRUE(e.timed_out()) << e.what();
  }
  const double waited = testing::wall_s() - t0;
  EXPECT_GE(waited, 0.1);
  EXPECT_LT(waited, 0.3);  // gave up at the timeout, before the stalled answer came
  emulator.set_answer_delay(0.0);
  gcs->set_answer_timeout_s(1.0);
  // The late "1=-12.5" arrives first and is dropped; this query gets its own answer.
  EXPECT_EQ(gcs->query_double("TMX? 1", "1"), 12.5);
  EXPECT_EQ(gcs->query_double("TMN? 2", "2"), -12.5);
}

TEST_P(GcsClientOverLink, DeferredErrorsSurfaceWithTheNextExchange) {
  make_ready();
  gcs->command_deferred("VEL 1 2");
  gcs->command_deferred("MOV 1 20");  // out of limits
  try {
    gcs->query("POS? 1");
    ADD_FAILURE() << "the refused MOV went unnoticed";
  } catch (const GcsError& e) {
    EXPECT_EQ(e.code(), kGcsPosOutOfLimits);
    EXPECT_NE(std::string(e.what()).find("'MOV 1 20' failed"), std::string::npos) << e.what();
  }
  EXPECT_EQ(gcs->query_double("VEL? 1", "1"), 2.0);  // in step again
  gcs->command_deferred("MOV 1 0.01");
  gcs->flush();  // nothing to report
  EXPECT_EQ(gcs->error_code(), kGcsNoError);
}

TEST_P(GcsClientOverLink, ADroppedConnectionIsAClearErrorAndLeavesTheCallerInControl) {
  make_ready();
  emulator.drop_connections();
  const double t0 = testing::wall_s();
  try {
    for (int k = 0; k < 3; ++k) gcs->query("POS? 1");  // a TCP write may still be buffered once
    ADD_FAILURE() << "no error after the drop";
  } catch (const TransportError& e) {
    EXPECT_FALSE(e.timed_out()) << e.what();
    const std::string what = e.what();
    EXPECT_NE(what.find("closed by the controller"), std::string::npos) << what;
    EXPECT_NE(what.find(gcs->device()), std::string::npos) << what;
  }
  EXPECT_LT(testing::wall_s() - t0, 0.5);  // detected from the link, not by a timeout
  // Every later call fails the same way, at once; closing is clean.
  EXPECT_THROW(gcs->command("HLT 1"), TransportError);
  gcs->close();
  EXPECT_THROW(gcs->query("POS? 1"), TransportError);
  // The emulator itself is unharmed: a new client works.
  auto again = testing::connect(emulator, GetParam() == Link::kTcp ? Link::kPty : Link::kTcp);
  EXPECT_TRUE(again->query_bool("FRF? 1", "1"));
}

INSTANTIATE_TEST_SUITE_P(Links, GcsClientOverLink, ::testing::Values(Link::kTcp, Link::kPty),
                         [](const ::testing::TestParamInfo<Link>& i) {
                           return testing::link_name(i.param);
                         });

// ---- pure parsing --------------------------------------------------------------------------

TEST(GcsAnswer, FindsAxisValuesAndLines) {
  const std::string_view a = "1=0.5 \n2=-1.25e-3 \r\nA B=7";
  EXPECT_EQ(find_axis_value(a, "1").value_or(""), "0.5");
  EXPECT_EQ(find_axis_value(a, "2").value_or(""), "-1.25e-3");
  EXPECT_EQ(find_axis_value(a, "A B").value_or(""), "7");
  EXPECT_FALSE(find_axis_value(a, "3"));
  const std::vector<std::string> lines = answer_lines(a);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[1], "2=-1.25e-3");
  EXPECT_EQ(gcs_error_text(7), "position out of limits (PI_CNTR_POS_OUT_OF_LIMITS)");
  EXPECT_EQ(gcs_error_text(10), "controller was stopped by command (PI_CNTR_STOP)");
}

// ---- transports ----------------------------------------------------------------------------

TEST(GcsTransport, ParsesAddresses) {
  GcsAddress a = parse_gcs_address("/dev/ttyUSB0");
  EXPECT_TRUE(a.serial);
  EXPECT_EQ(a.device_or_host, "/dev/ttyUSB0");
  a = parse_gcs_address("192.168.0.5");
  EXPECT_FALSE(a.serial);
  EXPECT_EQ(a.port, 50000);
  a = parse_gcs_address("c884.lab:50001");
  EXPECT_EQ(a.device_or_host, "c884.lab");
  EXPECT_EQ(a.port, 50001);
  a = parse_gcs_address("[::1]:4000");
  EXPECT_EQ(a.device_or_host, "::1");
  EXPECT_EQ(a.port, 4000);
  EXPECT_THROW(parse_gcs_address(""), std::invalid_argument);
  EXPECT_THROW(parse_gcs_address("host:0"), std::invalid_argument);
  EXPECT_EQ(parse_gcs_address("127.0.0.1:0", /*listening=*/true).port, 0);  // a server's "any"
  EXPECT_THROW(parse_gcs_address("host:70000"), std::invalid_argument);
  EXPECT_THROW(parse_gcs_address("host:x1"), std::invalid_argument);
}

// A port nothing listens on, for as long as the object lives: bound (so no other process
// can take it meanwhile) but not listening, so a connect is refused.
struct ClosedPort {
  int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  int port = 0;
  ClosedPort() {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
      throw std::runtime_error("ClosedPort: cannot bind a loopback socket");
    }
    port = ntohs(a.sin_port);
  }
  ~ClosedPort() { ::close(fd); }
};

TEST(GcsTransport, ReportsConnectionFailuresWithTheDeviceAndTheReason) {
  const ClosedPort closed;
  const int port = closed.port;
  try {
    TcpTransport t("127.0.0.1", port, 0.5);
    ADD_FAILURE() << "connected to a closed port";
  } catch (const TransportError& e) {
    EXPECT_EQ(std::string(e.what()),
              "tcp 127.0.0.1:" + std::to_string(port) + ": connect: Connection refused");
  }
  try {
    SerialTransport s("/dev/ipamacs-no-such-tty");
    ADD_FAILURE() << "opened a missing device";
  } catch (const TransportError& e) {
    EXPECT_EQ(std::string(e.what()),
              "serial /dev/ipamacs-no-such-tty: cannot open: No such file or directory");
  }
  try {
    SerialTransport s("/dev/null");
    ADD_FAILURE() << "/dev/null taken for a serial line";
  } catch (const TransportError& e) {
    EXPECT_NE(std::string(e.what()).find("serial /dev/null: not a serial device"),
              std::string::npos)
        << e.what();
  }
  SerialOptions o;
  o.baud = 12345;
  EXPECT_THROW(SerialTransport("/dev/null", o), std::invalid_argument);
}

// Two ipamacs on one controller: the second is refused before it connects, naming the first.
TEST(GcsTransport, ASecondClientOfTheSameControllerIsRefusedBeforeItConnects) {
  GcsEmulator e;
  const int port = e.listen_tcp("127.0.0.1", 0);
  const std::string address = "127.0.0.1:" + std::to_string(port);
  auto first = GcsClient::open(address);
  EXPECT_EQ(first->error_code(), 0);  // connected, and the emulator has seen it
  ASSERT_EQ(e.connections_accepted(), 1);
  const long commands = e.commands_received();
  try {
    auto second = GcsClient::open(address);
    ADD_FAILURE() << "a second client of " << address << " was let through";
  } catch (const DeviceInUseError& err) {
    EXPECT_EQ(err.holder_pid(), ::getpid());
    const std::string what = err.what();
    EXPECT_EQ(what.rfind(address + ": the controller is in use by another ipamacs (pid " +
                             std::to_string(::getpid()) + ": ",
                         0),
              0u)
        << what;
  }
  EXPECT_EQ(e.connections_accepted(), 1);  // nothing reached the controller
  EXPECT_EQ(e.commands_received(), commands);
  // "localhost" is the same controller when it resolves to 127.0.0.1.
  EXPECT_THROW(TcpTransport("localhost", port), DeviceInUseError);
  first.reset();  // released with the client
  EXPECT_NO_THROW(GcsClient::open(address));
  // A serial device: the same rule, on the device's real path.
  const std::string pty = e.open_pty();
  SerialTransport a(pty);
  EXPECT_THROW(SerialTransport b(pty), DeviceInUseError);
}

TEST(GcsTransport, ReadTimesOutWithoutData) {
  GcsEmulator e;
  TcpTransport t("127.0.0.1", e.listen_tcp("127.0.0.1", 0));
  char buf[16];
  const double t0 = testing::wall_s();
  EXPECT_EQ(t.read_some(buf, sizeof buf, 0.05), 0u);  // a command has no answer
  EXPECT_GE(testing::wall_s() - t0, 0.05);
  t.write_all("ERR?\n", 5, 1.0);
  std::size_t n = 0;
  while (n < 2) n += t.read_some(buf + n, sizeof buf - n, 1.0);
  EXPECT_EQ(std::string(buf, n), "0\n");
}

}  // namespace
}  // namespace ipamacs::hw
