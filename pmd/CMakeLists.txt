# ipamacs::pmd — the motion card (PMD motion processor) in its integer units: trajectory
# generator and servo-filter replicas, units, encoder, and an axis's card settings. No
# dependency but the C++ standard library: model/ (the simulated stage) and the hardware
# backends that run the replicas on the host (hw_analog, hw_comedi) share it.
add_library(ipamacs_pmd axis_params.cpp servo_filter.cpp trajectory_generator.cpp)
add_library(ipamacs::pmd ALIAS ipamacs_pmd)
target_include_directories(ipamacs_pmd PUBLIC ${IPAMACS_INCLUDES})
