# The thin CLI: one executable, subcommands; logic lives in the libraries.
add_executable(ipamacs main.cpp contact.cpp fit.cpp plot.cpp run.cpp simulate.cpp)
target_link_libraries(ipamacs PRIVATE ipamacs::model ipamacs::controller ipamacs::hw_sim ipamacs::identification CLI11::CLI11)
target_compile_definitions(ipamacs PRIVATE
  IPAMACS_DEFAULT_RIG="${PROJECT_SOURCE_DIR}/data/rig/reference.toml"
  IPAMACS_DEFAULT_CALIB="${PROJECT_SOURCE_DIR}/data/calibration/reference.calib"
  IPAMACS_VERSION="${PROJECT_VERSION}")
