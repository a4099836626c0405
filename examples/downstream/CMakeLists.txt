# A program of your own on the installed ipamacs (docs/packaging.md): find_package(ipamacs),
# link the namespaced targets, nothing else of the source tree.
#   cmake -S examples/downstream -B build/downstream -DCMAKE_PREFIX_PATH=PREFIX
#   cmake --build build/downstream && build/downstream/hold_force
cmake_minimum_required(VERSION 3.25)
project(ipamacs_downstream LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(ipamacs 0.1 REQUIRED)

add_executable(hold_force hold_force.cpp)
target_link_libraries(hold_force PRIVATE ipamacs::controller ipamacs::hw_sim ipamacs::model)
# Where the installed data is (core/data_dir.h reads IPAMACS_DATA_DIR at run time; this is
# only the default the program falls back on).
target_compile_definitions(hold_force PRIVATE HOLD_FORCE_DATA_DIR="${ipamacs_DATA_DIR}")
