# Cortex-A53/A72 class flight computer, Linux, 64-bit (Debian: g++-aarch64-linux-gnu; run
# under qemu-aarch64 from qemu-user). cmake -S . -B build/lib -DCMAKE_TOOLCHAIN_FILE=<this>
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_C_FLAGS_INIT "-mcpu=cortex-a53")
set(CMAKE_CXX_FLAGS_INIT "-mcpu=cortex-a53")
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L /usr/aarch64-linux-gnu)
include(${CMAKE_CURRENT_LIST_DIR}/tsr_rt_target_common.cmake)
tsr_rt_target(/usr/aarch64-linux-gnu)
