# C++ unit tests (doctest). Enabled by -DTSR_RT_BUILD_TESTS=ON from the top-level CMakeLists.
find_package(doctest CONFIG REQUIRED)
find_package(Threads REQUIRED)

# One executable per test file: test_allocation replaces the global operator new/delete (and,
# on glibc, malloc), which must not leak into the other tests.
# A freestanding build (-fno-exceptions -fno-rtti) has the non-throwing API only: its suite.
if(TSR_RT_FREESTANDING)
  set(_tsr_tests test_freestanding)
else()
  set(_tsr_tests test_allocation test_qp test_controller test_inertia_estimator test_freestanding)
endif()
# doctest's runner, compiled once for every suite: it is the heaviest translation unit of the
# suites, and the same bits in each.
add_library(tsr_rt_doctest_main OBJECT doctest_main.cpp)
# Linked to tsr_rt for its usage requirements only: a freestanding build's -fno-exceptions.
target_link_libraries(tsr_rt_doctest_main PRIVATE tsr_rt::tsr_rt doctest::doctest)
# doctest without exceptions: its REQUIRE family compiles, and a failed one is still reported.
set(_tsr_doctest_defs $<$<BOOL:${TSR_RT_FREESTANDING}>:DOCTEST_CONFIG_NO_EXCEPTIONS_BUT_WITH_ALL_ASSERTS>)
target_compile_definitions(tsr_rt_doctest_main PRIVATE ${_tsr_doctest_defs})
foreach(_t IN LISTS _tsr_tests)
  add_executable(${_t} ${_t}.cpp $<TARGET_OBJECTS:tsr_rt_doctest_main>)
  if(TARGET tsr_rt::tsr_rt_sim)
    target_link_libraries(${_t} PRIVATE tsr_rt::tsr_rt_sim)
  endif()
  target_link_libraries(${_t} PRIVATE tsr_rt::tsr_rt doctest::doctest Threads::Threads)
  target_compile_definitions(${_t} PRIVATE ${_tsr_doctest_defs})
  target_include_directories(${_t} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${_t} PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
  if(TSR_RT_WERROR)
    target_compile_options(${_t} PRIVATE -Werror)
  endif()
  if(_t STREQUAL "test_controller")
    # Its two longest closed-loop cases as a ctest entry of their own, so that `ctest -j` runs
    # them beside the rest (under the sanitizers they take most of the suite's time). The
    # filter is by name (no commas: doctest splits on them); the count keeps a renamed case
    # from leaving the entry empty.
    set(_long "outputs stay within bounds over closed loops,N = 50*chaotic measurements*")
    add_test(NAME cpp.${_t}.long COMMAND ${_t} "--test-case=${_long}")
    # COST: a fresh tree has no timings for ctest to order by; the longest entries go first.
    set_tests_properties(cpp.${_t}.long PROPERTIES TIMEOUT 600 COST 3
                         PASS_REGULAR_EXPRESSION "test cases: +2 \\| +2 passed")
    add_test(NAME cpp.${_t} COMMAND ${_t} "--test-case-exclude=${_long}")
  else()
    add_test(NAME cpp.${_t} COMMAND ${_t})
  endif()
  set_tests_properties(cpp.${_t} PROPERTIES TIMEOUT 600)
  if(_t STREQUAL "test_allocation")
    set_tests_properties(cpp.${_t} PROPERTIES COST 2)
  endif()
endforeach()
# All of the suites by one name: a tree that builds the library EXCLUDE_FROM_ALL (fuzz/) asks
# for this target.
add_custom_target(tsr_rt_cpp_suites)
add_dependencies(tsr_rt_cpp_suites ${_tsr_tests})
