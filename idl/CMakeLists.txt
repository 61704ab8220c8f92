# The wire contract. idlc_generate() yields an INTERFACE library whose sources
# (the generated teleop.c) would be compiled again by every target linking it;
# wrap the generated code ONCE in a static library and link that everywhere.
# The generated C is exempt from the project's warning flags, and its include
# directory is exported as SYSTEM so including teleop.h from C++ code built
# with -Werror cannot trip on generated code.
idlc_generate(TARGET teleop_idl_generated FILES ${CMAKE_CURRENT_SOURCE_DIR}/teleop.idl)

set(TELEOP_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR})
add_library(teleop_idl STATIC ${TELEOP_IDL_OUT}/teleop.c ${TELEOP_IDL_OUT}/teleop.h)
add_dependencies(teleop_idl teleop_idl_generated_generate)
set_target_properties(teleop_idl PROPERTIES LINKER_LANGUAGE C POSITION_INDEPENDENT_CODE ON)
target_include_directories(teleop_idl SYSTEM PUBLIC ${TELEOP_IDL_OUT})
target_link_libraries(teleop_idl PUBLIC CycloneDDS::ddsc)
