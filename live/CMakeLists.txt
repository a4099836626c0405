# ipamacs::live — the live view: the control loop's lock-free feed (a RunMonitor), the HTTP
# server (cpp-httplib) of `ipamacs run --serve` and `ipamacs view`, and the page (live/web/,
# compiled in; its plots are the system's dygraphs). Above controller/; only app/ uses it.
set(IPAMACS_WEB_FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/web/index.html
  ${CMAKE_CURRENT_SOURCE_DIR}/web/app.js
  ${CMAKE_CURRENT_SOURCE_DIR}/web/style.css
)
set(IPAMACS_DYGRAPHS_DIR "/usr/share/javascript/dygraphs" CACHE PATH
    "Where the live view finds dygraph.min.js (Debian's libjs-dygraphs)")
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
          "-DFILES=${IPAMACS_WEB_FILES}" -P ${PROJECT_SOURCE_DIR}/cmake/embed_web.cmake
  DEPENDS ${IPAMACS_WEB_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_web.cmake
  COMMENT "Embedding the live view's page"
  VERBATIM
)
add_library(ipamacs_live
  live_feed.cpp
  live_server.cpp
  served_files.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
)
add_library(ipamacs::live ALIAS ipamacs_live)
target_include_directories(ipamacs_live PUBLIC ${IPAMACS_INCLUDES})
target_compile_definitions(ipamacs_live PRIVATE IPAMACS_DYGRAPHS_DIR="${IPAMACS_DYGRAPHS_DIR}")
target_link_libraries(ipamacs_live
  PUBLIC ipamacs::controller
  PRIVATE PkgConfig::HTTPLIB nlohmann_json::nlohmann_json Threads::Threads)
