# Eigen 3.3+ for tsr_rt, found the same way by the library's own build and by consumers of
# the installed package (tsr_rtConfig.cmake includes this file):
#   1. CMake's own search: Debian's libeigen3-dev, or any prefix in CMAKE_PREFIX_PATH;
#   2. the cmeel-eigen wheel, which keeps its CMake package under <prefix>/cmeel.prefix, for
#      each prefix in CMAKE_PREFIX_PATH (cache or environment) and for the site-packages of
#      the python3 on PATH (so an activated venv with cmeel-eigen needs no flag at all);
#   3. the directory the library was built against (TSR_RT_EIGEN3_DIR_HINT, set by the config).
# Sets Eigen3_FOUND; the caller decides whether a missing Eigen is an error.
macro(tsr_rt_find_eigen)
  find_package(Eigen3 3.3 CONFIG QUIET)
  if(NOT Eigen3_FOUND)
    set(_tsr_rt_eigen_hints "")
    set(_tsr_rt_prefixes ${CMAKE_PREFIX_PATH})
    if(DEFINED ENV{CMAKE_PREFIX_PATH})
      string(REPLACE ":" ";" _tsr_rt_env_prefixes "$ENV{CMAKE_PREFIX_PATH}")
      list(APPEND _tsr_rt_prefixes ${_tsr_rt_env_prefixes})
    endif()
    find_program(_tsr_rt_python NAMES python3 python)
    if(_tsr_rt_python)
      execute_process(COMMAND "${_tsr_rt_python}" -c
                      "import sysconfig; print(sysconfig.get_paths()['purelib'])"
                      OUTPUT_VARIABLE _tsr_rt_purelib OUTPUT_STRIP_TRAILING_WHITESPACE
                      ERROR_QUIET RESULT_VARIABLE _tsr_rt_py_rc)
      if(_tsr_rt_py_rc EQUAL 0 AND _tsr_rt_purelib)
        list(APPEND _tsr_rt_prefixes "${_tsr_rt_purelib}")
      endif()
    endif()
    foreach(_tsr_rt_p IN LISTS _tsr_rt_prefixes)
      list(APPEND _tsr_rt_eigen_hints "${_tsr_rt_p}/cmeel.prefix")
    endforeach()
    if(TSR_RT_EIGEN3_DIR_HINT)
      list(APPEND _tsr_rt_eigen_hints "${TSR_RT_EIGEN3_DIR_HINT}")
    endif()
    find_package(Eigen3 3.3 CONFIG QUIET HINTS ${_tsr_rt_eigen_hints})
  endif()
endmacro()

set(TSR_RT_EIGEN_INSTALL_HINT
    "Debian: `apt-get install -y libeigen3-dev`; or from PyPI: `pip install cmeel-eigen` \
(found in the site-packages of the python3 on PATH, or pass -DCMAKE_PREFIX_PATH=<site-packages>)")
