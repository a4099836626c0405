include(GoogleTest)

# One test executable per library folder; each test file is tests/<folder>/<unit>_test.cpp.
add_executable(model_tests
  model/adc_test.cpp
  model/backlash_test.cpp
  model/command_path_test.cpp
  model/open_loop_test.cpp
  model/dead_zone_test.cpp
  model/environment_test.cpp
  model/force_sensor_test.cpp
  model/friction_test.cpp
  model/leadscrew_drive_test.cpp
  model/linear_drive_solution_test.cpp
  model/low_pass_filter_test.cpp
  model/rig_file_test.cpp
  model/rig_test.cpp
  model/rig_sensor_test.cpp
  model/sensor_noise_test.cpp
  model/stage_test.cpp
)
target_link_libraries(model_tests PRIVATE ipamacs::model GTest::gtest GTest::gtest_main)
target_compile_definitions(model_tests PRIVATE IPAMACS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(model_tests DISCOVERY_TIMEOUT 60)

# The motion card alone (no model): trajectory generator, servo filter, encoder.
add_executable(pmd_tests pmd/encoder_test.cpp pmd/servo_filter_test.cpp
               pmd/trajectory_generator_test.cpp)
target_link_libraries(pmd_tests PRIVATE ipamacs::pmd GTest::gtest GTest::gtest_main)
gtest_discover_tests(pmd_tests DISCOVERY_TIMEOUT 60)

add_executable(core_tests core/input_file_test.cpp core/toml_reader_test.cpp
  core/force_calibration_test.cpp core/number_format_test.cpp core/r_squared_test.cpp
  core/text_out_test.cpp)
target_link_libraries(core_tests PRIVATE ipamacs::core ipamacs::core_toml GTest::gtest GTest::gtest_main Threads::Threads)
gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60)

