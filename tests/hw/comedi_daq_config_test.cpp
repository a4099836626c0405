// The rig file's [daq] section: values, defaults, and errors located as file:line:column.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <string_view>

#include "hw/comedi/daq_config.h"
#include "hw/comedi/testing/eseries_double.h"
#include "model/rig_file.h"

namespace ipamacs::hw {
namespace {

DaqConfig parse(const std::string& text) {
  return parse_daq_config(toml::parse(std::string_view(text), std::string_view("rig.toml")),
                          "rig.toml");
}

std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const model::RigFileError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(DaqConfig, DefaultsWithoutTheSection) {
  const DaqConfig c = parse("[rig]\nname = \"x\"\n");
  EXPECT_EQ(c.backend, DaqBackend::kSim);
  EXPECT_EQ(c.force.device, "/dev/comedi0");
  EXPECT_DOUBLE_EQ(c.force.rate_hz, 1000.0);
  EXPECT_EQ(c.force.tare_samples, 100u);
  EXPECT_EQ(c.force.channels[0].channel, 0u);
  EXPECT_EQ(c.force.channels[1].channel, 1u);
  EXPECT_EQ(c.force.channels[1].aref, Aref::kDiff);
  EXPECT_DOUBLE_EQ(c.force.channels[1].range_v, 10.0);
  EXPECT_EQ(c.camera.counter_subdevice, 11u);
  EXPECT_DOUBLE_EQ(c.camera.duty, 0.5);
  EXPECT_FALSE(c.force.amp_reset.has_value());
  EXPECT_TRUE(c.where.empty());
}

TEST(DaqConfig, EveryKey) {
  const DaqConfig c = parse(R"([daq]
backend = "comedi"
device = "double:ni-6035e"
ai_subdevice = 0
rate_hz = 2000
tare_samples = 250
[daq.force.x]
channel = 4
range_v = 0.5
aref = "ground"
[daq.force.z]
channel = 5
range_v = 5
aref = "common"
[daq.camera]
counter_subdevice = 12
duty = 0.25
[daq.amp_reset]
dio_subdevice = 2
line = 7
pulse_ms = 20
)");
  EXPECT_EQ(c.backend, DaqBackend::kComedi);
  EXPECT_EQ(c.force.device, "double:ni-6035e");
  EXPECT_DOUBLE_EQ(c.force.rate_hz, 2000.0);
  EXPECT_EQ(c.force.tare_samples, 250u);
  EXPECT_EQ(c.force.channels[0].channel, 4u);
  EXPECT_DOUBLE_EQ(c.force.channels[0].range_v, 0.5);
  EXPECT_EQ(c.force.channels[0].aref, Aref::kGround);
  EXPECT_EQ(c.force.channels[1].channel, 5u);
  EXPECT_EQ(c.force.channels[1].aref, Aref::kCommon);
  EXPECT_EQ(c.camera.counter_subdevice, 12u);
  EXPECT_DOUBLE_EQ(c.camera.duty, 0.25);
  ASSERT_TRUE(c.force.amp_reset.has_value());
  EXPECT_EQ(c.force.amp_reset->line, 7u);
  EXPECT_DOUBLE_EQ(c.force.amp_reset->pulse_ms, 20.0);
  EXPECT_EQ(c.where, "rig.toml:1:1: ");

  // The configuration works on the board it names.
  const std::unique_ptr<ComediDevice> card = open_daq_device(c.force.device);
  auto* dbl = dynamic_cast<ESeriesDouble*>(card.get());
  ASSERT_NE(dbl, nullptr);
  ComediForceChannels force(*card, c.force, &dbl->clock());
  const ComediForceStartReport r = force.start();
  EXPECT_EQ(r.range_index[0], 2u);
  EXPECT_EQ(r.range_index[1], 1u);
  EXPECT_EQ(r.scan_period_ns, 500000u);
  force.tare();
  EXPECT_EQ(dbl->dio_writes().size(), 2u);
  ComediCameraTrigger trigger(*card, c.camera, &dbl->clock());
  trigger.start(1000.0, 1.0);
  EXPECT_EQ(dbl->counter(12).pulse_train->high_ticks, 5000u);
}

TEST(DaqConfig, ErrorsCarryFileLineColumn) {
  EXPECT_EQ(error_of("[daq]\nbackend = \"comedi\"\ndevice = \"/dev/comedi0\"\nrat_hz = 1000\n"),
            "rig.toml:4:10: unknown key 'rat_hz' in [daq] (expected one of: backend, device, "
            "ai_subdevice, rate_hz, tare_samples; tables [daq.force], [daq.camera], "
            "[daq.amp_reset])");
  // A misspelt table is an unknown table, not a silently ignored one.
  EXPECT_EQ(error_of("[daq.forse.x]\nchannel = 0\n"),
            "rig.toml:1:1: unknown table '[daq.forse]' (expected one of: backend, device, "
            "ai_subdevice, rate_hz, tare_samples; tables [daq.force], [daq.camera], "
            "[daq.amp_reset])");
  EXPECT_EQ(error_of("[daq.camera.trigger]\nduty = 0.5\n"),
            "rig.toml:1:1: unknown table '[daq.camera.trigger]' (expected one of: "
            "counter_subdevice, duty)");
  EXPECT_EQ(error_of("[daq]\nrate_hz = \"fast\"\n"),
            "rig.toml:2:11: [daq] rate_hz: expected a number");
  EXPECT_EQ(error_of("[daq]\nrate_hz = -5\n"),
            "rig.toml:2:11: [daq] rate_hz = -5: expected a sample rate in (0, 100000] Hz (per "
            "channel)");
  EXPECT_EQ(error_of("[daq]\nrate_hz = nan\n"),
            "rig.toml:2:11: [daq] rate_hz = nan: expected a sample rate in (0, 100000] Hz (per "
            "channel)");
  EXPECT_EQ(error_of("[daq.force.z]\nrange_v = 0\n"),
            "rig.toml:2:11: [daq.force.z] range_v = 0: expected an input range > 0 V");
  EXPECT_EQ(error_of("[daq.amp_reset]\nline = 0\npulse_ms = 1e5\n"),
            "rig.toml:3:12: [daq.amp_reset] pulse_ms = 100000: expected a pulse length in (0, "
            "10000] ms");
  EXPECT_EQ(error_of("[daq]\nbackend = \"ni\"\n"),
            "rig.toml:2:11: [daq] backend: \"ni\" is not known (expected \"sim\" or \"comedi\")");
  EXPECT_EQ(error_of("[daq]\nbackend = \"comedi\"\n"),
            "rig.toml:1:1: [daq] backend = \"comedi\" needs a device (e.g. device = "
            "\"/dev/comedi0\")");
  EXPECT_EQ(error_of("[daq]\nai_subdevice = 1.5\n"),
            "rig.toml:2:16: [daq] ai_subdevice: expected an integer >= 0");
  EXPECT_EQ(error_of("[daq]\ntare_samples = 0\n"),
            "rig.toml:2:16: [daq] tare_samples: expected an integer >= 1");
  EXPECT_EQ(error_of("[daq.force.z]\naref = \"single\"\n"),
            "rig.toml:2:8: [daq.force.z] aref: \"single\" is not known (expected \"ground\", "
            "\"common\", \"diff\" or \"other\")");
  EXPECT_EQ(error_of("[daq.force.x]\nchannel = -1\n"),
            "rig.toml:2:11: [daq.force.x] channel: expected an integer in 0 … 255");
  EXPECT_EQ(error_of("[daq.force.x]\nrange = 10\n"),
            "rig.toml:2:9: unknown key 'range' in [daq.force.x] (expected one of: channel, "
            "range_v, aref)");
  EXPECT_EQ(error_of("[daq.force.y]\nchannel = 2\n"),
            "rig.toml:1:1: unknown table '[daq.force.y]' (expected one of: [daq.force.x], "
            "[daq.force.z])");
  EXPECT_EQ(error_of("[daq.camera]\nduty = 1.5\n"),
            "rig.toml:2:8: [daq.camera] duty = 1.5: expected a duty cycle in (0, 1)");
  EXPECT_EQ(error_of("[daq.amp_reset]\npulse_ms = 5\n"),
            "rig.toml:1:1: [daq.amp_reset]: 'line' is required (the DIO line wired to the "
            "amplifiers' reset input)");
  EXPECT_EQ(error_of("daq = 3\n"), "rig.toml:1:7: [daq]: expected a table");
}

TEST(DaqConfig, LoadsFromARigFile) {
  const std::string path = ::testing::TempDir() + "daq_config_test.toml";
  {
    std::ofstream f(path);
    f << "[daq]\nbackend = \"comedi\"\ndevice = \"/dev/comedi1\"\n\n[daq.force.x]\nrange_v = 7\n";
  }
  const DaqConfig c = load_daq_config(path);
  EXPECT_EQ(c.force.device, "/dev/comedi1");
  EXPECT_DOUBLE_EQ(c.force.channels[0].range_v, 7.0);
  std::ofstream(path) << "[daq]\ndevice = 5\n";
  try {
    load_daq_config(path);
    FAIL();
  } catch (const model::RigFileError& e) {
    EXPECT_EQ(std::string(e.what()), path + ":2:10: [daq] device: expected a string");
  }
  std::remove(path.c_str());
}

}  // namespace
}  // namespace ipamacs::hw
