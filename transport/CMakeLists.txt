# RAII layer over the Cyclone DDS C API: the only code in the project that
# includes dds/dds.h. Public headers need only the generated teleop.h.
add_library(teleop_transport STATIC
  src/error.cpp
  src/entity.cpp
  src/qos.cpp
  src/log_capture.cpp
  src/participant.cpp
  src/endpoint.cpp
  src/waitset.cpp
  src/listener.cpp
  src/shutdown.cpp
  src/config.cpp
  src/security.cpp
)
target_include_directories(teleop_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(teleop_transport
  PUBLIC teleop_idl CycloneDDS::ddsc
  PRIVATE teleop_stop_signals Threads::Threads teleop_warnings)
