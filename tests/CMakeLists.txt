# One Catch2 binary per source folder (tests/<folder>/test_*.cpp), each registered
# twice with ctest: "<folder>_fast" (everything but [slow] and [bench], label fast)
# and "<folder>_slow" ([slow] only, label slow). The README test command runs -L fast.
find_path(CATCH2_INCLUDE_DIR catch2/catch.hpp REQUIRED)
add_library(caslayout_test_main OBJECT test_main.cpp)
target_include_directories(caslayout_test_main PUBLIC ${CATCH2_INCLUDE_DIR} ${PROJECT_SOURCE_DIR})
# Catch2's runner is the single most expensive file to compile at -O3 (~27 s) and
# runs no code under test.
target_compile_options(caslayout_test_main PRIVATE -O1)

function(caslayout_tests folder)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/test_*.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(test_${folder} ${srcs} $<TARGET_OBJECTS:caslayout_test_main>)
  target_include_directories(test_${folder} PRIVATE ${CATCH2_INCLUDE_DIR})
  target_link_libraries(test_${folder} PRIVATE ${ARGN})
  # The code under test is the -O3 libraries; the test sources themselves are
  # mostly Catch2 macro expansions, which -O1 compiles in a fraction of the time.
  target_compile_options(test_${folder} PRIVATE -O1)
  if(CASLAYOUT_PCH)
    # One precompiled header for every test binary (they share their flags).
    get_property(pch_owner GLOBAL PROPERTY CASLAYOUT_TEST_PCH_OWNER)
    if(pch_owner)
      target_precompile_headers(test_${folder} REUSE_FROM ${pch_owner})
    else()
      target_precompile_headers(test_${folder} PRIVATE ${CASLAYOUT_PCH_HEADERS} <catch2/catch.hpp>)
      set_property(GLOBAL PROPERTY CASLAYOUT_TEST_PCH_OWNER test_${folder})
    endif()
  endif()
  target_compile_definitions(test_${folder} PRIVATE
      CASLAYOUT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      CASLAYOUT_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_test(NAME ${folder}_fast COMMAND test_${folder} "~[slow]~[bench]")
  set_tests_properties(${folder}_fast PROPERTIES LABELS fast)
  add_test(NAME ${folder}_slow COMMAND test_${folder} "[slow]~[bench]")
  set_tests_properties(${folder}_slow PROPERTIES LABELS slow)
endfunction()

caslayout_tests(core caslayout_core)
caslayout_tests(data caslayout_data)
caslayout_tests(nn caslayout_nn)
caslayout_tests(diffusion caslayout_diffusion)
caslayout_tests(relation caslayout_relation)
caslayout_tests(train caslayout_train)
caslayout_tests(infer caslayout_infer)
caslayout_tests(eval caslayout_eval)
caslayout_tests(monitor caslayout_monitor)
caslayout_tests(serve caslayout_serve)

# CLI-level tests: exit codes and messages of the real binary.
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
# mpi_*.sh run the binary under mpirun: registered only when the build has MPI
# (CASLAYOUT_WITH_MPI), labelled mpi + slow (each mpirun start costs ~0.5 s).
list(FILTER cli_tests EXCLUDE REGEX "/mpi_[^/]*\\.sh$")
if(CASLAYOUT_WITH_MPI)
  file(GLOB mpi_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/mpi_*.sh)
  foreach(t ${mpi_tests})
    get_filename_component(n ${t} NAME_WE)
    add_test(NAME cli_${n} COMMAND bash ${t} $<TARGET_FILE:caslayout> ${PROJECT_SOURCE_DIR} ${MPIEXEC_EXECUTABLE})
    set_tests_properties(cli_${n} PROPERTIES LABELS "mpi;slow" TIMEOUT 600)
  endforeach()
endif()
foreach(t ${cli_tests})
  get_filename_component(n ${t} NAME_WE)
  add_test(NAME cli_${n} COMMAND bash ${t} $<TARGET_FILE:caslayout> ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli_${n} PROPERTIES LABELS fast)
endforeach()

# Layering: no folder includes a header of a higher layer (docs/design/style.md B2).
add_test(NAME layering COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check_layering.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(layering PROPERTIES LABELS fast)

# A short coverage run (label slow): every task with two samplers on 3 bundled test
# rooms of each room type, every written sample checked by `caslayout sample check`.
# The full issue-#8 run (20 rooms x 5 samplers on the shared data) is
# scripts/coverage_run.sh with its defaults (~40 min, docs/inference.md).
add_test(NAME coverage_quick
         COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/coverage_run.sh --bin $<TARGET_FILE:caslayout>
                 --data ${PROJECT_SOURCE_DIR}/samples/ssr3dfront --models ${PROJECT_SOURCE_DIR}/models
                 --rooms 3 --samplers unipc:15,dpm++3m:25 --out ${PROJECT_BINARY_DIR}/coverage_quick)
set_tests_properties(coverage_quick PROPERTIES LABELS slow TIMEOUT 1200)

# The page of `caslayout serve` in headless Chromium (playwright-core), label browser:
# `ctest -L browser`. Its setup is scripts/setup_web.sh; without Chromium or the npm
# packages it reports "skipped" with the reason (exit 77).
add_test(NAME browser_page
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/browser/run.sh $<TARGET_FILE:caslayout> ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR}/browser_test)
set_tests_properties(browser_page PROPERTIES LABELS browser SKIP_RETURN_CODE 77 TIMEOUT 600)