add_executable(controller_tests
  controller/calibration_file_test.cpp
  controller/control_program_test.cpp
  controller/expression_test.cpp
  controller/force_pid_test.cpp
  controller/in_flight_commands_test.cpp
  controller/surface_feedforward_test.cpp
  controller/gains_file_test.cpp
  controller/pattern_file_test.cpp
  controller/period_safety_test.cpp
  controller/position_tracking_test.cpp
  controller/position_tracking_run_test.cpp
  controller/run_faults_test.cpp
  controller/run_monitor_test.cpp
  controller/smoothing_test.cpp
  controller/source_text_test.cpp
  controller/velocity_correction_test.cpp
)
target_link_libraries(controller_tests PRIVATE ipamacs::controller ipamacs::hw_rig GTest::gtest GTest::gtest_main)
target_compile_definitions(controller_tests PRIVATE IPAMACS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(controller_tests DISCOVERY_TIMEOUT 60)

# Tests that run on the wall clock share one resource, so that ctest -j never runs two of them
# at once (their periods and the emulator's real time compete for the same cores); those that
# also start threads carry the label tsan: the ThreadSanitizer build (scripts/build.sh Tsan)
# builds only the target tsan_tests (these executables) and runs ctest -L tsan.
set(WALLCLOCK RESOURCE_LOCK wallclock)
set(WALLCLOCK_THREADS RESOURCE_LOCK wallclock LABELS tsan)
# The threaded log writer and the loop on the real-time clock (loopback rig): threads.
add_executable(controller_thread_tests controller/threaded_log_writer_test.cpp)
target_link_libraries(controller_thread_tests PRIVATE ipamacs::controller ipamacs::hw_rig
                      GTest::gtest GTest::gtest_main)
target_compile_definitions(controller_thread_tests PRIVATE IPAMACS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(controller_thread_tests DISCOVERY_TIMEOUT 60 PROPERTIES ${WALLCLOCK_THREADS})

# The run session (session/): on the scripted and the simulated rig, without the CLI. It
# raises SIGINT/SIGTERM at itself (the session's handlers catch them) and starts the threaded
# log writer.
add_executable(session_tests session/run_session_test.cpp)
target_link_libraries(session_tests PRIVATE ipamacs::session ipamacs::hw_rig GTest::gtest
                      GTest::gtest_main)
target_compile_definitions(session_tests PRIVATE IPAMACS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(session_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS tsan)

add_executable(identification_tests identification/arx_test.cpp identification/log_table_test.cpp
               identification/motor_fit_test.cpp identification/motor_rig_file_test.cpp
               identification/periodogram_test.cpp identification/sensor_calibration_test.cpp
               identification/calibration_segmentation_test.cpp
               identification/polynomial_fit_test.cpp identification/servo_check_test.cpp
               identification/rig_fit_test.cpp)
target_link_libraries(identification_tests PRIVATE ipamacs::identification Eigen3::Eigen GTest::gtest GTest::gtest_main)
# The sensor-calibration tests log the control program on the simulated rig (the
# published way to produce calibration logs), so they link those two as well.
target_link_libraries(identification_tests PRIVATE ipamacs::controller ipamacs::hw_rig)
target_compile_definitions(identification_tests PRIVATE IPAMACS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(identification_tests DISCOVERY_TIMEOUT 60)

add_executable(experiments_tests experiments/tg_study_test.cpp experiments/wedge_grid_test.cpp
               experiments/filter_study_test.cpp experiments/reproduce_test.cpp
               experiments/twin_fit_test.cpp)
target_link_libraries(experiments_tests PRIVATE ipamacs::experiments GTest::gtest GTest::gtest_main)
target_compile_definitions(experiments_tests PRIVATE IPAMACS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(experiments_tests DISCOVERY_TIMEOUT 60)

add_executable(tuning_tests tuning/loop_analysis_test.cpp tuning/step_metrics_test.cpp
               tuning/tuner_test.cpp tuning/task_test.cpp tuning/shard_test.cpp
               tuning/approach_bound_test.cpp)
target_link_libraries(tuning_tests PRIVATE ipamacs::tuning GTest::gtest GTest::gtest_main)
target_compile_definitions(tuning_tests PRIVATE IPAMACS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(tuning_tests DISCOVERY_TIMEOUT 60)

add_executable(hw_tests hw/device_lock_test.cpp hw/latency_histogram_test.cpp hw/realtime_clock_test.cpp)
target_link_libraries(hw_tests PRIVATE ipamacs::hw GTest::gtest GTest::gtest_main)
gtest_discover_tests(hw_tests DISCOVERY_TIMEOUT 60 PROPERTIES ${WALLCLOCK_THREADS})

# The PI GCS client and axis against the emulator (loopback TCP and a pty; real time).
add_executable(hw_gcs_tests hw/gcs_client_test.cpp hw/gcs_emulator_test.cpp hw/gcs_axis_test.cpp
               hw/profile_replica_test.cpp)
target_link_libraries(hw_gcs_tests PRIVATE ipamacs::hw_gcs ipamacs::hw_gcs_emulator
                      GTest::gtest GTest::gtest_main)
gtest_discover_tests(hw_gcs_tests DISCOVERY_TIMEOUT 60 PROPERTIES ${WALLCLOCK_THREADS})
# The GCS command interpreter, and the host's view of a GCS axis on a manual clock: no sockets,
# no threads, no wall clock (so no wall-clock lock).
add_executable(hw_gcs_interpreter_tests hw/gcs_interpreter_test.cpp hw/sent_replica_axis_test.cpp)
target_link_libraries(hw_gcs_interpreter_tests PRIVATE ipamacs::hw_gcs_emulator
                      GTest::gtest GTest::gtest_main)
gtest_discover_tests(hw_gcs_interpreter_tests DISCOVERY_TIMEOUT 60)
# Its own executable: it replaces the global operator new to count one thread's allocations.
add_executable(hw_gcs_alloc_tests hw/gcs_no_allocation_test.cpp hw/thread_counting_allocator.cpp)
target_link_libraries(hw_gcs_alloc_tests PRIVATE ipamacs::hw_gcs ipamacs::hw_gcs_emulator
                      GTest::gtest GTest::gtest_main)
gtest_discover_tests(hw_gcs_alloc_tests DISCOVERY_TIMEOUT 60 PROPERTIES ${WALLCLOCK})
# The rig file's hardware sections and the hardware rig (GCS axes on the in-process emulator;
# real time), the control program on both rigs.
add_executable(hw_rig_tests hw/hardware_rig_test.cpp hw/paced_rig_test.cpp hw/rig_factory_test.cpp
               hw/rig_lifecycle_test.cpp)
target_link_libraries(hw_rig_tests PRIVATE ipamacs::hw_rig ipamacs::hw_gcs_emulator
                      ipamacs::controller GTest::gtest GTest::gtest_main)
target_compile_definitions(hw_rig_tests PRIVATE IPAMACS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(hw_rig_tests DISCOVERY_TIMEOUT 60 PROPERTIES ${WALLCLOCK})
# `ipamacs emulate gcs` starts, reports where it listens and stops by itself.
add_test(NAME cli_emulate_gcs COMMAND ipamacs emulate gcs --listen 127.0.0.1:0 --duration 0.2)
set_tests_properties(cli_emulate_gcs PROPERTIES ${WALLCLOCK} PASS_REGULAR_EXPRESSION
  "listening on tcp 127\\.0\\.0\\.1:[1-9][0-9]*\n.*stopped \\(duration elapsed\\)")

# The GCS path end to end through the CLI: emulator process, run at 50 Hz vs the simulated
# rig, Ctrl-C during a run (real time: about 25 s).
add_test(NAME cli_gcs_end_to_end
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/gcs_end_to_end.sh $<TARGET_FILE:ipamacs>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/gcs_e2e)
set_tests_properties(cli_gcs_end_to_end PROPERTIES ${WALLCLOCK} PASS_REGULAR_EXPRESSION "\nOK\n"
                     TIMEOUT 120)
# validate on the hardware path: the twin behind the GCS emulator and the software DAQ board.
add_test(NAME cli_validate_emulator
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/validate_emulator.sh $<TARGET_FILE:ipamacs>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/validate_emulator)
set_tests_properties(cli_validate_emulator PROPERTIES ${WALLCLOCK} PASS_REGULAR_EXPRESSION
                     "\nOK\n" TIMEOUT 120)
# hw-info on a rig file whose controller is not there: a clear error, nothing else.
add_test(NAME cli_hw_info_no_controller
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/hw_info_no_controller.sh $<TARGET_FILE:ipamacs>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/hw_info_closed)
set_tests_properties(cli_hw_info_no_controller PROPERTIES PASS_REGULAR_EXPRESSION
  "gcs_closed\\.toml:14:1: \\[axes\\.x\\.gcs\\]: tcp 127\\.0\\.0\\.1:[1-9][0-9]*: connect: Connection refused")

# `ipamacs fit rig` end to end: logs of `ipamacs run`, the fit, its overlay as --rig, exit
# statuses 1 (unknown key) and 5 (poor fit).
add_test(NAME cli_fit_rig_end_to_end
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/fit_rig_end_to_end.sh $<TARGET_FILE:ipamacs>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/fit_rig_e2e)
set_tests_properties(cli_fit_rig_end_to_end PROPERTIES PASS_REGULAR_EXPRESSION "\nOK\n")

# `ipamacs fit rig --targets`: a setup key fitted back from targets the twin made.
add_test(NAME cli_fit_rig_targets
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/fit_rig_targets.sh $<TARGET_FILE:ipamacs>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/fit_rig_targets)
set_tests_properties(cli_fit_rig_targets PROPERTIES PASS_REGULAR_EXPRESSION "\nOK\n")

# `ipamacs tune --task`: the slide task with plant variants, a pattern-file task, refusals.
add_test(NAME cli_tune_task
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/tune_task.sh $<TARGET_FILE:ipamacs>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/tune_task)
set_tests_properties(cli_tune_task PROPERTIES PASS_REGULAR_EXPRESSION "\nOK\n")
# The README stays true: every "$ " block run from a temporary folder, its output's shape
# checked (tests/readme/run_readme.py; blocks marked as needing hardware, root or minutes are
# skipped, and say so).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME readme_blocks
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/readme/run_readme.py
          $<TARGET_FILE:ipamacs> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/readme)
set_tests_properties(readme_blocks PROPERTIES PASS_REGULAR_EXPRESSION "\nOK\n" TIMEOUT 300)
# --json documents and the log's metadata lines.
add_test(NAME cli_json_results
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/json_results.sh $<TARGET_FILE:ipamacs>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/json_results)
set_tests_properties(cli_json_results PROPERTIES PASS_REGULAR_EXPRESSION "\nOK\n")
# Fits that refuse to lie: every gate of fit motor fires on a log made to break it.
add_test(NAME cli_fit_gates
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/fit_gates.sh $<TARGET_FILE:ipamacs>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/fit_gates)
set_tests_properties(cli_fit_gates PROPERTIES PASS_REGULAR_EXPRESSION "\nOK\n")
# The data root (core/data_dir.h): README names from any folder, IPAMACS_DATA_DIR, errors.
add_test(NAME cli_data_dir
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/data_dir.sh $<TARGET_FILE:ipamacs>
          ${CMAKE_CURRENT_BINARY_DIR}/data_dir)
set_tests_properties(cli_data_dir PROPERTIES PASS_REGULAR_EXPRESSION "\nOK\n")
# `ipamacs tune --shard K/N` + `tune --merge`: shards merge into the one-process result.
add_test(NAME cli_tune_shard
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/tune_shard.sh $<TARGET_FILE:ipamacs>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/tune_shard)
set_tests_properties(cli_tune_shard PROPERTIES PASS_REGULAR_EXPRESSION "\nOK\n")

# `ipamacs validate`: the twin against another seed of itself (consistent) and against the
# plate rig (inconsistent, exit status 5).
add_test(NAME cli_validate
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/validate.sh $<TARGET_FILE:ipamacs>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/validate)
set_tests_properties(cli_validate PROPERTIES PASS_REGULAR_EXPRESSION "\nOK\n")

# The README's identification workflow end to end (examples/identification_workflow.sh --quick):
# fit motor, calibrate, fit rig, tune, the gains on the rig; the hidden imperfections recovered.
add_test(NAME cli_identification_workflow
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/identification_workflow.sh $<TARGET_FILE:ipamacs>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/identification_workflow)
set_tests_properties(cli_identification_workflow PROPERTIES PASS_REGULAR_EXPRESSION "\nOK\n"
                     TIMEOUT 300)

# A rig file naming a comedi card that is not there: a clear message, no log written.
add_test(NAME cli_run_daq_no_device
  COMMAND ${CMAKE_COMMAND} -E env sh -c
          "rm -f nodaq.tsv; $<TARGET_FILE:ipamacs> run ${PROJECT_SOURCE_DIR}/data/patterns/sawtooth.txt --rig ${CMAKE_CURRENT_SOURCE_DIR}/data/daq_missing.toml --log nodaq.tsv 2>&1; test ! -e nodaq.tsv && echo no-log-written")
set_tests_properties(cli_run_daq_no_device PROPERTIES PASS_REGULAR_EXPRESSION
  "daq_missing\\.toml:5:1: \\[daq\\]: device \"/dev/comedi_nonexistent\": .*no such device node.*ipamacs hw-info.*\nno-log-written")

# Its own executable: it replaces the global operator new to count allocations.
add_executable(controller_alloc_tests controller/no_allocation_test.cpp
               controller/counting_allocator.cpp)
target_link_libraries(controller_alloc_tests PRIVATE ipamacs::controller ipamacs::hw_rig
                      GTest::gtest GTest::gtest_main)
target_compile_definitions(controller_alloc_tests PRIVATE IPAMACS_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(controller_alloc_tests DISCOVERY_TIMEOUT 60)

# The CLI end to end: the quick-start job must run and write its log.
add_test(NAME cli_simulate_open_loop
  COMMAND ipamacs simulate open-loop --axis z --voltage "6*sin(2*pi*t)" --duration 2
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

# Tuning (docs/protocols.md#tuning) end to end: tune with a small budget, then the gains file drives
# the published wedge run through `ipamacs run --gains`; a bad gains file stops `run` before
# anything moves, with the value's location.
add_test(NAME cli_tune_then_run
  COMMAND ${CMAKE_COMMAND} -E env sh -c
          "$<TARGET_FILE:ipamacs> tune --seeds 2 --duration 4 --global-evals 30 --local-evals 10 --out ${CMAKE_CURRENT_BINARY_DIR}/tuned.toml --plot ${CMAKE_CURRENT_BINARY_DIR}/tune.png && $<TARGET_FILE:ipamacs> run ${PROJECT_SOURCE_DIR}/data/patterns/wedge_force_feedback.txt --rig ${PROJECT_SOURCE_DIR}/data/rig/wedge.toml --gains ${CMAKE_CURRENT_BINARY_DIR}/tuned.toml --log ${CMAKE_CURRENT_BINARY_DIR}/tuned_wedge.tsv")
set_tests_properties(cli_tune_then_run PROPERTIES PASS_REGULAR_EXPRESSION
  "tuned cost is [0-9.]+ % of the published.*gains: .*tuned.toml.*plot: .*4 of 4 run")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad_gains.toml "form = \"rate-independent\"\n[z]\ng = 0.3\nti = -5\n")
add_test(NAME cli_run_bad_gains
  COMMAND ipamacs run ${PROJECT_SOURCE_DIR}/data/patterns/wedge_force_feedback.txt
          --rig ${PROJECT_SOURCE_DIR}/data/rig/wedge.toml --gains ${CMAKE_CURRENT_BINARY_DIR}/bad_gains.toml
          --log ${CMAKE_CURRENT_BINARY_DIR}/bad_gains_run.tsv)
set_tests_properties(cli_run_bad_gains PROPERTIES
  PASS_REGULAR_EXPRESSION "bad_gains.toml:4:6: \\[z\\] ti: expected a number > 0")

# The real-time path: rt-check reports finite statistics; a run on the loopback rig
# (wall-clock periods, threaded log) writes every row and reports its timing.
add_test(NAME cli_rt_check
  COMMAND ipamacs rt-check --freq 500 --duration 0.5)
set_tests_properties(cli_rt_check PROPERTIES ${WALLCLOCK} PASS_REGULAR_EXPRESSION
  "periods: +250 of 2\\.000 ms.*wake-up: +median [0-9.]+ µs, p99 [0-9.]+ µs, p99\\.9 [0-9.]+ µs, max [0-9.]+ µs")
add_test(NAME cli_run_loopback
  COMMAND ipamacs run ${PROJECT_SOURCE_DIR}/data/patterns/sawtooth.txt --rig ${PROJECT_SOURCE_DIR}/data/rig/loopback.toml
          --freq 50 --log ${CMAKE_CURRENT_BINARY_DIR}/loopback.tsv)
set_tests_properties(cli_run_loopback PROPERTIES ${WALLCLOCK} PASS_REGULAR_EXPRESSION
  "9 of 9 run, 450 periods.*450 rows.*timing: +4[0-9][0-9] wake-ups: median")

# Motor fit (docs/protocols.md#motor-fit): the committed 1 s sample (truth: Mc = 0.8e-3 N·m, U± =
# ±0.3 V, D = 2 rad/s, see data/motor/truth.toml) from the reference rig's start (D = 0); the
# fitted rig file drives a move. Then the full data set from its generator.
add_test(NAME cli_fit_motor_sample
  COMMAND ${CMAKE_COMMAND} -E env sh -c
          "$<TARGET_FILE:ipamacs> fit motor ${PROJECT_SOURCE_DIR}/data/motor/sample_5hz_1s.tsv --axis x --free coulomb,deadzone,backlash --out ${CMAKE_CURRENT_BINARY_DIR}/motor_fitted.toml && $<TARGET_FILE:ipamacs> simulate move --axis x --to 0.5 --velocity 2 --rig ${CMAKE_CURRENT_BINARY_DIR}/motor_fitted.toml --log ${CMAKE_CURRENT_BINARY_DIR}/motor_mv.tsv")
set_tests_properties(cli_fit_motor_sample PROPERTIES PASS_REGULAR_EXPRESSION
  "converged.*coulomb +0\\.0008 +0\\.000(79|80)[0-9]*.*backlash +0 +(1\\.9[5-9]|2\\.0[0-4])[0-9]*.*rig file:.*result: +final 0\\.500")
add_test(NAME cli_fit_motor_data_set
  COMMAND ${CMAKE_COMMAND} -E env sh -c
          "bash ${PROJECT_SOURCE_DIR}/data/motor/generate.sh $<TARGET_FILE:ipamacs> ${CMAKE_CURRENT_BINARY_DIR}/motor > /dev/null && $<TARGET_FILE:ipamacs> fit motor ${CMAKE_CURRENT_BINARY_DIR}/motor/sine_0.1hz.tsv ${CMAKE_CURRENT_BINARY_DIR}/motor/sine_1hz.tsv ${CMAKE_CURRENT_BINARY_DIR}/motor/sine_5hz.tsv ${CMAKE_CURRENT_BINARY_DIR}/motor/sine_20hz.tsv --axis x --plot ${CMAKE_CURRENT_BINARY_DIR}/motor/fit.png")
set_tests_properties(cli_fit_motor_data_set PROPERTIES PASS_REGULAR_EXPRESSION
  "4 log\\(s\\).*converged.*viscous +1e-06 +1\\.0[0-2][0-9]*e-06.*coulomb +0\\.0008 +0\\.000(79[0-9]|80[0-2]).*plot: ")
add_test(NAME cli_fit_motor_missing_column
  COMMAND ipamacs fit motor ${PROJECT_SOURCE_DIR}/data/motor/sample_5hz_1s.tsv --position encoder)
set_tests_properties(cli_fit_motor_missing_column PROPERTIES
  PASS_REGULAR_EXPRESSION "no column 'encoder'")

# The TG study (docs/protocols.md#arx) end to end: at 0.1 Hz the integrator is the sampled integral
# of the commanded velocity (a1 = −1, b1 = T = 0.02 s); at 5 Hz the TG's ramp pulls the fitted
# pole past 1 (a1 < −1.01, see tests/experiments/tg_study_test.cpp). The 0.1 Hz log it
# writes re-fits to the same model with `fit arx`.
add_test(NAME cli_experiment_tg_study
  COMMAND ipamacs experiment tg-study --freqs 0.1,5 --duration 10
          --out-dir ${CMAKE_CURRENT_BINARY_DIR}/tg --plot ${CMAKE_CURRENT_BINARY_DIR}/tg/r2.png)
set_tests_properties(cli_experiment_tg_study PROPERTIES PASS_REGULAR_EXPRESSION
  "0\\.1 Hz: 499 rows; a1 = -(1|0\\.99999[0-9]*|1\\.00000[0-9]*) [^\n]* b1 = \\+0\\.0(19999|20000)[^\n]*\n  5 Hz: 499 rows; a1 = -1\\.0[1-9][^\n]*free-run simulation -.*plot: +[^\n]*r2.png")
add_test(NAME cli_fit_arx_tg_log
  COMMAND ipamacs fit arx ${CMAKE_CURRENT_BINARY_DIR}/tg/tg_sine_0.1Hz.tsv
          --input commanded_velocity_mm_s --output tg_position_mm --na 1 --nb 1 --nk 1)
set_tests_properties(cli_fit_arx_tg_log PROPERTIES DEPENDS cli_experiment_tg_study
  PASS_REGULAR_EXPRESSION "a1  = -(1|0\\.99999[0-9]*|1\\.00000[0-9]*) .*b1  = \\+0\\.0(19999|20000)")

# The force-feedback grid (docs/protocols.md#wedge) end to end: 25 runs of the published gains, all
# finite, nothing clipped or aborted (about 0.2 s in Release, a few s under Sanitize); the
# pattern it wrote re-runs through `ipamacs run` to the very same log (but for the two logs'
# metadata lines, docs/file_formats.md#log-metadata, which name their commands).
add_test(NAME cli_experiment_wedge_grid
  COMMAND ipamacs experiment wedge-grid --out ${CMAKE_CURRENT_BINARY_DIR}/wedge_grid
          --plot ${CMAKE_CURRENT_BINARY_DIR}/wedge_grid/grid.png)
set_tests_properties(cli_experiment_wedge_grid PROPERTIES PASS_REGULAR_EXPRESSION
  "\\| 0\\.2 \\| 5 \\| [0-9.]+ \\| [0-9.]+ \\| \\+[0-9.]+ \\| -[0-9.]+ \\|.*25 runs in .*0 clip\\(s\\) at axis velocity or travel limits, 0 aborted run\\(s\\).*plot: +[^\n]*grid.png")
add_test(NAME cli_wedge_grid_rerun_is_identical
  COMMAND ${CMAKE_COMMAND} -E env sh -c
          "$<TARGET_FILE:ipamacs> run ${CMAKE_CURRENT_BINARY_DIR}/wedge_grid/wedge_1mN_0.25mm_s.txt --rig ${PROJECT_SOURCE_DIR}/data/rig/wedge.toml --log-header --log ${CMAKE_CURRENT_BINARY_DIR}/wedge_grid/published/rerun.tsv > /dev/null && grep -v '^# [a-z_]*: ' ${CMAKE_CURRENT_BINARY_DIR}/wedge_grid/published/rerun.tsv > ${CMAKE_CURRENT_BINARY_DIR}/wedge_grid/published/rerun_rows.tsv && grep -v '^# [a-z_]*: ' ${CMAKE_CURRENT_BINARY_DIR}/wedge_grid/published/wedge_1mN_0.25mm_s.tsv > ${CMAKE_CURRENT_BINARY_DIR}/wedge_grid/published/grid_rows.tsv && ${CMAKE_COMMAND} -E compare_files ${CMAKE_CURRENT_BINARY_DIR}/wedge_grid/published/rerun_rows.tsv ${CMAKE_CURRENT_BINARY_DIR}/wedge_grid/published/grid_rows.tsv")
set_tests_properties(cli_wedge_grid_rerun_is_identical PROPERTIES DEPENDS cli_experiment_wedge_grid)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/wedge_grid_bad_gains.toml "[z]\ng = -1\n")
add_test(NAME cli_wedge_grid_bad_gains
  COMMAND ipamacs experiment wedge-grid --gains ${CMAKE_CURRENT_BINARY_DIR}/wedge_grid_bad_gains.toml
          --out ${CMAKE_CURRENT_BINARY_DIR}/never_grid)
set_tests_properties(cli_wedge_grid_bad_gains PROPERTIES
  PASS_REGULAR_EXPRESSION "wedge_grid_bad_gains.toml:2:5: \\[z\\] g: expected a finite number > 0")
add_test(NAME cli_wedge_grid_unknown_filter
  COMMAND ipamacs experiment wedge-grid --filter butterworth --out ${CMAKE_CURRENT_BINARY_DIR}/never_grid)
set_tests_properties(cli_wedge_grid_unknown_filter PROPERTIES
  PASS_REGULAR_EXPRESSION "--filter: butterworth not in")
# experiment reproduce (docs/protocols.md#reproduce) whole, on reference.toml against the
# published training set (about 4 s in Release): the camera lag is the rig's 32 ms hold plus
# at most a servo cycle, within ±25 % of the published 32 ms but not equal to it; the report
# and the figure are written. An unknown id in the published file is a located error.
add_test(NAME cli_experiment_reproduce
  COMMAND ipamacs experiment reproduce --published ${PROJECT_SOURCE_DIR}/data/published/thesis_2008.toml
          --out ${CMAKE_CURRENT_BINARY_DIR}/reproduce --plot)
set_tests_properties(cli_experiment_reproduce PROPERTIES PASS_REGULAR_EXPRESSION
  "\\| tracking\\.sawtooth_abs\\.c\\.r2 \\| \\[0\\.9985, 0\\.9988\\] \\|.*\\| camera\\.lag_s \\| 0\\.032 \\| 0\\.032[0-9]* \\| within tolerance \\|.*\\| tg\\.5hz\\.r2_free_run \\| — \\|.*\\| calibration\\.168mg\\.error_pct \\| — \\|.*report\\.csv.*plot: +[^\n]*wedge\\.png")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/reproduce_bad.toml "\"camera.lag_s\" = 0.032\n\"wedge.3mN.reach_s\" = 1\n")
add_test(NAME cli_experiment_reproduce_unknown_id
  COMMAND ipamacs experiment reproduce --published ${CMAKE_CURRENT_BINARY_DIR}/reproduce_bad.toml
          --out ${CMAKE_CURRENT_BINARY_DIR}/never_reproduce)
set_tests_properties(cli_experiment_reproduce_unknown_id PROPERTIES PASS_REGULAR_EXPRESSION
  "reproduce_bad\\.toml:2:1: unknown metric id 'wedge\\.3mN\\.reach_s' \\(known ids: tracking\\.sawtooth_abs\\.c\\.r2, ")
# Smoothing and stability (docs/control_laws.md#smoothing): the published gains with the 10-sample
# mean and the 10 Hz low-pass, step metrics and the linearised loop's margins per case.
add_test(NAME cli_experiment_filter_study
  COMMAND ipamacs experiment filter-study --seeds 2 --out ${CMAKE_CURRENT_BINARY_DIR}/filter_study
          --plot ${CMAKE_CURRENT_BINARY_DIR}/filter_study/fs.png)
set_tests_properties(cli_experiment_filter_study PROPERTIES PASS_REGULAR_EXPRESSION
  "published, mean 10: noise-free overshoot [0-9.]+ %.*phase margin [0-9.]+ deg.*published, lowpass 10 Hz \\(on the mean 10\\): noise-free overshoot.*plot: +[^\n]*fs.png")

# The force-sensor calibration chain (docs/protocols.md#calibration-runs,
# docs/protocols.md#sensor-calibration) on the simulated rig: five weight runs and the spring run,
# ipamacs calibrate, then force feedback on the wedge with the new file
# (scripts/calibration_chain.sh; about 1.5 s in Release, 8 s under Sanitize).
add_test(NAME cli_calibration_chain
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/calibration_chain.sh ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/calibration_chain)
set_tests_properties(cli_calibration_chain PROPERTIES
  PASS_REGULAR_EXPRESSION "calibration chain: PASSED")
# Bad calibration input: a clear message, and no calibration file written.
add_test(NAME cli_calibrate_no_pick_up
  COMMAND ipamacs calibrate --weight 43mg=${CMAKE_CURRENT_BINARY_DIR}/saw.tsv
          --spring ${CMAKE_CURRENT_BINARY_DIR}/saw.tsv
          --out ${CMAKE_CURRENT_BINARY_DIR}/never_written.calib)
set_tests_properties(cli_calibrate_no_pick_up PROPERTIES DEPENDS cli_run_sawtooth
  PASS_REGULAR_EXPRESSION "saw.tsv: every hold is at Z = 0.0000 mm: no pick-up")
add_test(NAME cli_calibrate_bad_mass
  COMMAND ipamacs calibrate --weight 43=w.tsv --spring s.tsv
          --out ${CMAKE_CURRENT_BINARY_DIR}/never_written.calib)
set_tests_properties(cli_calibrate_bad_mass PROPERTIES
  PASS_REGULAR_EXPRESSION "--weight '43=w.tsv': expected MASS=LOG with MASS in mg or g")
add_test(NAME cli_no_calibration_after_bad_input
  COMMAND ${CMAKE_COMMAND} -E rm ${CMAKE_CURRENT_BINARY_DIR}/never_written.calib)
set_tests_properties(cli_no_calibration_after_bad_input PROPERTIES
  WILL_FAIL TRUE DEPENDS "cli_calibrate_no_pick_up;cli_calibrate_bad_mass")
# The read-back gate: the chain's 51 mg log labelled 43 mg reads back ~+12 % off: status 5,
# nothing written (--max-error, --force; identification/fit_gates.h).
set(_chain ${CMAKE_CURRENT_BINARY_DIR}/calibration_chain)
add_test(NAME cli_calibrate_mislabelled_weight
  COMMAND bash -c "$<TARGET_FILE:ipamacs> calibrate --weight 43mg=${_chain}/weight_51mg.tsv --weight 100mg=${_chain}/weight_100mg.tsv --weight 168mg=${_chain}/weight_168mg.tsv --spring ${_chain}/spring.tsv --probe-stiffness 500 --out ${CMAKE_CURRENT_BINARY_DIR}/mislabelled.calib > ${CMAKE_CURRENT_BINARY_DIR}/mislabelled.txt; s=$?; test $s -eq 5 && test ! -e ${CMAKE_CURRENT_BINARY_DIR}/mislabelled.calib && grep 'REFUSED: the 43 mg weight reads back +' ${CMAKE_CURRENT_BINARY_DIR}/mislabelled.txt && echo REFUSED-OK")
set_tests_properties(cli_calibrate_mislabelled_weight PROPERTIES DEPENDS cli_calibration_chain
  PASS_REGULAR_EXPRESSION "REFUSED-OK")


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
# check refuses what run would refuse, at the value's location (issue 13).
add_test(NAME cli_check_bad_rig_table
  COMMAND ipamacs check ${PROJECT_SOURCE_DIR}/data/patterns/sawtooth.txt
          --rig ${PROJECT_SOURCE_DIR}/tests/data/rig_bad_table.toml)
set_tests_properties(cli_check_bad_rig_table PROPERTIES
  PASS_REGULAR_EXPRESSION "rig_bad_table.toml:2:2: unknown table '\\[stagee\\]'")
add_test(NAME cli_check_bad_rig_servo_cycle
  COMMAND ipamacs check ${PROJECT_SOURCE_DIR}/data/patterns/sawtooth.txt
          --rig ${PROJECT_SOURCE_DIR}/tests/data/rig_bad_servo_cycle.toml)
set_tests_properties(cli_check_bad_rig_servo_cycle PROPERTIES
  PASS_REGULAR_EXPRESSION "rig_bad_servo_cycle.toml:3:17: \\[stage\\] servo_cycle_s = 1: expected a servo cycle <= ")
include(hw_analog.cmake)
include(hw_comedi.cmake)

# The fault table (tests/faults/cases.txt): bad inputs and injected faults through the CLI,
# each with its exit status, a message fragment and what must (not) be on disk.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/faults/cases.txt _fault_text)
string(REGEX MATCHALL "(^|\n)[a-z0-9_]+ \\|" _fault_heads "${_fault_text}")
foreach(_head IN LISTS _fault_heads)
  string(REGEX MATCH "[a-z0-9_]+" _name "${_head}")
  add_test(NAME fault_${_name}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/faults/run_case.sh $<TARGET_FILE:ipamacs>
            ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/faults
            ${CMAKE_CURRENT_SOURCE_DIR}/faults/cases.txt ${_name})
  set_tests_properties(fault_${_name} PROPERTIES TIMEOUT 180 LABELS fault)
  # Cases on wall-clock rigs (loopback, emulator) share timing with the other such tests.
  string(REGEX MATCH "(^|\n)${_name} \\|[^\n]*" _line "${_fault_text}")
  if(_line MATCHES "loopback|emulat")
    set_tests_properties(fault_${_name} PROPERTIES RESOURCE_LOCK wallclock)
  endif()
endforeach()
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/faults/cases.txt)
# ThreadSanitizer: the executables whose tests start threads (label tsan above).
add_custom_target(tsan_tests DEPENDS hw_tests hw_analog_tests hw_gcs_tests controller_thread_tests live_tests
                  session_tests)

# The live view (live/): the ring, the HTTP server (status, event stream, stop, token,
# traversal) on ephemeral ports, and the page in headless Chromium during a paced run.
add_executable(live_tests live/period_ring_test.cpp live/live_server_test.cpp)
target_link_libraries(live_tests PRIVATE ipamacs::live PkgConfig::HTTPLIB nlohmann_json::nlohmann_json
                      GTest::gtest GTest::gtest_main Threads::Threads)
gtest_discover_tests(live_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS tsan)
add_test(NAME browser_live_view
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/browser/live_view_test.py
                 --ipamacs $<TARGET_FILE:ipamacs> --data ${PROJECT_SOURCE_DIR}/data
                 --out ${CMAKE_CURRENT_BINARY_DIR}/browser)
set_tests_properties(browser_live_view PROPERTIES ${WALLCLOCK} TIMEOUT 240
                     PASS_REGULAR_EXPRESSION "\nOK\n")
