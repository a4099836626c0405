# libFuzzer targets for the file parsers (issue 4), built only with -DIPAMACS_FUZZ=ON and
# clang++. Each fuzzer compiles the parser sources itself with the fuzzing flags (coverage
# instrumentation + ASan + UBSan), so nothing else in the tree changes. Commands: README.md.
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

# The rig parser pulls in model defaults and types: compile the whole model library's
# sources (taken from its target, so the list stays in step) and link what it links.
get_target_property(model_sources ipamacs_model SOURCES)
get_target_property(model_dir ipamacs_model SOURCE_DIR)
get_target_property(model_libraries ipamacs_model LINK_LIBRARIES)
list(TRANSFORM model_sources PREPEND ${model_dir}/)
ipamacs_add_fuzzer(rig_file_fuzz rig_file_fuzz.cpp ${model_sources})
target_link_libraries(rig_file_fuzz PRIVATE ${model_libraries})
