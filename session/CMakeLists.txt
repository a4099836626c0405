# ipamacs::session — the run session around the control program (signals, order of checks,
# readiness and referencing, log writer choice, real-time setup, the run summary): what
# `ipamacs run` and `check` do, as a library. Above controller/ and hw/; the backend comes
# from the caller (a factory), so the session never links the model or a device library.
add_library(ipamacs_session output_paths.cpp run_report.cpp run_session.cpp stop_on_signals.cpp)
add_library(ipamacs::session ALIAS ipamacs_session)
target_include_directories(ipamacs_session PUBLIC ${IPAMACS_INCLUDES})
target_link_libraries(ipamacs_session PUBLIC ipamacs::controller ipamacs::hw)
