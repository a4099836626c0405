# ipamacs::hw — the hardware boundary (interfaces) and the real-time clock. Knows
# nothing of the model. ipamacs::hw_sim binds the interfaces to the simulated rig.
add_library(ipamacs_hw latency_histogram.cpp realtime_clock.cpp realtime_setup.cpp)
target_link_libraries(ipamacs_hw PUBLIC Threads::Threads)
add_library(ipamacs::hw ALIAS ipamacs_hw)
target_include_directories(ipamacs_hw PUBLIC ${PROJECT_SOURCE_DIR})

add_library(ipamacs_hw_sim sim/sim_rig.cpp sim/rig_factory.cpp)
add_library(ipamacs::hw_sim ALIAS ipamacs_hw_sim)
target_link_libraries(ipamacs_hw_sim PUBLIC ipamacs::hw ipamacs::model)

# PI GCS stage controllers (client, axis) and their emulator.
add_subdirectory(gcs)
