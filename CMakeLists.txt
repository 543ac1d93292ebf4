cmake_minimum_required(VERSION 3.18)
# The project version below is the one version number of tsr_rt (pyproject.toml reads it).
project(tsr_rt VERSION 0.2.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT DEFINED CMAKE_POSITION_INDEPENDENT_CODE)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # a toolchain file of cmake/toolchains/ turns it off
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(TSR_RT_BUILD_TESTS "Build the C++ tests (needs doctest)" OFF)
# CMake's own switch: OFF (the default) builds libtsr_rt.a, ON builds libtsr_rt.so. The Python
# module always links the library statically (a wheel carries one self-contained extension).
option(BUILD_SHARED_LIBS "Build tsr_rt as a shared library" OFF)
if(SKBUILD)
  set(BUILD_SHARED_LIBS OFF)
endif()
option(TSR_RT_WERROR "Treat warnings on the project's own code as errors" OFF)
# The flight targets' build (cmake/toolchains/ turn it on): the controller library without C++
# exceptions or RTTI. The simulator library (tsr_rt_sim) and the Python module are hosted only.
option(TSR_RT_FREESTANDING "Build tsr_rt with -fno-exceptions -fno-rtti (flight targets)" OFF)
# The default clock of the step timing (clock.hpp): std::chrono::steady_clock where the system
# has one; a bare-metal build (CMAKE_SYSTEM_NAME Generic) starts with none (tsr_rt_set_clock).
if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  set(_tsr_rt_clock_default OFF)
else()
  set(_tsr_rt_clock_default ON)
endif()
option(TSR_RT_STEADY_CLOCK "Time the steps with std::chrono::steady_clock by default" ${_tsr_rt_clock_default})
option(TSR_RT_BUILD_SIM "Build tsr_rt_sim, the plant and batch closed loop (hosted)" ON)
if(TSR_RT_FREESTANDING)
  set(TSR_RT_BUILD_SIM OFF)
endif()

include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/tsr_rt_find_eigen.cmake)
tsr_rt_find_eigen()
if(NOT Eigen3_FOUND)
  message(FATAL_ERROR "tsr_rt needs Eigen 3.3 or newer (headers only). ${TSR_RT_EIGEN_INSTALL_HINT}")
endif()

# The controller's scalar type (cpp/include/tsr_rt/real.hpp): double, or float for the
# single-precision FPUs (Cortex-M4F and the like). Its interfaces are double either way.
# The generated model: cpp/generated's generic one, or one specialised for a mission
# (python -m codegen --fixed MISSION.toml DIR; the validator then refuses other parameters).
set(TSR_RT_MODEL_DIR "${CMAKE_CURRENT_SOURCE_DIR}/cpp/generated" CACHE PATH
    "Directory of the generated model (tsr_model.c, its headers, tsr_model_fixed.h)")
foreach(f tsr_model.c tsr_model.h tsr_model_layout.h tsr_model_fixed.h)
  if(NOT EXISTS "${TSR_RT_MODEL_DIR}/${f}")
    message(FATAL_ERROR "TSR_RT_MODEL_DIR=${TSR_RT_MODEL_DIR} has no ${f}: give a directory python -m codegen wrote")
  endif()
endforeach()
set(TSR_RT_REAL "double" CACHE STRING "The controller's scalar type: double or float")
set_property(CACHE TSR_RT_REAL PROPERTY STRINGS double float)
if(NOT TSR_RT_REAL MATCHES "^(double|float)$")
  message(FATAL_ERROR "TSR_RT_REAL must be double or float, got '${TSR_RT_REAL}'")
endif()

set(TSR_RT_CORE_SOURCES
  cpp/src/model.cpp
  cpp/src/qp.cpp
  cpp/src/stagewise_qp.cpp
  cpp/src/stagewise_kkt.cpp
  cpp/src/stagewise_residuals.cpp
  cpp/src/stagewise_polish.cpp
  cpp/src/ocp_qp.cpp
  cpp/src/condensed_ocp_qp.cpp
  cpp/src/stagewise_ocp_qp.cpp
  cpp/src/controller.cpp
  cpp/src/c_api.cpp
  cpp/src/clock.cpp
  cpp/src/format.cpp
  cpp/src/validate.cpp
  cpp/src/equilibrium.cpp
  cpp/src/tension_tracker.cpp
  cpp/src/inertia_estimator.cpp
  cpp/src/snapshot.cpp
  cpp/src/checksum.cpp
  cpp/src/real_bounds.cpp)

