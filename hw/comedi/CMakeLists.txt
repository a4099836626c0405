# ipamacs::hw_comedi — comedi DAQ cards: the ComediDevice seam, its comedilib implementation
# (the only user of comedilib.h), the software PCI-6035E (testing/eseries_double, built in
# so that a rig file can name it: device = "double:ni-6035e"), the force channels and camera
# trigger on top, and the rig file's [daq] section.
add_library(ipamacs_hw_comedi
  comedi_device.cpp
  comedilib_device.cpp
  comedi_force_channels.cpp
  comedi_camera_trigger.cpp
  daq_config.cpp
  comedi_servo_io.cpp
  testing/eseries_double.cpp
)
add_library(ipamacs::hw_comedi ALIAS ipamacs_hw_comedi)
# comedi_servo_io.cpp: the analog servo axis' I/O (hw/analog/servo_io.h, header only).
target_link_libraries(ipamacs_hw_comedi PUBLIC ipamacs::hw ipamacs::model tomlplusplus::tomlplusplus
                      PRIVATE PkgConfig::COMEDI)
