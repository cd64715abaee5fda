cmake_minimum_required(VERSION 3.16)
project(caslayout VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Optional: ccache, when installed, shares object files between build trees
# (several build dirs of one checkout compile the same sources).
find_program(CASLAYOUT_CCACHE ccache)
if(CASLAYOUT_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  # The sloppiness lets ccache cache objects built with the precompiled headers below.
  set(CMAKE_CXX_COMPILER_LAUNCHER env CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
      ${CASLAYOUT_CCACHE})
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# The GEMM kernels do not depend on it: core/ops/gemm_kernels_{avx2,avx512}.cpp get their
# own -m flags and are picked at run time, so an OFF build is portable and still fast there.
option(CASLAYOUT_NATIVE "Compile everything else with -march=native (Eigen, elementwise ops)" ON)
option(CASLAYOUT_WERROR "Treat warnings as errors" OFF)
option(CASLAYOUT_SANITIZE "Build with address + undefined sanitizers" OFF)
option(CASLAYOUT_TESTS "Build the test binaries" ON)
# Every translation unit includes Eigen (core/tensor.h), nlohmann/json and the
# standard headers, and every test Catch2: parsing them once per target instead of
# once per file is most of the build time on 2 cores (README test-command budget).
option(CASLAYOUT_PCH "Precompile the heavy third-party headers per target" ON)

set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
# -Wno-maybe-uninitialized: GCC 12 false positives inside AVX-512 intrinsics used by Eigen.
add_compile_options(-Wall -Wextra -Wshadow -Wno-unused-parameter -Wno-maybe-uninitialized)
if(CASLAYOUT_NATIVE)
  add_compile_options(-march=native)
  # GCC 12 with -march=native on a Zen 5-class CPU (znver3 + AVX-512) miscompiles
  # constant initializer lists in the SLP vectorizer: {1,0,1,0,0,0,0,0} became
  # 1 0 1 0 1 0 1 0 (a vpbroadcastq of the first 8 bytes). Eigen's kernels use
  # explicit intrinsics and are unaffected by turning that pass off.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    add_compile_options(-fno-tree-slp-vectorize)
  endif()
endif()
if(CASLAYOUT_WERROR)
  add_compile_options(-Werror)
endif()
if(CASLAYOUT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(nlohmann_json 3.9 REQUIRED)
find_package(ZLIB REQUIRED)
find_path(STB_INCLUDE_DIR stb_image.h PATHS /usr/include/stb REQUIRED)

# Data-parallel training over MPI (docs/distributed.md). AUTO: on when CMake finds
# MPI for C++ (the C API through the C++ compiler; the project enables no C);
# the single-machine build never needs MPI.
set(CASLAYOUT_MPI AUTO CACHE STRING "MPI data-parallel training: AUTO, ON or OFF")
set_property(CACHE CASLAYOUT_MPI PROPERTY STRINGS AUTO ON OFF)
set(CASLAYOUT_WITH_MPI OFF)
if(CASLAYOUT_MPI STREQUAL "ON")
  find_package(MPI REQUIRED COMPONENTS CXX)
  set(CASLAYOUT_WITH_MPI ON)
elseif(NOT CASLAYOUT_MPI STREQUAL "OFF")
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(CASLAYOUT_WITH_MPI ON)
  endif()
endif()
message(STATUS "caslayout: MPI data-parallel training ${CASLAYOUT_WITH_MPI} (CASLAYOUT_MPI=${CASLAYOUT_MPI})")

# caslayout_pch(target [FIRST]): the third-party and standard headers that (nearly)
# every source includes, precompiled once: the FIRST target builds the header
# (caslayout_core for the libraries and the CLI, test_core for the tests, which
# add Catch2), every other target reuses it (all share the same compile flags).
set(CASLAYOUT_PCH_HEADERS <algorithm> <cmath> <cstdint> <functional> <map> <memory> <string>
    <unordered_map> <vector> <Eigen/Core> <nlohmann/json.hpp>)
function(caslayout_pch target)
  if(NOT CASLAYOUT_PCH)
    return()
  endif()
  if(target STREQUAL "caslayout_core")
    target_precompile_headers(${target} PRIVATE ${CASLAYOUT_PCH_HEADERS})
  else()
    target_precompile_headers(${target} REUSE_FROM caslayout_core)
  endif()
endfunction()

# One static library per folder, linked only to lower layers. A folder with no
# sources yet becomes an INTERFACE target so higher layers can already link it.
function(caslayout_layer name)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  if(srcs)
    add_library(caslayout_${name} STATIC ${srcs})
    target_link_libraries(caslayout_${name} PUBLIC ${ARGN})
    caslayout_pch(caslayout_${name})
  else()
    add_library(caslayout_${name} INTERFACE)
    target_link_libraries(caslayout_${name} INTERFACE ${ARGN})
  endif()
endfunction()

# Layers: core <- nn <- diffusion, relation <- train, infer, eval; data uses core only;
# serve (the HTTP server over infer) <- cli.
add_subdirectory(core)
add_subdirectory(data)
add_subdirectory(nn)
add_subdirectory(diffusion)
add_subdirectory(relation)
add_subdirectory(train)
add_subdirectory(infer)
add_subdirectory(eval)
add_subdirectory(monitor)
add_subdirectory(serve)
add_subdirectory(cli)

if(CASLAYOUT_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