# tsr_rt_add_core(<target> <double|float>): the controller alone, what a flight consumer
# links, in one precision: the generated model (an object library <target>_model) and the C++
# core. The wheel's build makes both precisions, for tsr_rt._core and tsr_rt._core_f32.
function(tsr_rt_add_core target real)
  set(model ${target}_model)
  add_library(${model} OBJECT ${TSR_RT_MODEL_DIR}/tsr_model.c)
  # The model's directory first: its headers, not cpp/generated's, are the ones the core sees.
  target_include_directories(${model} BEFORE PUBLIC ${TSR_RT_MODEL_DIR})
  # Generated code: unused-variable warnings are the generator's, not ours.
  target_compile_options(${model} PRIVATE -w -ffunction-sections -fdata-sections)
  add_library(${target} ${TSR_RT_CORE_SOURCES} $<TARGET_OBJECTS:${model}>)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
    $<BUILD_INTERFACE:${TSR_RT_MODEL_DIR}>
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/generated>
    $<INSTALL_INTERFACE:include>)
  set_target_properties(${target} PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  # A C program linking this C++ library (static: always; shared: harmless) needs the C++
  # runtime on its link line.
  target_link_libraries(${target} INTERFACE $<$<LINK_LANGUAGE:C>:stdc++> $<$<LINK_LANGUAGE:C>:m>)
  # Eigen is header-only and appears only in the C++ headers: the installed package carries it
  # when its consumer finds Eigen (tsr_rtConfig.cmake), so a C consumer of tsr_rt.h needs none.
  target_link_libraries(${target} PUBLIC $<BUILD_INTERFACE:Eigen3::Eigen>
                                         $<INSTALL_INTERFACE:$<TARGET_NAME_IF_EXISTS:Eigen3::Eigen>>)
  target_compile_definitions(${target} PRIVATE TSR_RT_VERSION_STRING="${PROJECT_VERSION}"
                                               $<$<BOOL:${TSR_RT_STEADY_CLOCK}>:TSR_RT_STEADY_CLOCK>)
  # One section a function and a datum, so that a consumer's --gc-sections keeps only what it
  # calls (a flight image of create_in + step carries neither tsr_rt_create nor its malloc).
  target_compile_options(${target} PRIVATE -ffunction-sections -fdata-sections)
  if(SKBUILD)
    # Inside a Python module nothing of the library is exported: _core and _core_f32 load into
    # one process, and an exported inline variable (a header's constexpr table) is a GNU unique
    # symbol, bound process-wide even under RTLD_LOCAL: the float module would read the double
    # one's table.
    set_target_properties(${target} ${model} PROPERTIES CXX_VISIBILITY_PRESET hidden C_VISIBILITY_PRESET hidden
                                                        VISIBILITY_INLINES_HIDDEN ON)
  endif()
  if(real STREQUAL "float")
    # PUBLIC: a C++ consumer's headers must see the same Real. GCC's
    # -fsingle-precision-constant makes the sources' unsuffixed literals float, and
    # -Wdouble-promotion (an error with TSR_RT_WERROR) flags any double arithmetic left; the
    # generated C computes in casadi_real, with sinf and cosf (cpp/src/model_float_math.h).
    if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      message(FATAL_ERROR "TSR_RT_REAL=float builds with GCC (-fsingle-precision-constant), got ${CMAKE_CXX_COMPILER_ID}")
    endif()
    target_compile_definitions(${target} PUBLIC TSR_RT_REAL_FLOAT)
    target_compile_options(${target} PRIVATE -fsingle-precision-constant -Wdouble-promotion)
    target_compile_definitions(${model} PRIVATE casadi_real=float)
    target_compile_options(${model} PRIVATE -fsingle-precision-constant
                                            -include ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/model_float_math.h)
  endif()
  if(TSR_RT_FREESTANDING)
    # PUBLIC: the installed headers then offer the non-throwing API only (config.hpp), to
    # every consumer compiled against this build.
    target_compile_options(${target} PUBLIC $<$<COMPILE_LANGUAGE:CXX>:-fno-exceptions -fno-rtti>)
    # Function-local statics without __cxa_guard_* (libstdc++'s locks): the library has no
    # threads of its own, and an instance is used from one thread at a time (tsr_rt.h).
    target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:-fno-threadsafe-statics>)
    # The messages' numbers through the library's own formatter (format.hpp): no heap behind them.
    target_compile_definitions(${target} PRIVATE TSR_RT_OWN_FORMAT)
  endif()
  # The project's own code builds clean with this subset (TSR_RT_WERROR=ON makes it an error in
  # the tests). -Wconversion/-Wsign-conversion are not in it: they flag the int/size_t index
  # arithmetic of the dense QP and the std::vector buffers, which is range-checked at construction.
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
  if(TSR_RT_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

tsr_rt_add_core(tsr_rt ${TSR_RT_REAL})
add_library(tsr_rt::tsr_rt ALIAS tsr_rt)

# The simulator: the C++ plant (Eqs. 1-2) and the batch closed loop, for Python and the tests.
# The plant is double whatever the controller's precision (a float controller runs against
# the double plant); tsr_rt_add_sim(<target> <core>) builds it against one core.
function(tsr_rt_add_sim target core)
  add_library(${target} cpp/src/plant.cpp cpp/src/closed_loop.cpp)
  target_link_libraries(${target} PUBLIC ${core})
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
  if(TSR_RT_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  set_target_properties(${target} PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  if(SKBUILD)
    set_target_properties(${target} PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  endif()
endfunction()
if(TSR_RT_BUILD_SIM)
  tsr_rt_add_sim(tsr_rt_sim tsr_rt)
  add_library(tsr_rt::tsr_rt_sim ALIAS tsr_rt_sim)
  set(_tsr_rt_installed tsr_rt tsr_rt_sim)
else()
  set(_tsr_rt_installed tsr_rt)
endif()

# Installable CMake package: find_package(tsr_rt CONFIG REQUIRED) -> tsr_rt::tsr_rt.
if(NOT SKBUILD)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(TARGETS ${_tsr_rt_installed} EXPORT tsr_rtTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY cpp/include/tsr_rt DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  # The generated headers sit next to the library's own: #include <tsr_rt/tsr_model.h>. The
  # C++ headers include "tsr_model_layout.h", which a compiler finds in the including header's
  # own directory here and on the include path (cpp/generated) in the build tree.
  # The generated headers (the model's, and the parameter schema's C and C++ faces) beside
  # the headers that include them.
  # The model's headers from TSR_RT_MODEL_DIR: its work sizes size the C++ Model's members.
  install(FILES ${TSR_RT_MODEL_DIR}/tsr_model.h ${TSR_RT_MODEL_DIR}/tsr_model_layout.h
                cpp/generated/tsr_rt_params.h cpp/generated/tsr_rt_params.hpp
          DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tsr_rt)
  install(EXPORT tsr_rtTargets NAMESPACE tsr_rt:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tsr_rt)
  configure_package_config_file(cmake/tsr_rtConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/tsr_rtConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tsr_rt)
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/tsr_rtConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/tsr_rtConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/tsr_rtConfigVersion.cmake
                cmake/tsr_rt_find_eigen.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tsr_rt)
endif()

if(SKBUILD)
  find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  # The float controller beside the double one (Controller(..., precision="float32")): its
  # own core, plant and module, so that a GNC engineer sees float's effect before flight.
  option(TSR_RT_PYTHON_FLOAT32 "Build tsr_rt._core_f32, the float controller for Python" ON)
  set(_tsr_rt_modules _core)
  pybind11_add_module(_core cpp/bindings/core_module.cpp)
  target_link_libraries(_core PRIVATE tsr_rt_sim)
  target_compile_definitions(_core PRIVATE TSR_RT_MODULE=_core)
  if(TSR_RT_PYTHON_FLOAT32)
    tsr_rt_add_core(tsr_rt_f32 float)
    tsr_rt_add_sim(tsr_rt_sim_f32 tsr_rt_f32)
    pybind11_add_module(_core_f32 cpp/bindings/core_module.cpp)
    target_link_libraries(_core_f32 PRIVATE tsr_rt_sim_f32)
    target_compile_definitions(_core_f32 PRIVATE TSR_RT_MODULE=_core_f32)
    list(APPEND _tsr_rt_modules _core_f32)
  endif()
  # The commit the module was built from, when the source is a git checkout ("" otherwise):
  # the run manifests record it. "-dirty" marks uncommitted changes.
  set(TSR_RT_GIT_COMMIT "")
  find_package(Git QUIET)
  if(GIT_FOUND)
    execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse HEAD WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                    OUTPUT_VARIABLE TSR_RT_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET
                    RESULT_VARIABLE _git_rc)
    if(_git_rc EQUAL 0)
      execute_process(COMMAND ${GIT_EXECUTABLE} diff --quiet HEAD WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                      RESULT_VARIABLE _git_dirty ERROR_QUIET)
      if(NOT _git_dirty EQUAL 0)
        string(APPEND TSR_RT_GIT_COMMIT "-dirty")
      endif()
    else()
      set(TSR_RT_GIT_COMMIT "")
    endif()
  endif()
  foreach(_m IN LISTS _tsr_rt_modules)
    target_compile_definitions(${_m} PRIVATE TSR_RT_VERSION="${PROJECT_VERSION}"
                                             TSR_RT_GIT_COMMIT="${TSR_RT_GIT_COMMIT}")
  endforeach()
  install(TARGETS ${_tsr_rt_modules} DESTINATION tsr_rt)
  # The tests' and the bench's bindings (the C API from Python, the QP solvers on given data):
  # only in a test build (the README's test command), never in the product wheel.
  option(TSR_RT_PYTHON_TESTING "Build tsr_rt._testing, the bindings the tests use" OFF)
  if(TSR_RT_PYTHON_TESTING)
    pybind11_add_module(_testing cpp/bindings/testing_module.cpp)
    target_link_libraries(_testing PRIVATE tsr_rt)
    target_compile_definitions(_testing PRIVATE TSR_RT_MODULE=_testing TSR_RT_CORE_MODULE=_core)
    install(TARGETS _testing DESTINATION tsr_rt)
    if(TSR_RT_PYTHON_FLOAT32)  # the same bindings on the float core: its QPs on given data
      pybind11_add_module(_testing_f32 cpp/bindings/testing_module.cpp)
      target_link_libraries(_testing_f32 PRIVATE tsr_rt_f32)
      target_compile_definitions(_testing_f32 PRIVATE TSR_RT_MODULE=_testing_f32 TSR_RT_CORE_MODULE=_core_f32)
      install(TARGETS _testing_f32 DESTINATION tsr_rt)
    endif()
  endif()
endif()

# The FMI 2.0 co-simulation binary (cpp/fmu/): the controller behind the FMI functions, in
# one shared object that needs only libc and libm (the C++ runtime is linked in) and exports
# only the fmi2* functions. python -m tsr_rt.fmu build packs it into an FMU.
# On by default in the wheel's build only (the Python package packs it); other builds opt in.
if(SKBUILD AND CMAKE_SYSTEM_NAME STREQUAL "Linux")
  set(_tsr_rt_fmu_default ON)
else()
  set(_tsr_rt_fmu_default OFF)
endif()
option(TSR_RT_BUILD_FMU "Build the FMI 2.0 co-simulation binary (Linux)" ${_tsr_rt_fmu_default})
if(TSR_RT_BUILD_FMU)
  add_library(tsr_rt_fmi2 MODULE cpp/fmu/fmi2_entry.c cpp/fmu/fmu_instance.c cpp/fmu/fmu_values.c
                                 cpp/fmu/fmu_start_values.c)
  target_link_libraries(tsr_rt_fmi2 PRIVATE tsr_rt)
  target_include_directories(tsr_rt_fmi2 PRIVATE cpp/fmu)
  target_compile_options(tsr_rt_fmi2 PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
  if(TSR_RT_WERROR)
    target_compile_options(tsr_rt_fmi2 PRIVATE -Werror)
  endif()
  # FMI 2.0 names the binary after the model identifier: binaries/linux64/tsr_rt.so.
  set_target_properties(tsr_rt_fmi2 PROPERTIES PREFIX "" OUTPUT_NAME tsr_rt C_VISIBILITY_PRESET hidden
                                               LINKER_LANGUAGE CXX
                                               LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/fmu/fmi2_exports.map)
  target_link_options(tsr_rt_fmi2 PRIVATE -static-libstdc++ -static-libgcc -Wl,--no-undefined
                      -Wl,--exclude-libs,ALL -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/cpp/fmu/fmi2_exports.map)
  if(SKBUILD)
    install(TARGETS tsr_rt_fmi2 LIBRARY DESTINATION tsr_rt/fmu/binaries)
  endif()
endif()

if(TSR_RT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()

option(TSR_RT_BUILD_BENCH "Build the C++ latency bench" OFF)
if(TSR_RT_BUILD_BENCH)
  find_package(Threads REQUIRED)
  add_executable(tsr_rt_bench bench/cpp/bench_step.cpp)
  target_link_libraries(tsr_rt_bench PRIVATE tsr_rt_sim)
  add_executable(tsr_rt_realtime bench/cpp/realtime.cpp)
  target_link_libraries(tsr_rt_realtime PRIVATE tsr_rt_sim Threads::Threads)
  # The C API as a ctypes stepper (bench/c_api_peer.py); needs CMAKE_POSITION_INDEPENDENT_CODE=ON.
  add_library(tsr_rt_c_api_step SHARED bench/cpp/c_api_step.c)
  target_link_libraries(tsr_rt_c_api_step PRIVATE tsr_rt)
  set_target_properties(tsr_rt_c_api_step PROPERTIES LINKER_LANGUAGE CXX)
endif()
