# ipamacs::hw_analog — the analog stage drive: our trajectory generator and servo-filter
# replicas run on the host against a ServoIo (encoder in, amplifier command voltage out),
# as a MotionAxis; and ModelServoIo, a ServoIo on the model's drive for closed-loop tests.
add_library(ipamacs_hw_analog analog_axis.cpp model_servo_io.cpp)
add_library(ipamacs::hw_analog ALIAS ipamacs_hw_analog)
target_link_libraries(ipamacs_hw_analog PUBLIC ipamacs::hw ipamacs::model Threads::Threads)
