# ipamacs::hw_analog — the analog stage drive: our trajectory generator and servo-filter
# replicas (ipamacs::pmd) run on the host against a ServoIo (encoder in, amplifier command
# voltage out), as a MotionAxis. No model: ModelServoIo, the ServoIo on the model's drive,
# is in ipamacs::hw_sim.
add_library(ipamacs_hw_analog analog_axis.cpp)
add_library(ipamacs::hw_analog ALIAS ipamacs_hw_analog)
target_link_libraries(ipamacs_hw_analog PUBLIC ipamacs::hw ipamacs::pmd Threads::Threads)
