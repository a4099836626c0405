# The analog stage drive (hw/analog): AnalogAxis against recording and failing ServoIo doubles
# and, threaded, in closed loop on ModelServoIo (hw/sim: the model's drive).
add_executable(hw_analog_tests hw/analog_axis_test.cpp)
target_link_libraries(hw_analog_tests PRIVATE ipamacs::hw_analog ipamacs::hw_sim
                      GTest::gtest GTest::gtest_main)
gtest_discover_tests(hw_analog_tests DISCOVERY_TIMEOUT 60 PROPERTIES ${WALLCLOCK_THREADS})
# Its own executable: it replaces the global operator new to count one thread's allocations.
# It links the hardware targets alone, no model: they must not need it.
add_executable(hw_analog_alloc_tests hw/analog_no_allocation_test.cpp hw/thread_counting_allocator.cpp)
target_link_libraries(hw_analog_alloc_tests PRIVATE ipamacs::hw_analog ipamacs::hw_comedi
                      GTest::gtest GTest::gtest_main)
gtest_discover_tests(hw_analog_alloc_tests DISCOVERY_TIMEOUT 60)
# ModelServoIo (hw/sim) and the analog axis in closed loop on it, step by step.
add_executable(hw_sim_tests hw/model_servo_io_test.cpp)
target_link_libraries(hw_sim_tests PRIVATE ipamacs::hw_sim GTest::gtest GTest::gtest_main)
gtest_discover_tests(hw_sim_tests DISCOVERY_TIMEOUT 60)
