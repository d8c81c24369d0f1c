# The bare-metal Cortex-M7 port (QEMU mps2-an500): vector table and start-up, linker script,
# SysTick clock, semihosting output through newlib's rdimon. Images link cfk_m7_port and call
# cfk_m7_image(<target>) for the memory layout.
add_library(cfk_m7_port STATIC startup.cpp)
target_include_directories(cfk_m7_port PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_options(cfk_m7_port PRIVATE -fno-exceptions -fno-rtti ${CFK_STRICT_WARNINGS})

set(CFK_M7_LINKER_SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld CACHE INTERNAL "")
set(CFK_M7_WORKLOAD_ASM ${CMAKE_CURRENT_SOURCE_DIR}/workload.S CACHE INTERNAL "")
function(cfk_m7_image target)
  target_link_libraries(${target} PRIVATE cfk_m7_port)
  target_link_options(${target} PRIVATE -T${CFK_M7_LINKER_SCRIPT} -nostartfiles -Wl,--gc-sections
                      -Wl,-Map=$<TARGET_FILE:${target}>.map -Wl,--print-memory-usage)
  set_target_properties(${target} PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${CFK_M7_LINKER_SCRIPT})
endfunction()
