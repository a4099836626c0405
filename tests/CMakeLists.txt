include(GoogleTest)

# One test executable per library folder; each test file is tests/<folder>/<unit>_test.cpp.
add_executable(model_tests
  model/adc_test.cpp
  model/backlash_test.cpp
  model/open_loop_test.cpp
  model/dead_zone_test.cpp
  model/encoder_test.cpp
  model/environment_test.cpp
  model/force_sensor_test.cpp
  model/friction_test.cpp
  model/leadscrew_drive_test.cpp
  model/linear_drive_solution_test.cpp
  model/rig_file_test.cpp
  model/rig_test.cpp
  model/sensor_noise_test.cpp
  model/servo_filter_test.cpp
  model/stage_test.cpp
  model/trajectory_generator_test.cpp
)
target_link_libraries(model_tests PRIVATE ipamacs::model GTest::gtest GTest::gtest_main)
target_compile_definitions(model_tests PRIVATE IPAMACS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(model_tests DISCOVERY_TIMEOUT 60)

add_executable(controller_tests
  controller/calibration_file_test.cpp
  controller/control_program_test.cpp
  controller/expression_test.cpp
  controller/force_pid_test.cpp
  controller/pattern_file_test.cpp
  controller/smoothing_test.cpp
  controller/velocity_correction_test.cpp
)
target_link_libraries(controller_tests PRIVATE ipamacs::controller ipamacs::hw_sim GTest::gtest GTest::gtest_main)
target_compile_definitions(controller_tests PRIVATE IPAMACS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(controller_tests DISCOVERY_TIMEOUT 60)

add_executable(identification_tests identification/arx_test.cpp identification/log_table_test.cpp
               identification/servo_check_test.cpp)
target_link_libraries(identification_tests PRIVATE ipamacs::identification GTest::gtest GTest::gtest_main)
gtest_discover_tests(identification_tests DISCOVERY_TIMEOUT 60)

add_executable(hw_tests hw/realtime_clock_test.cpp)
target_link_libraries(hw_tests PRIVATE ipamacs::hw GTest::gtest GTest::gtest_main)
gtest_discover_tests(hw_tests DISCOVERY_TIMEOUT 60)

# Its own executable: it replaces the global operator new to count allocations.
add_executable(controller_alloc_tests controller/no_allocation_test.cpp
               controller/counting_allocator.cpp)
target_link_libraries(controller_alloc_tests PRIVATE ipamacs::controller ipamacs::hw_sim
                      GTest::gtest GTest::gtest_main)
target_compile_definitions(controller_alloc_tests PRIVATE IPAMACS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(controller_alloc_tests DISCOVERY_TIMEOUT 60)

# The CLI end to end: the quick-start job must run and write its log.
add_test(NAME cli_simulate_open_loop
  COMMAND ipamacs simulate open-loop --axis z --voltage "6*sin(2*_pi*t)" --duration 2
          --rig ${PROJECT_SOURCE_DIR}/data/rig/reference.toml --log ${CMAKE_CURRENT_BINARY_DIR}/ol.tsv)
add_test(NAME cli_simulate_move
  COMMAND ipamacs simulate move --axis x --to 1 --velocity 2
          --rig ${PROJECT_SOURCE_DIR}/data/rig/reference.toml --log ${CMAKE_CURRENT_BINARY_DIR}/mv.tsv
          --plot ${CMAKE_CURRENT_BINARY_DIR}/mv.png)
set_tests_properties(cli_simulate_move PROPERTIES
  PASS_REGULAR_EXPRESSION "settled within ±1 count.*plot: +[^\n]*mv.png")
add_test(NAME cli_simulate_contact_wedge
  COMMAND ipamacs simulate contact --env wedge --z-speed -0.2 --duration 8
          --rig ${PROJECT_SOURCE_DIR}/data/rig/reference.toml --log ${CMAKE_CURRENT_BINARY_DIR}/ct.tsv)
# 0.6 mm past the surface at -1 mm: the sensor presses with k_F·0.6 ≈ 1.97 mN (negative)
set_tests_properties(cli_simulate_contact_wedge PROPERTIES
  PASS_REGULAR_EXPRESSION "peak normal force -1\\.9[0-9]+ mN")

# The control program end to end through the CLI.
add_test(NAME cli_run_sawtooth
  COMMAND ipamacs run ${PROJECT_SOURCE_DIR}/data/patterns/sawtooth.txt
          --log ${CMAKE_CURRENT_BINARY_DIR}/saw.tsv --log-header)
set_tests_properties(cli_run_sawtooth PROPERTIES
  PASS_REGULAR_EXPRESSION "9 of 9 run, 450 periods, 9.000 s")
add_test(NAME cli_run_wedge_1khz
  COMMAND ipamacs run ${PROJECT_SOURCE_DIR}/data/patterns/wedge_force_feedback.txt
          --rig ${PROJECT_SOURCE_DIR}/data/rig/wedge.toml --freq 1000
          --log ${CMAKE_CURRENT_BINARY_DIR}/wedge1k.tsv)
set_tests_properties(cli_run_wedge_1khz PROPERTIES
  PASS_REGULAR_EXPRESSION "4 of 4 run, 12000 periods")
add_test(NAME cli_check_patterns
  COMMAND ipamacs check ${PROJECT_SOURCE_DIR}/data/patterns/biological.txt
          --rig ${PROJECT_SOURCE_DIR}/data/rig/pad.toml)
set_tests_properties(cli_check_patterns PROPERTIES PASS_REGULAR_EXPRESSION ": OK, 7 patterns")
add_test(NAME cli_check_rejects
  COMMAND ipamacs check ${PROJECT_SOURCE_DIR}/tests/data/bad_patterns.txt)
set_tests_properties(cli_check_rejects PROPERTIES WILL_FAIL TRUE)

# ARX of the trajectory generator from a simulated move logged at 1 kHz: a pure
# integrator (a1 = −1) whose gain is the sample period (b1 = 0.001 mm per mm/s).
add_test(NAME cli_fit_arx_move_log
  COMMAND ipamacs fit arx ${CMAKE_CURRENT_BINARY_DIR}/mv.tsv --input commanded_velocity_mm_s
          --output commanded_mm --na 1 --nb 1 --nk 1)
set_tests_properties(cli_fit_arx_move_log PROPERTIES DEPENDS cli_simulate_move
  PASS_REGULAR_EXPRESSION "a1  = -0\\.9999[0-9]+.*b1  = \\+0\\.0010")
add_test(NAME cli_fit_servo_trace
  COMMAND ${CMAKE_COMMAND} -E env sh -c
          "$<TARGET_FILE:ipamacs> simulate move --axis x --to 1 --velocity 5 --log ${CMAKE_CURRENT_BINARY_DIR}/sv.tsv --trace ${CMAKE_CURRENT_BINARY_DIR}/trace.tsv > /dev/null && $<TARGET_FILE:ipamacs> fit servo ${CMAKE_CURRENT_BINARY_DIR}/trace.tsv")
set_tests_properties(cli_fit_servo_trace PROPERTIES
  PASS_REGULAR_EXPRESSION "logged one: 1\\.000000")
add_test(NAME cli_fit_arx_missing_column
  COMMAND ipamacs fit arx ${CMAKE_CURRENT_BINARY_DIR}/mv.tsv --input nope --output commanded_mm)
set_tests_properties(cli_fit_arx_missing_column PROPERTIES DEPENDS cli_simulate_move
  PASS_REGULAR_EXPRESSION "no column 'nope'")

# Bad input: a precise message (source:line:column), non-zero exit, no log written.
add_test(NAME cli_bad_expression_fails
  COMMAND ipamacs simulate open-loop --axis z --voltage "sin(2*pi*t" --duration 1
          --log ${CMAKE_CURRENT_BINARY_DIR}/never_written.tsv)
set_tests_properties(cli_bad_expression_fails PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli_bad_expression_message
  COMMAND ipamacs simulate open-loop --axis z --voltage "6*sin(2*pi*q)" --duration 1
          --log ${CMAKE_CURRENT_BINARY_DIR}/never_written.tsv)
set_tests_properties(cli_bad_expression_message PROPERTIES
  PASS_REGULAR_EXPRESSION "--voltage:1:12: unknown name 'q'")
add_test(NAME cli_no_log_after_bad_input
  COMMAND ${CMAKE_COMMAND} -E rm ${CMAKE_CURRENT_BINARY_DIR}/never_written.tsv)
set_tests_properties(cli_no_log_after_bad_input PROPERTIES
  WILL_FAIL TRUE DEPENDS "cli_bad_expression_fails;cli_bad_expression_message")
add_test(NAME cli_bad_rig_key
  COMMAND ipamacs simulate move --axis x --to 1 --velocity 1
          --rig ${PROJECT_SOURCE_DIR}/tests/data/bad_key.toml --log ${CMAKE_CURRENT_BINARY_DIR}/bad.tsv)
set_tests_properties(cli_bad_rig_key PROPERTIES
  PASS_REGULAR_EXPRESSION "bad_key.toml:3:1: unknown key 'resistanse_ohm' in \\[motor\\]")
