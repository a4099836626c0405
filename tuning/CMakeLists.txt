# ipamacs::tuning — force-controller gains from closed-loop simulation (docs/protocols.md#tuning):
# the real control program on the simulated rig, optimised with NLopt.
add_library(ipamacs_tuning force_step.cpp loop_analysis.cpp step_metrics.cpp tuner.cpp task.cpp variants.cpp validation.cpp
            shard.cpp approach_bound.cpp)
add_library(ipamacs::tuning ALIAS ipamacs_tuning)
target_include_directories(ipamacs_tuning PUBLIC ${IPAMACS_INCLUDES})
target_link_libraries(ipamacs_tuning PUBLIC ipamacs::controller ipamacs::hw_sim ipamacs::rig_table
                      tomlplusplus::tomlplusplus
                      PRIVATE Eigen3::Eigen NLopt::nlopt Threads::Threads ipamacs::core_toml ipamacs::hw_gcs)
