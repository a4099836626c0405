# ipamacs::hw — the hardware boundary (interfaces) and the real-time clock. Knows
# nothing of the model. ipamacs::hw_sim binds the interfaces to the simulated rig.
add_library(ipamacs_hw device_lock.cpp latency_histogram.cpp realtime_clock.cpp realtime_setup.cpp)
target_link_libraries(ipamacs_hw PUBLIC ipamacs::core Threads::Threads)
add_library(ipamacs::hw ALIAS ipamacs_hw)
target_include_directories(ipamacs_hw PUBLIC ${IPAMACS_INCLUDES})

# It also holds ModelServoIo (sim/model_servo_io.h), the analog axis' ServoIo on the model's
# drive, so that hw_analog itself never links the model.
add_library(ipamacs_hw_sim sim/sim_rig.cpp sim/model_servo_io.cpp)
add_library(ipamacs::hw_sim ALIAS ipamacs_hw_sim)
target_link_libraries(ipamacs_hw_sim PUBLIC ipamacs::hw ipamacs::hw_analog ipamacs::model)

# PI GCS stage controllers (client, axis) and their emulator.
add_subdirectory(gcs)

# ipamacs::hw_rig — the rig file's choice of backends (make_rig_backend, backends registered by
# name in rig_backend_registry.h): simulated, loopback, or hardware per part (HardwareRig: GCS or analog axes, comedi DAQ, the rest
# simulated, wall clock).
add_library(ipamacs_hw_rig rig/rig_factory.cpp rig/rig_backend_registry.cpp rig/hardware_config.cpp
            rig/hardware_rig.cpp)
add_library(ipamacs::hw_rig ALIAS ipamacs_hw_rig)
target_link_libraries(ipamacs_hw_rig PUBLIC ipamacs::hw_sim ipamacs::hw_gcs ipamacs::hw_comedi
                      ipamacs::hw_comedi_config ipamacs::hw_analog ipamacs::model)
add_subdirectory(analog)
add_subdirectory(comedi)
