file(GLOB_RECURSE CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)

# GEMM kernels per instruction set (core/ops/gemm_kernels_isa.h): each file is
# compiled for its own target whatever CASLAYOUT_NATIVE says, and the dispatcher
# (gemm_kernels.cpp, project flags) runs the one the CPU supports. -mno-avx512f
# keeps the AVX2 level an AVX2 level in a -march=native build on an AVX-512 CPU.
# They skip the precompiled header: it is built with the project's flags, and a
# PCH whose target options differ from the file's is refused or silently
# ignored by the compiler.
# The same for the row kernels of the non-GEMM ops (core/ops/simd_ops_isa.h).
set(CASLAYOUT_AVX2_FILES ${CMAKE_CURRENT_SOURCE_DIR}/ops/gemm_kernels_avx2.cpp
                         ${CMAKE_CURRENT_SOURCE_DIR}/ops/simd_ops_avx2.cpp)
set(CASLAYOUT_AVX512_FILES ${CMAKE_CURRENT_SOURCE_DIR}/ops/gemm_kernels_avx512.cpp
                           ${CMAKE_CURRENT_SOURCE_DIR}/ops/simd_ops_avx512.cpp)
set(CASLAYOUT_ISA_KERNELS ${CASLAYOUT_AVX2_FILES} ${CASLAYOUT_AVX512_FILES})
# gemm_kernels.cpp references the ISA tables under `#if defined(__x86_64__)`: no
# compile definition here, which would make the shared precompiled header unusable.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set_source_files_properties(${CASLAYOUT_AVX2_FILES} PROPERTIES
                              COMPILE_OPTIONS "-mavx2;-mfma;-mno-avx512f" SKIP_PRECOMPILE_HEADERS ON)
  set_source_files_properties(${CASLAYOUT_AVX512_FILES} PROPERTIES
                              COMPILE_OPTIONS "-mavx512f;-mavx512dq;-mavx512bw;-mavx512vl;-mfma"
                              SKIP_PRECOMPILE_HEADERS ON)
else()
  list(REMOVE_ITEM CORE_SOURCES ${CASLAYOUT_ISA_KERNELS})
endif()

add_library(caslayout_core STATIC ${CORE_SOURCES})
target_include_directories(caslayout_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(caslayout_core PUBLIC EIGEN_DONT_PARALLELIZE
                           CASLAYOUT_VERSION="${PROJECT_VERSION}")
target_link_libraries(caslayout_core PUBLIC Eigen3::Eigen OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json)
caslayout_pch(caslayout_core)
