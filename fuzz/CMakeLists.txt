# Fuzz targets for every file reader (issues 4, 13): pattern, calibration, rig and gains files
# and the log reader of `fit`/`calibrate`. Commands: README.md.
#
#  - Replay (IPAMACS_FUZZ_REPLAY, on by default, any compiler): each target's source with
#    replay_main.cpp, linked to the normal libraries of the build (so the Sanitize build
#    replays under ASan+UBSan), runs every file of its committed corpus; one ctest test per
#    target, fuzz_replay_<name>, taking seconds.
#  - libFuzzer (IPAMACS_FUZZ, clang++ only): each fuzzer compiles the parser sources itself
#    with the fuzzing flags (coverage instrumentation + ASan + UBSan), so nothing else in the
#    tree changes.

set(fuzz_targets pattern_file calibration_file rig_file gains_file log_table)

if(IPAMACS_FUZZ_REPLAY)
  set(replay_libraries_pattern_file ipamacs::controller)
  set(replay_libraries_calibration_file ipamacs::controller)
  set(replay_libraries_gains_file ipamacs::controller)
  set(replay_libraries_rig_file ipamacs::model)
  set(replay_libraries_log_table ipamacs::identification)
  foreach(name IN LISTS fuzz_targets)
    add_executable(fuzz_replay_${name} replay_main.cpp ${name}_fuzz.cpp)
    target_link_libraries(fuzz_replay_${name} PRIVATE ${replay_libraries_${name}})
    add_test(NAME fuzz_replay_${name}
             COMMAND fuzz_replay_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    # The rig target's strict mode: an unlocated std::exception is a finding too.
    set_tests_properties(fuzz_replay_${name} PROPERTIES ENVIRONMENT IPAMACS_FUZZ_STRICT=1
                                                        TIMEOUT 120)
  endforeach()
endif()

if(NOT IPAMACS_FUZZ)
  return()
endif()

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "IPAMACS_FUZZ=ON needs clang++ with libFuzzer (Debian: clang "
                      "libclang-rt-14-dev); configure with CXX=clang++")
endif()

set(IPAMACS_FUZZ_FLAGS
    -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g -O1)

function(ipamacs_add_fuzzer name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${IPAMACS_FUZZ_FLAGS})
  target_link_options(${name} PRIVATE ${IPAMACS_FUZZ_FLAGS})
endfunction()

set(controller_dir ${PROJECT_SOURCE_DIR}/controller)

ipamacs_add_fuzzer(pattern_file_fuzz pattern_file_fuzz.cpp
                   ${controller_dir}/pattern_file.cpp ${controller_dir}/expression.cpp)
target_link_libraries(pattern_file_fuzz PRIVATE muparser::muparser)

ipamacs_add_fuzzer(calibration_file_fuzz calibration_file_fuzz.cpp
                   ${controller_dir}/calibration_file.cpp)

# ForcePidGains::validate lives in force_pid.cpp.
ipamacs_add_fuzzer(gains_file_fuzz gains_file_fuzz.cpp
                   ${controller_dir}/gains_file.cpp ${controller_dir}/force_pid.cpp)
target_link_libraries(gains_file_fuzz PRIVATE tomlplusplus::tomlplusplus)

ipamacs_add_fuzzer(log_table_fuzz log_table_fuzz.cpp
                   ${PROJECT_SOURCE_DIR}/identification/log_table.cpp)

# The rig parser pulls in model defaults and types: compile the whole model library's
# sources (taken from its target, so the list stays in step) and link what it links.
get_target_property(model_sources ipamacs_model SOURCES)
get_target_property(model_dir ipamacs_model SOURCE_DIR)
get_target_property(model_libraries ipamacs_model LINK_LIBRARIES)
list(TRANSFORM model_sources PREPEND ${model_dir}/)
ipamacs_add_fuzzer(rig_file_fuzz rig_file_fuzz.cpp ${model_sources})
target_link_libraries(rig_file_fuzz PRIVATE ${model_libraries})
