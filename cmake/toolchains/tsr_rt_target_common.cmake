# Shared by every toolchain file of cmake/toolchains/: the flight build's options, and where
# to look for what. Libraries and headers come from the target's sysroot; Eigen, header-only,
# from the host (the cmeel-eigen wheel or libeigen3-dev), so packages are searched in both.
macro(tsr_rt_target sysroot)
  set(CMAKE_FIND_ROOT_PATH ${sysroot})
  set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
  set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
  set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
  set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
  set(TSR_RT_FREESTANDING ON CACHE BOOL "Build tsr_rt with -fno-exceptions -fno-rtti (flight targets)")
  # No position-independent code on a target: nothing loads the library at another address.
  set(CMAKE_POSITION_INDEPENDENT_CODE OFF CACHE BOOL "")
endmacro()
