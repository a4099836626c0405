cmake_minimum_required(VERSION 3.25)
project(ipamacs VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(GNUInstallDirs)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Sanitize: ASan + UBSan with debug info; the test suite must pass under it.
set(CMAKE_CXX_FLAGS_SANITIZE
    "-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined"
    CACHE STRING "Flags for the Sanitize build type" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined" CACHE STRING "" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS_SANITIZE "-fsanitize=address,undefined" CACHE STRING "" FORCE)
# Tsan: ThreadSanitizer; scripts/build.sh Tsan builds only the threaded tests (tsan_tests).
set(CMAKE_CXX_FLAGS_TSAN "-O1 -g -fno-omit-frame-pointer -fsanitize=thread"
    CACHE STRING "Flags for the Tsan build type" FORCE)
set(CMAKE_EXE_LINKER_FLAGS_TSAN "-fsanitize=thread" CACHE STRING "" FORCE)
set(CMAKE_SHARED_LINKER_FLAGS_TSAN "-fsanitize=thread" CACHE STRING "" FORCE)

option(IPAMACS_WERROR "Treat warnings as errors" OFF)
option(IPAMACS_FUZZ "Build the libFuzzer targets in fuzz/ (clang++; see fuzz/README.md)" OFF)
option(IPAMACS_FUZZ_REPLAY "Replay each fuzz target's corpus as a ctest test (any compiler)" ON)
option(IPAMACS_WITH_COMEDI
       "Build the comedilib backend of DAQ boards (OFF: no libcomedi-dev needed; real boards are then refused with a message, the software board remains)"
       ON)
add_compile_options(-Wall -Wextra -Wpedantic)
if(IPAMACS_WERROR)
  add_compile_options(-Werror)
endif()

# ---- dependencies (all Debian 12 packages; scripts/install-deps.sh) ----------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6 REQUIRED)
find_package(Ceres 2 REQUIRED)
find_package(NLopt REQUIRED)
find_package(muparser REQUIRED)
find_package(tomlplusplus 3 REQUIRED)
find_package(CLI11 2 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(PkgConfig REQUIRED)
if(IPAMACS_WITH_COMEDI)
  pkg_check_modules(COMEDI REQUIRED IMPORTED_TARGET comedilib)
endif()
# The live view's HTTP server (live/): Debian's compiled cpp-httplib, with its own flags.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(Threads REQUIRED)

enable_testing()

# The libraries' include root: the source tree when building, include/ipamacs when installed.
set(IPAMACS_INCLUDES "$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>"
                     "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/ipamacs>")
# The build tree's data root (core/data_dir.h): build/<type>/share/ipamacs/data is the source
# tree's data/, as <prefix>/share/ipamacs/data is after `cmake --install`.
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/share/ipamacs)
file(CREATE_LINK ${PROJECT_SOURCE_DIR}/data ${CMAKE_BINARY_DIR}/share/ipamacs/data SYMBOLIC)

# One library per folder; the dependency arrows point as STYLE.md says:
# model <- hw(sim) <- controller ; model <- identification ; tuning -> controller+hw
# session -> controller+hw (the run session; app and experiments use it)
# core (header-only, no dependency) sits below all of them; pmd (the motion card, no
# dependency) below model and the hardware backends that run its replicas.
add_subdirectory(core)
add_subdirectory(pmd)
add_subdirectory(model)
add_subdirectory(hw)
add_subdirectory(controller)
add_subdirectory(session)
add_subdirectory(identification)
add_subdirectory(tuning)
add_subdirectory(experiments)
add_subdirectory(live)
add_subdirectory(app)
add_subdirectory(bench)
add_subdirectory(tests)
if(IPAMACS_FUZZ OR IPAMACS_FUZZ_REPLAY)
  add_subdirectory(fuzz)
endif()

# install(): the libraries as ipamacs:: targets with find_package(ipamacs), the CLI, the data
# (docs/packaging.md).
include(cmake/install.cmake)

# The motion card and the hardware backends never pull in the ODE model (and so SUNDIALS):
# a link that adds it fails the configuration (cmake/link_rules.cmake).
include(cmake/link_rules.cmake)
foreach(target ipamacs_pmd ipamacs_hw ipamacs_hw_analog ipamacs_hw_comedi ipamacs_hw_comedi_config
               ipamacs_rig_table ipamacs_hw_gcs)
  ipamacs_forbid_links(${target} "^ipamacs_model$" "^SUNDIALS::")
endforeach()
