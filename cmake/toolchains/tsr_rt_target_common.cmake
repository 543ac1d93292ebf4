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

# A Linux target: processor (CMAKE_SYSTEM_PROCESSOR), triple (the compilers' prefix and the
# sysroot /usr/<triple>), flags (the core's -mcpu and FPU), qemu (the user-mode emulator that
# runs its programs, CMAKE_CROSSCOMPILING_EMULATOR).
macro(tsr_rt_linux_target processor triple flags qemu)
  set(CMAKE_SYSTEM_NAME Linux)
  set(CMAKE_SYSTEM_PROCESSOR ${processor})
  set(CMAKE_C_COMPILER ${triple}-gcc)
  set(CMAKE_CXX_COMPILER ${triple}-g++)
  set(CMAKE_C_FLAGS_INIT "${flags}")
  set(CMAKE_CXX_FLAGS_INIT "${flags}")
  set(CMAKE_CROSSCOMPILING_EMULATOR ${qemu} -L /usr/${triple})
  tsr_rt_target(/usr/${triple})
endmacro()
