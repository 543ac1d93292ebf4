# Cortex-A53/A72 class flight computer, Linux, 64-bit (Debian: g++-aarch64-linux-gnu; run
# under qemu-aarch64 from qemu-user). cmake -S . -B build/lib -DCMAKE_TOOLCHAIN_FILE=<this>
include(${CMAKE_CURRENT_LIST_DIR}/tsr_rt_target_common.cmake)
tsr_rt_linux_target(aarch64 aarch64-linux-gnu "-mcpu=cortex-a53" qemu-aarch64)
