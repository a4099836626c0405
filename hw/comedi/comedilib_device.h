#pragma once
// The real ComediDevice: a comedi device node through comedilib (the one wrapper of the C
// library; comedilib.h appears only in comedilib_device.cpp). Each operation is the thin
// comedilib call; a failure throws ComediError with the device, the call and comedi_strerror's
// text, e.g. "/dev/comedi0: comedi_command(subdevice 0): Invalid argument".
//
// Opening checks the node first and, when it is missing or not accessible, fails before
// anything else with what is expected and how to check: the comedi driver loaded (for the
// published rig's NI PCI-6035E `sudo modprobe ni_pcimio`), /dev/comediN present, read and
// write permission (group `iocard` or a udev rule), then `ipamacs hw-info --rig FILE`.
//
// Streaming reads use read() on comedi_fileno() with O_NONBLOCK; an overrun (read() failing
// with EPIPE) throws ComediOverflowError. Calibration: hardware-calibrated boards (E-series)
// get comedi_apply_calibration() with the default calibration file (written by
// comedi_calibrate) if it exists; soft-calibrated boards (M-series) convert through
// comedi_get_softcal_converter() from the file comedi_soft_calibrate wrote; otherwise the
// linear comedi_get_range conversion. Counters are programmed the NI general-purpose-counter
// way (comedi's gpct_pulse_generator and gpct_encoder demos): pulse trains by toggling on
// terminal count between load registers A (low time) and B (high time) on timebase 1 (20 MHz).
//
// Exclusive use: opening takes a DeviceLock (hw/device_lock.h) named "comedi-<real path>"
// before comedi_open; a board another ipamacs holds throws DeviceInUseError ("/dev/comedi0:
// the board is in use by another ipamacs (pid 1234: ipamacs run …)") and is not opened.
//
// The destructor cancels running commands and calls comedi_close, then releases the lock.
//
//   std::unique_ptr<ComediDevice> dev = open_comedi_device("/dev/comedi0");
//   std::cout << describe_device(*dev);   // hw/comedi/daq_config.h

#include <memory>
#include <string>

#include "hw/comedi/comedi_device.h"

namespace ipamacs::hw {

/// Opens `path` (a comedi device node). Throws ComediError or DeviceInUseError as described
/// above.
std::unique_ptr<ComediDevice> open_comedi_device(const std::string& path);

}  // namespace ipamacs::hw
