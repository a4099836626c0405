# ipamacs::hw_gcs — PI GCS controllers behind the hardware boundary: byte transports (TCP,
# serial), the GCS client and the MotionAxis over it. Knows the interfaces only, no model.
add_library(ipamacs_hw_gcs gcs_transport.cpp gcs_client.cpp gcs_axis.cpp profile_replica.cpp
            sent_replica_axis.cpp)
add_library(ipamacs::hw_gcs ALIAS ipamacs_hw_gcs)
target_link_libraries(ipamacs_hw_gcs PUBLIC ipamacs::hw)

# ipamacs::hw_gcs_emulator — a GCS controller in software with model/ stages behind it: the
# command interpreter (no I/O) and the TCP/pty server around it
# (`ipamacs emulate gcs`, and what the hw_gcs tests drive).
add_library(ipamacs_hw_gcs_emulator gcs_interpreter.cpp gcs_emulator.cpp)
add_library(ipamacs::hw_gcs_emulator ALIAS ipamacs_hw_gcs_emulator)
target_link_libraries(ipamacs_hw_gcs_emulator PUBLIC ipamacs::hw_gcs ipamacs::model
                      PRIVATE Threads::Threads)
