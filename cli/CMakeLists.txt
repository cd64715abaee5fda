# The one binary. Each subcommand lives in its own cmd_*.cpp and registers itself
# (static registrar); they are compiled into the executable, not a library, so
# the linker cannot drop the registrations.
file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(caslayout ${CLI_SOURCES})
target_link_libraries(caslayout PRIVATE caslayout_train caslayout_infer caslayout_eval)
set_target_properties(caslayout PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
