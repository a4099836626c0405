# ipamacs::experiments — the published experiments (docs/protocols.md#arx,
# docs/protocols.md#experiments) as programs on the simulated rig: the control program (controller)
# drives hw/sim, identification fits.
add_library(ipamacs_experiments tg_study.cpp wedge_grid.cpp filter_study.cpp tracking_study.cpp
            reproduce.cpp twin_fit.cpp)
add_library(ipamacs::experiments ALIAS ipamacs_experiments)
target_include_directories(ipamacs_experiments PUBLIC ${IPAMACS_INCLUDES})
target_link_libraries(ipamacs_experiments
  PUBLIC ipamacs::identification ipamacs::model ipamacs::controller ipamacs::session ipamacs::hw_rig ipamacs::tuning)
target_link_libraries(ipamacs_experiments PRIVATE Eigen3::Eigen Threads::Threads ipamacs::core_toml NLopt::nlopt
                      tomlplusplus::tomlplusplus)
