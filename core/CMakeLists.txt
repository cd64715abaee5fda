file(GLOB_RECURSE CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(caslayout_core STATIC ${CORE_SOURCES})
target_include_directories(caslayout_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(caslayout_core PUBLIC EIGEN_DONT_PARALLELIZE
                           CASLAYOUT_VERSION="${PROJECT_VERSION}")
target_link_libraries(caslayout_core PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json)
caslayout_pch(caslayout_core)
