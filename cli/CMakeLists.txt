# The one binary. Each subcommand lives in its own cmd_*.cpp and registers itself
# (static registrar); they are compiled into the executable, not a library, so
# the linker cannot drop the registrations.
file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(caslayout ${CLI_SOURCES})
target_link_libraries(caslayout PRIVATE caslayout_train caslayout_infer caslayout_eval caslayout_monitor caslayout_serve)
caslayout_pch(caslayout)
set_target_properties(caslayout PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# Eigen renamed to its own namespace (see the file): it cannot use the target's precompiled Eigen.
set_source_files_properties(bench_eigen_baseline.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
