# ipamacs::hw_comedi — comedi DAQ cards: the ComediDevice seam, its comedilib implementation
# (the only user of comedilib.h), the software PCI-6035E (testing/eseries_double, built in
# so that a rig file can name it: device = "double:ni-6035e"), the force channels, camera
# trigger and analog servo I/O on top. No model, no TOML.
add_library(ipamacs_hw_comedi
  comedi_device.cpp
  comedi_force_channels.cpp
  comedi_camera_trigger.cpp
  comedi_servo_io.cpp
  testing/eseries_double.cpp
)
add_library(ipamacs::hw_comedi ALIAS ipamacs_hw_comedi)
# comedi_servo_io.cpp: the analog servo axis' I/O (hw/analog/servo_io.h, header only).
target_link_libraries(ipamacs_hw_comedi PUBLIC ipamacs::hw)
# The one file that calls comedilib; without it (-DIPAMACS_WITH_COMEDI=OFF) a stand-in that
# refuses real boards with a message.
if(IPAMACS_WITH_COMEDI)
  target_sources(ipamacs_hw_comedi PRIVATE comedilib_device.cpp)
  target_link_libraries(ipamacs_hw_comedi PRIVATE PkgConfig::COMEDI)
else()
  target_sources(ipamacs_hw_comedi PRIVATE comedilib_absent.cpp)
endif()

# ipamacs::hw_comedi_config — the rig file's [daq] section (daq_config.h) and opening the card
# it names. Apart from hw_comedi (no TOML there); it reads the rig file's table through
# model/rig_table.h (ipamacs::rig_table: toml++ only, not the model).
add_library(ipamacs_hw_comedi_config daq_config.cpp)
add_library(ipamacs::hw_comedi_config ALIAS ipamacs_hw_comedi_config)
target_link_libraries(ipamacs_hw_comedi_config PUBLIC ipamacs::hw_comedi ipamacs::rig_table
                      tomlplusplus::tomlplusplus)
