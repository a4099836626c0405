# The analog stage drive (hw/analog): AnalogAxis against recording and failing ServoIo doubles
# and in closed loop on ModelServoIo (the model's drive), step by step and threaded.
add_executable(hw_analog_tests hw/analog_axis_test.cpp hw/analog_model_servo_io_test.cpp)
target_link_libraries(hw_analog_tests PRIVATE ipamacs::hw_analog ipamacs::model
                      GTest::gtest GTest::gtest_main)
gtest_discover_tests(hw_analog_tests DISCOVERY_TIMEOUT 60 PROPERTIES ${WALLCLOCK_THREADS})
# Its own executable: it replaces the global operator new to count one thread's allocations.
add_executable(hw_analog_alloc_tests hw/analog_no_allocation_test.cpp hw/thread_counting_allocator.cpp)
target_link_libraries(hw_analog_alloc_tests PRIVATE ipamacs::hw_analog ipamacs::hw_comedi
                      ipamacs::model GTest::gtest GTest::gtest_main)
gtest_discover_tests(hw_analog_alloc_tests DISCOVERY_TIMEOUT 60)
