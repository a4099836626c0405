# The comedi DAQ layer against the software PCI-6035E (no card needed), and the real
# comedilib wrapper's failure to open a missing device node.
add_executable(hw_comedi_tests hw/comedi_device_test.cpp hw/comedi_force_channels_test.cpp
               hw/comedi_camera_trigger_test.cpp hw/comedi_daq_config_test.cpp
               hw/comedi_servo_io_test.cpp)
target_link_libraries(hw_comedi_tests PRIVATE ipamacs::hw_comedi ipamacs::hw_comedi_config
                      GTest::gtest GTest::gtest_main)
target_compile_definitions(hw_comedi_tests PRIVATE IPAMACS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           IPAMACS_WITH_COMEDI=$<BOOL:${IPAMACS_WITH_COMEDI}>)
gtest_discover_tests(hw_comedi_tests DISCOVERY_TIMEOUT 60)
